# sim.mk - the HIL's `make sim` and `make bench` (to be included by the top Makefile,
# after hil/hil.mk, in place of the "not landed" sim recipe).
#   make sim      build what is needed, run the default scenario, write sim-output/
#   make bench    HIL speed beside the harness alone on the same firmware (not a test)
SIM_OUT      := sim-output
SIM_SCENARIO ?= balance

sim: deps firmware $(HIL_BIN)
	@mkdir -p $(SIM_OUT)
	$(VPY) -m gyrocart sim $(SIM_SCENARIO) --out $(SIM_OUT)

bench: deps firmware $(HIL_BIN)
	$(VPY) -m gyrocart.hil.bench
