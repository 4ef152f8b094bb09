"""Running a scenario of the HIL (gyrocart.hil) for the reliability checks: the run, its
summary and its criteria, and the replies the firmware sent, parsed."""

import os

from reliability import paths

from gyrocart.hil import results
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario
from gyrocart.protocol import parse_frame


def scenario(name_or_path, elf=paths.FW_ELF, **changes):
    """The scenario, its firmware parameters checked against the ELF that runs it."""
    s = load_scenario(name_or_path, paths.ROOT, load_table(elf))
    return s.with_(**changes) if changes else s


def fault_scenario(name):
    return scenario(os.path.join(paths.FAULT_SCENARIOS, name + ".toml"))


def run(scn, elf=paths.FW_ELF, runner_hook=None, **kw):
    """Run scn; runner_hook(runner) may install pause/reply hooks first.  Returns
    (run, summary, [(criterion, ok, detail)])."""
    r = Runner(scn, elf, **kw)
    if runner_hook:
        runner_hook(r)
    res = r.run()
    table = load_table(elf)
    lim = results.phi_limit_rad(scn, table, scn.make_cart())
    summary = results.summarize(res, lim)
    return res, summary, results.check_criteria(res, summary, lim)


def replies(res):
    """[(t, Frame, parsed)] of the firmware's replies and BOOT frames."""
    out = []
    for t, fr in res.replies:
        try:
            out.append((t, fr, parse_frame(fr)))
        except Exception as exc:  # a reply the codec refuses is itself a finding
            out.append((t, fr, exc))
    return out
