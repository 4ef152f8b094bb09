# gyrocart: firmware, host tools and HIL.  `make help` lists the targets.
#
# Every target depends on what it needs of `deps`, which is cheap once its stamp
# files exist: `deps-fw` (the Debian packages of the AVR toolchain; enough for
# `make firmware` and `make flash`) and `deps-host` (the host compiler, simavr,
# clang and Python with the environment in .venv; for tests, HIL and tools).
#
# Nothing here asks an installed tool anything while make reads the makefiles
# (no `:= $(shell ...)`): the tools may not be there yet.  What is derived from a
# tool is a recursive variable, expanded only in a recipe, after the deps it
# depends on have been made.

SHELL        := /bin/sh
PYTHON       ?= python3
VENV         := .venv
VPY          := $(VENV)/bin/python
STAMPS       := build/stamps

# ---- firmware (avr-gcc) ---------------------------------------------------
MCU          := atmega128
F_CPU        := 16000000UL
FW_BUILD     := firmware/build
FW_ELF       := $(FW_BUILD)/gyrocart.elf
FW_HEX       := $(FW_BUILD)/gyrocart.hex
FW_CSTD      := -std=gnu99
FW_OPT       := -Os
FW_WARN      := -Wall -Wextra -Werror
FW_SECTIONS  := -ffunction-sections -fdata-sections
FW_DEFS      := -DF_CPU=$(F_CPU)
# DWARF, not avr-gcc's default STABS: the host reads the variables' layouts and the I/O
# registers' addresses from it (gyrocart.hil.layouts); it changes nothing in flash.
FW_DEBUG     := -gdwarf-4
FW_INC       := -Ifirmware -I$(FW_BUILD)
FW_CFLAGS    := -mmcu=$(MCU) $(FW_CSTD) $(FW_OPT) $(FW_WARN) $(FW_SECTIONS) $(FW_DEFS) $(FW_DEBUG)
FW_LDFLAGS   := -mmcu=$(MCU) -Wl,--gc-sections -Wl,-u,fw_identity
# avr-libc's include directory, as the AVR compiler finds <avr/io.h> (for host programs
# that read the chip's register headers: the HIL harness).  Recursive: avr-gcc is asked
# when a recipe needs it, not when make starts.
HASH         := \#
AVR_LIBC_INC  = $(patsubst %/avr/io.h,%,$(filter %/avr/io.h,$(shell echo '$(HASH)include <avr/io.h>' | avr-gcc -mmcu=$(MCU) -M -x c -)))
# Pure modules (firmware/logic: no <avr/...>) are also built for the host.
FW_LOGIC     := $(sort $(wildcard firmware/logic/*.c))
FW_SRCS      := firmware/main.c firmware/app.c firmware/identity.c $(sort $(wildcard firmware/drv/*.c)) $(FW_LOGIC)
FW_OBJS      := $(patsubst firmware/%.c,$(FW_BUILD)/obj/%.o,$(FW_SRCS))
FLASH_LIMIT  := 65536
RAM_LIMIT    := 3072

# ---- host build of the pure modules (gcc + sanitizers) ---------------------
HOST_BUILD   := build/host
HOST_CC      ?= gcc
HOST_CFLAGS  := -std=c99 -O1 -g $(FW_WARN) -fsanitize=address,undefined \
                -fno-sanitize-recover=all -fno-omit-frame-pointer \
                -Ifirmware -Itests/firmware/unit/shim -Itests/firmware/unit
# the host tests of tests/firmware/unit: build/host/unit/test_NAME
HOST_UNIT    := $(HOST_BUILD)/unit
HOST_TESTS   := $(patsubst tests/firmware/unit/%.c,$(HOST_UNIT)/%,$(sort $(wildcard tests/firmware/unit/test_*.c)))

# ---- flashing --------------------------------------------------------------
PROGRAMMER   ?= avrispmkII
PORT         ?= usb
AVRDUDE      ?= avrdude
AVRDUDE_CMD  := $(AVRDUDE) -p m128 -c $(PROGRAMMER) -P $(PORT)
include firmware/fuses.mk
include hil/hil.mk
include hil/plant/plant.mk
include tests/tests.mk
include bench/bench.mk

.PHONY: all help deps deps-fw deps-host firmware host-tests test sim bench reliability docs flash fuses eeprom-dump fw-vars fresh-check clean distclean identify-plots
.DEFAULT_GOAL := firmware

all: firmware host-tests

help:
	@echo "make deps          install Debian packages and the Python environment (.venv)"
	@echo "make deps-fw       only the AVR toolchain (enough for firmware, flash, fuses)"
	@echo "make firmware      build $(FW_ELF) and .hex, with a size report (default)"
	@echo "make test          build everything and run the whole test suite"
	@echo "make sim           run the firmware on the simulated cart (HIL): sim-output/"
	@echo "make bench         cycle counts, footprint, HIL and campaign speed, serial timing: bench/results.json"
	@echo "make reliability   fuzzing, power loss, fault injection: writes docs/reliability.md"
	@echo "make flash         write the firmware with avrdude (PROGRAMMER=$(PROGRAMMER) PORT=$(PORT))"
	@echo "make fuses         write the Robostix fuse bytes (see firmware/fuses.mk)"
	@echo "make eeprom-dump   read the EEPROM into $(FW_BUILD)/eeprom-dump.hex"
	@echo "make docs          regenerate generated documentation (docs/pins.md, docs/hardware.md, docs/protocol.md)"
	@echo "make identify-plots  docs/figures/identify/*.png: identify's plots from a simulated run"
	@echo "make fresh-check   README's make sim + make test in a pristine Debian 12 (root, slow)"
	@echo "make clean         remove build outputs (keeps .venv)"

# ---- deps ------------------------------------------------------------------
DEPS_FW      := $(STAMPS)/apt-fw
DEPS_HOST    := $(STAMPS)/apt-host $(VENV)/.stamp
DEPS         := $(DEPS_FW) $(DEPS_HOST)

deps: $(DEPS)
deps-fw: $(DEPS_FW)
deps-host: $(DEPS_HOST)

$(STAMPS)/apt-%: tools/apt-%.txt tools/deps-apt.sh
	@sh tools/deps-apt.sh $<
	@mkdir -p $(STAMPS) && touch $@

$(VENV)/.stamp: host/pyproject.toml $(STAMPS)/apt-host
	@echo "deps: Python environment in $(VENV)"
	@test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	@$(VPY) -m pip install -q --disable-pip-version-check --upgrade pip
	@$(VPY) -m pip install -q --disable-pip-version-check -e 'host[test]'
	@touch $@

# ---- firmware --------------------------------------------------------------
firmware: $(FW_HEX)

$(FW_BUILD)/version.h: FORCE | $(DEPS_FW)
	@$(PYTHON) firmware/tools/fwversion.py $@ "$(FW_CFLAGS) $(FW_LDFLAGS)" $(FW_SRCS) $(wildcard firmware/*.h firmware/*/*.h)

# version.h: generated first (order-only); only identity.c includes it, and -MMD
# records that, so a new version rebuilds identity.o, not everything.
$(FW_BUILD)/obj/%.o: firmware/%.c $(FW_BUILD)/flags.txt | $(FW_BUILD)/version.h $(DEPS_FW)
	@mkdir -p $(dir $@)
	avr-gcc $(FW_CFLAGS) $(FW_INC) -MMD -MP -c $< -o $@

# The compiler flags in force: rewritten only when they change, so a change of
# flags rebuilds everything and nothing else does.
$(FW_BUILD)/flags.txt: FORCE
	@mkdir -p $(dir $@)
	@echo '$(FW_CFLAGS) $(FW_INC) $(FW_LDFLAGS)' | cmp -s - $@ || echo '$(FW_CFLAGS) $(FW_INC) $(FW_LDFLAGS)' > $@

$(FW_ELF): $(FW_OBJS) $(FW_BUILD)/flags.txt
	avr-gcc $(FW_LDFLAGS) $(FW_OBJS) -o $@
	@tools/fw-size.sh $@ $(FLASH_LIMIT) $(RAM_LIMIT)

$(FW_HEX): $(FW_ELF)
	avr-objcopy -O ihex -R .eeprom $< $@

-include $(FW_OBJS:.o=.d)

# Variables the platformio.ini consistency test compares against (needs no tool).
fw-vars:
	@echo "MCU=$(MCU)"
	@echo "F_CPU=$(F_CPU)"
	@echo "FW_SRCS=$(FW_SRCS)"
	@echo "FW_CFLAGS=$(FW_CSTD) $(FW_OPT) $(FW_WARN) $(FW_SECTIONS) $(FW_DEFS)"
	@echo "FW_LDFLAGS=$(filter-out -mmcu=%,$(FW_LDFLAGS))"

# ---- host-side tests of the pure modules ---------------------------------------
host-tests: $(HOST_TESTS)

$(HOST_BUILD)/logic/%.o: firmware/logic/%.c | $(STAMPS)/apt-host
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_CFLAGS) -MMD -MP -c $< -o $@

