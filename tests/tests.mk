# tests.mk - the C programs the test suite builds and runs (included by the top
# Makefile).  The tests ask make for them (tests/repo_paths.py: make()), so every C
# build goes through make and the flags are the Makefile's: FW_* for the AVR, HOST_*
# for the host (sanitizers), HIL_*/SIMAVR_* for programs linked with simavr.
TEST_BUILD   := build/tests
TEST_AVR_DEPS := $(STAMPS)/apt-fw
TEST_HOST_DEPS := $(STAMPS)/apt-host

.PHONY: fuzz avr-probe test-programs

# ---- the stand-in device of the host tool's tests (tests/gyrocart/tool/pty_device.c):
# the firmware's dispatcher built for the host, behind a pty
PTY_DEVICE   := $(HOST_BUILD)/tool/pty_device
PTY_DEVICE_SRCS := tests/gyrocart/tool/pty_device.c tests/firmware/unit/fake_hal.c tests/firmware/unit/fake_proto_ops.c $(addprefix firmware/logic/,frame.c proto.c params.c storage.c)
LOGIC_HDRS   := $(wildcard firmware/logic/*.h) firmware/hal.h tests/firmware/unit/fake_hal.h tests/firmware/unit/fake_proto_ops.h tests/firmware/unit/shim/util/crc16.h
$(PTY_DEVICE): $(PTY_DEVICE_SRCS) $(LOGIC_HDRS) | $(TEST_HOST_DEPS)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_CFLAGS) $(PTY_DEVICE_SRCS) -o $@

# ---- the harness's edge planner under the sanitizers (tests/harness/test_edges.c)
EDGES_TEST   := $(HOST_BUILD)/hil/test_edges
$(EDGES_TEST): tests/harness/test_edges.c hil/edges.c hil/edges.h tests/firmware/unit/check.h | $(TEST_HOST_DEPS)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(filter-out -std=%,$(HOST_CFLAGS)) -std=c11 -Ihil $(filter %.c,$^) -o $@ -lm

# ---- the control modules on the AVR against the host (tests/firmware/avr/test_control_avr.py):
# the same workload (tests/firmware/avr/control/vectors.h) built for both, and a cycle-counting runner.
# -fno-lto: each module stays a separate function, so each can be timed and its call
# graph read (the shipped image's tick is checked as a whole in test_firmware_image.py).
CTRL_BENCH   := build/bench
CTRL_MODULES := $(addprefix firmware/logic/,angles.c control.c filter.c flywheel.c friction.c observer.c supervisor.c)
CTRL_VEC     := -DVEC_LAW=3000 -DVEC_TICKS=2000
CTRL_HDRS    := $(wildcard firmware/logic/*.h) tests/firmware/avr/control/vectors.h
$(CTRL_BENCH)/bench_control.elf: tests/firmware/avr/control/bench_control.c $(CTRL_MODULES) $(CTRL_HDRS) | $(TEST_AVR_DEPS)
	@mkdir -p $(dir $@)
	avr-gcc $(FW_CFLAGS) -fno-lto $(CTRL_VEC) -Ifirmware -Itests/firmware/avr/control -Wl,--gc-sections $(filter %.c,$^) -o $@
$(CTRL_BENCH)/vectors_host: tests/firmware/avr/control/vectors_host.c $(CTRL_MODULES) $(CTRL_HDRS) | $(TEST_HOST_DEPS)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_CFLAGS) $(CTRL_VEC) -Itests/firmware/avr/control $(filter %.c,$^) -o $@ -lm
$(CTRL_BENCH)/simavr_cycles: tests/firmware/avr/control/simavr_cycles.c | $(TEST_HOST_DEPS)
	@mkdir -p $(dir $@)
	$(HOST_CC) -O1 -Wall -Werror $(SIMAVR_CFLAGS) $< -o $@ $(SIMAVR_LIBS)

# ---- the benchmark tracer's probe (tests/system/bench/tick_probe.c) with a delay of N
# cycles in its timed function: build/tests/system/bench/tick_probe_N.elf
$(TEST_BUILD)/system/bench/tick_probe_%.elf: tests/system/bench/tick_probe.c | $(TEST_AVR_DEPS)
	@mkdir -p $(dir $@)
	avr-gcc -mmcu=$(MCU) $(FW_OPT) $(FW_DEFS) -DDELAY=$* $< -o $@

# ---- the protocol modules' cycle counts on the AVR (tests/firmware/avr/bench.py, by hand)
FW_AVR_BENCH := $(TEST_BUILD)/fw-avr-bench
FW_AVR_BENCH_MODULES := frame params storage proto
$(FW_AVR_BENCH)/bench.elf: tests/firmware/avr/bench_main.c $(patsubst %,firmware/logic/%.c,$(FW_AVR_BENCH_MODULES)) $(LOGIC_HDRS) | $(TEST_AVR_DEPS)
	@mkdir -p $(dir $@)
	avr-gcc $(FW_CFLAGS) -Ifirmware -Wl,--gc-sections $(filter %.c,$^) -o $@
$(FW_AVR_BENCH)/%.o: firmware/logic/%.c | $(TEST_AVR_DEPS)
	@mkdir -p $(dir $@)
	avr-gcc $(FW_CFLAGS) -Ifirmware -fno-common -c $< -o $@

# ---- every program above that the tests run (make test builds them before pytest starts
# its workers; bench.mk adds the traced harness)
test-programs: $(PTY_DEVICE) $(EDGES_TEST) $(addprefix $(CTRL_BENCH)/,bench_control.elf vectors_host simavr_cycles) \
               $(TEST_BUILD)/system/bench/tick_probe_100.elf $(TEST_BUILD)/system/bench/tick_probe_400.elf fuzz

# ---- an AVR program a test writes itself (a probe for a checker, the protocol vectors):
#   make avr-probe ELF=DIR/x.elf SRCS="DIR/x.c ..." [INC=DIR]
# built with the firmware's flags (FW_CFLAGS, -Ifirmware).
avr-probe: | $(TEST_AVR_DEPS)
	@test -n "$(ELF)" -a -n "$(SRCS)" || { echo "avr-probe: ELF=... SRCS=... [INC=...]" >&2; exit 2; }
	avr-gcc $(FW_CFLAGS) $(if $(INC),-I$(INC)) -Ifirmware -Wl,--gc-sections $(SRCS) -o $(ELF)

# ---- the libFuzzer targets (tests/firmware/fuzz), clang with ASan + UBSan, every finding fatal,
# linked with the firmware's pure modules as an archive (only what a target needs is
# pulled in).  The modules get coverage instrumentation without libFuzzer's main.
FUZZ_BUILD   ?= build/fuzz
FUZZ_CC      ?= clang
FUZZ_SAN     := address,undefined
FUZZ_CFLAGS  := -std=c99 -O1 -g -fno-sanitize-recover=all -fno-omit-frame-pointer $(FW_WARN) \
                -Ifirmware -Itests/firmware/unit/shim -Itests/firmware/unit -Itests/firmware/fuzz
FUZZ_LOGIC_OBJS = $(patsubst firmware/logic/%.c,$(FUZZ_BUILD)/logic/%.o,$(FW_LOGIC))

fuzz: $(FUZZ_BUILD)/fuzz_deframe $(FUZZ_BUILD)/fuzz_dispatch

$(FUZZ_BUILD)/logic/%.o: firmware/logic/%.c | $(TEST_HOST_DEPS)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link,$(FUZZ_SAN) -MMD -MP -c $< -o $@
$(FUZZ_BUILD)/liblogic.a: $(FUZZ_LOGIC_OBJS)
	@rm -f $@
	ar rcs $@ $^
$(FUZZ_BUILD)/fuzz_deframe: tests/firmware/fuzz/fuzz_deframe.c $(FUZZ_BUILD)/liblogic.a $(LOGIC_HDRS)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer,$(FUZZ_SAN) $(filter %.c %.a,$^) -o $@
$(FUZZ_BUILD)/fuzz_dispatch: tests/firmware/fuzz/fuzz_dispatch.c tests/firmware/fuzz/fakes.c tests/firmware/unit/fake_hal.c tests/firmware/unit/fake_proto_ops.c $(FUZZ_BUILD)/liblogic.a $(LOGIC_HDRS) tests/firmware/fuzz/fakes.h
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer,$(FUZZ_SAN) $(filter %.c %.a,$^) -o $@

-include $(wildcard $(FUZZ_BUILD)/logic/*.d)

# ---- the plant step in C under the sanitizers (tests/harness/test_plant_c.c; its values
# against the Python plant are tests/gyrocart/model/test_plant_c.py's, through hil/plant/plant.mk's library)
PLANT_SAN_TEST := $(HOST_BUILD)/hil/test_plant_c
$(PLANT_SAN_TEST): tests/harness/test_plant_c.c $(PLANT_SRCS) $(PLANT_HDRS) tests/firmware/unit/check.h | $(TEST_HOST_DEPS)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_CFLAGS) -ffp-contract=off -I$(PLANT_DIR) $(filter %.c,$^) -o $@ -lm
