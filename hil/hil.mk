# hil.mk - the simavr HIL harness (included by the top Makefile).
#   make hil          build hil/build/gyrocart-hil
#   make hil-bench    free-run speed of the real firmware (simulated s per wall s)
HIL_BUILD   := hil/build
HIL_BIN     := $(HIL_BUILD)/gyrocart-hil
HIL_SRCS    := hil/hil.c hil/edges.c hil/m128_regs.c hil/profile.c
# simavr's flags come from pkg-config and avr-libc's headers (the harness reads the
# chip's register names) from the AVR compiler: both recursive, so they are asked when
# the harness is built, after deps has installed them - never while make reads this file.
SIMAVR_CFLAGS = $(shell pkg-config --cflags simavr)
HIL_CFLAGS   = -std=c11 -O2 -g -Wall -Wextra -Werror -Ifirmware -Ihil \
               $(SIMAVR_CFLAGS) -idirafter $(AVR_LIBC_INC)
# libsimavr.a, not the .so that -lsimavr picks: calls inside simavr then skip the PLT
# (about 10 % of the harness's time, measured with the core's fast path on)
HIL_LIBS     = -Wl,-Bstatic $(filter-out -lelf -lz,$(shell pkg-config --libs-only-l simavr)) \
               -Wl,-Bdynamic -lelf -lz -lm
# The shared libsimavr, for the harness as a shared library and small test programs.
SIMAVR_LIBS  = -lsimavr -lelf -lz -lm
HIL_HDRS    := hil/edges.h hil/hil_proto.h hil/m128_regs.h hil/profile.h firmware/board.h
HIL_DEPS    := $(STAMPS)/apt-fw $(STAMPS)/apt-host

.PHONY: hil hil-bench hil-profile hil-variant

hil: $(HIL_BIN)

# The same harness as a shared library, loaded in-process by gyrocart.hil.inproc (ctypes):
# no pipe, no process switch per exchange.  libsimavr.a is not position-independent:
# the shared libsimavr.so.2 here.
HIL_LIB := $(HIL_BUILD)/libgyrocart-hil.so
$(HIL_LIB): $(HIL_SRCS) $(HIL_HDRS) | $(HIL_DEPS)
	@mkdir -p $(HIL_BUILD)
	$(HOST_CC) $(HIL_CFLAGS) -fPIC -shared $(HIL_SRCS) -o $@ $(SIMAVR_LIBS)

$(HIL_BIN): $(HIL_SRCS) $(HIL_HDRS) | $(HIL_DEPS) $(HIL_LIB)
	@mkdir -p $(HIL_BUILD)
	$(HOST_CC) $(HIL_CFLAGS) $(HIL_SRCS) -o $@ $(HIL_LIBS)

# (the lockstep client imports the host package: the .venv's Python)
hil-bench: $(HIL_BIN) $(FW_ELF) | $(DEPS_HOST)
	$(HIL_BIN) --free-run 20 $(FW_ELF)
	$(HIL_BIN) --free-run 20 --duty-sample 0 $(FW_ELF)
	$(VPY) hil/bench_lockstep.py $(FW_ELF) 10 1
	$(VPY) hil/bench_lockstep.py $(FW_ELF) 10 4

# Cycles of the control tick by function, 1000 ticks in BALANCING (hil/profile.h).
hil-profile: $(HIL_BIN) $(FW_ELF) | $(DEPS_HOST)
	$(VPY) hil/profile_tick.py $(FW_ELF) 1000

# The harness built against another board.h (tests/harness/test_hil_harness.py: a pin map that
# does not match the chip must stop it at start-up):
#   make hil-variant BOARD_DIR=DIR      DIR/board.h  ->  DIR/gyrocart-hil
hil-variant: | $(HIL_DEPS)
	@test -f "$(BOARD_DIR)/board.h" || { echo "hil-variant: BOARD_DIR=DIR with DIR/board.h" >&2; exit 2; }
	$(HOST_CC) -I$(BOARD_DIR) $(HIL_CFLAGS) $(HIL_SRCS) -o $(BOARD_DIR)/gyrocart-hil $(HIL_LIBS)

# The HIL tests (tests/harness) run the harness on the firmware ELF.
test: $(HIL_BIN)