$(HOST_BUILD)/liblogic.a: $(patsubst firmware/logic/%.c,$(HOST_BUILD)/logic/%.o,$(FW_LOGIC))
	@rm -f $@
	ar rcs $@ $^

# hal.h and the dispatcher's operations on the host (tests/firmware/unit/fake_hal.c,
# fake_proto_ops.c), linked into every test program.
FAKE_HAL     := $(HOST_UNIT)/fake_hal.o $(HOST_UNIT)/fake_proto_ops.o
$(HOST_UNIT)/fake_%.o: tests/firmware/unit/fake_%.c | $(STAMPS)/apt-host
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_CFLAGS) -MMD -MP -c $< -o $@

$(HOST_UNIT)/test_%: tests/firmware/unit/test_%.c tests/firmware/unit/check.h $(HOST_BUILD)/liblogic.a $(FAKE_HAL)
	@mkdir -p $(dir $@)
	$(HOST_CC) $(HOST_CFLAGS) -MMD -MP $< $(FAKE_HAL) $(HOST_BUILD)/liblogic.a -o $@ -lm

-include $(wildcard $(HOST_BUILD)/logic/*.d $(HOST_UNIT)/*.d)

# ---- test ------------------------------------------------------------------
# On every core (pytest-xdist).  Whatever a test runs is built first, here, so workers never
# build the same output at once; --dist loadfile keeps a module's tests on one worker, in
# order (several share one simulated cart per module).
test: deps firmware host-tests test-programs
	$(VPY) -m pytest tests -q -n auto --dist loadfile

# The main job: the firmware balancing the simulated cart (default scenario),
# outputs in sim-output/ (CSV, PNG, summary).
SIM_OUT      := sim-output
SIM_SCENARIO ?= balance
sim: deps firmware hil
	@mkdir -p $(SIM_OUT)
	$(VPY) -m gyrocart sim $(SIM_SCENARIO) --out $(SIM_OUT)

# ---- benchmark (not a test: gyrocart.bench.run, writes bench/results.json) --
bench: deps firmware hil
	$(VPY) -m gyrocart.bench.run $(BENCH_ARGS)

# ---- reliability: fuzzing, serial garbage, power loss, faults, bad input
# Full-size runs (10^6 fuzz inputs, 10^4 frames, a cut every 1000 cycles of a save);
# writes docs/reliability.md from the results, exit 1 if a check failed.
reliability: deps firmware $(HIL_BIN)
	PYTHONPATH=tests/system $(VPY) -m reliability.run

# ---- generated documentation -----------------------------------------------
docs: docs/pins.md $(FW_ELF) | $(DEPS_HOST)
	$(PYTHON) firmware/tools/hardware_doc.py docs/hardware.md
	$(VPY) firmware/tools/protocol_doc.py --elf $(FW_ELF)

# identify's plots of a simulated run of the shipped cart, for docs/identify.md
identify-plots: deps firmware hil
	$(VPY) tests/gyrocart/identify/identify_plots.py docs/figures/identify

docs/pins.md: firmware/board.h firmware/tools/board_table.py | $(STAMPS)/apt-host
	$(PYTHON) firmware/tools/board_table.py > $@

# ---- flashing --------------------------------------------------------------
flash: $(FW_HEX)
	$(AVRDUDE_CMD) -U flash:w:$(FW_HEX):i

fuses: | $(DEPS_FW)
	$(AVRDUDE_CMD) -U lfuse:w:$(LFUSE):m -U hfuse:w:$(HFUSE):m -U efuse:w:$(EFUSE):m

eeprom-dump: | $(DEPS_FW)
	@mkdir -p $(FW_BUILD)
	$(AVRDUDE_CMD) -U eeprom:r:$(FW_BUILD)/eeprom-dump.hex:i

# ---- a new user's first commands on a pristine Debian 12 (tools/fresh-check.sh) --
fresh-check:
	@sh tools/fresh-check.sh

# Every build output: the firmware's, the host's (build/: host tests, fuzz targets,
# test programs, stamps), the harness's and the benchmark's.  Results stay (sim-output/,
# bench/results.json); .venv goes with distclean.
clean:
	rm -rf $(FW_BUILD) build $(HIL_BUILD) $(BENCH_BUILD)

distclean: clean
	rm -rf $(VENV)

FORCE:
