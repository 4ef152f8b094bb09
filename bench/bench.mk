# bench.mk - the benchmark's own programs, under bench/build/ (included by the top
# Makefile; host/gyrocart/bench/build.py asks make for them).  Never part of the firmware.
BENCH_BUILD  := bench/build

.PHONY: bench-programs

# the traced harness, for the benchmark's own tests (tests/system/bench)
test-programs: $(BENCH_BUILD)/gyrocart-hil-trace
bench-programs: $(BENCH_BUILD)/gyrocart-hil-trace $(BENCH_BUILD)/float/gyrocart-float.elf

# The HIL harness, unmodified, plus the cycle tracer (bench/trace/hil_trace.c), linked
# with --wrap=avr_load_firmware so the tracer sees the firmware as it is loaded.
TRACE_SRCS   := $(HIL_SRCS) bench/trace/hil_trace.c bench/trace/avr_regs.c
$(BENCH_BUILD)/gyrocart-hil-trace: $(TRACE_SRCS) $(HIL_HDRS) bench/trace/avr_regs.h | $(HIL_DEPS)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HIL_CFLAGS) -Ibench/trace $(TRACE_SRCS) -Wl,--wrap=avr_load_firmware -o $@ \
	    $(shell pkg-config --libs --static simavr) -lelf -lm

# The firmware with firmware/logic/control.c replaced by the floating-point law
# (bench/float/control_float.c), built with the firmware's own flags.
FLOAT_BUILD  := $(BENCH_BUILD)/float
FLOAT_SRCS   := $(filter-out firmware/logic/control.c,$(FW_SRCS)) bench/float/control_float.c
FLOAT_OBJS   := $(patsubst %.c,$(FLOAT_BUILD)/obj/%.o,$(FLOAT_SRCS))
$(FLOAT_BUILD)/obj/%.o: %.c $(FW_BUILD)/flags.txt | $(FW_BUILD)/version.h $(DEPS_FW)
	@mkdir -p $(dir $@)
	avr-gcc $(FW_CFLAGS) $(FW_INC) -MMD -MP -c $< -o $@
$(FLOAT_BUILD)/gyrocart-float.elf: $(FLOAT_OBJS)
	avr-gcc $(FW_LDFLAGS) $^ -o $@

-include $(FLOAT_OBJS:.o=.d)
