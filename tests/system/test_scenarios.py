"""Every shipped scenario meets its pass criteria, at its full duration (no shortening).

Needs a firmware that speaks the protocol (it is armed, and reports its state, over
the serial line); skipped with that reason otherwise.
"""

import pytest

from gyrocart.hil import results
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import list_scenarios, load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)
from repo_paths import ROOT


@pytest.mark.parametrize("name", list_scenarios(str(ROOT)))
def test_scenario_meets_its_criteria(name, protocol_elf, hil_binary, root):
    table = load_table(protocol_elf)
    scn = load_scenario(name, str(root), table)
    run = Runner(scn, protocol_elf, binary=hil_binary).run()
    lim = results.phi_limit_rad(scn, table, scn.make_cart())
    summary = results.summarize(run, lim)
    crit = results.check_criteria(run, summary, lim)
    failed = ["%s: %s" % (n, d) for n, ok, d in crit if not ok]
    assert not failed, "; ".join(failed)
    assert crit, "a scenario without criteria proves nothing"
