"""Fault injection while balancing - each fault's expected reaction (written
in reliability/faults.py and reliability/cartfaults.py, with the scenario files in
hil/scenarios/faults/) checked on the real firmware in the HIL."""

import pytest

from reliability import cartfaults, faults

import hilclient


@pytest.mark.parametrize("name", faults.SCENARIOS)
def test_fault_scenario_reaction(hil_ready, name):
    r = faults.run(name)
    bad = [c for c in r.checks if not c[1]]
    assert r.ok, "%s: expected %s; failed %s; observed %s" % (name, r.expected, bad, r.observed)


@pytest.mark.parametrize("check", cartfaults.CHECKS, ids=lambda f: f.__name__)
def test_fault_on_held_cart_reaction(hil_ready, check):
    r = check(hil_ready, hilclient.symbols(hil_ready))
    bad = [c for c in r.checks if not c[1]]
    assert r.ok, "%s: expected %s; failed %s; observed %s" % (r.name, r.expected, bad, r.observed)
