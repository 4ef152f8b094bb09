"""The harness's --profile (hil/profile.c): what it counts must agree with the firmware.
No speed is asserted here (the figures are reported by `make hil-profile`)."""

import os
import sys

import hilclient as hc
import link
from fwstate import TICK

sys.path.insert(0, os.path.dirname(hc.__file__))
import profile_report  # noqa: E402


def test_profile_counts_every_tick_and_nests_the_calls(fw_elf, syms, tmp_path):
    path = tmp_path / "p.txt"
    with link.Cart(fw_elf, syms, ["timing"], extra_args=["--profile", str(path)]) as c:
        c.boot()
        c.step(20 * TICK + TICK // 2)        # ends between ticks
        ticks = c.state["ticks"]
    n, cyc = profile_report.load(path)
    assert n == ticks
    names = {}
    funcs = profile_report.functions(fw_elf)
    for (kind, addr), v in cyc.items():
        for start, end, name in funcs:
            if start <= addr < end:
                names[(kind, name)] = names.get((kind, name), 0) + v
    tick_total = cyc[("incl", 15 * 4)]
    # the tick ISR contains app_tick, which contains cart_tick; self <= inclusive
    assert names[("incl", "cart_tick")] < names[("incl", "app_tick")] < tick_total
    assert names[("self", "cart_tick")] <= names[("incl", "cart_tick")]
    # every cycle charged to the tick is charged to exactly one address
    assert sum(v for (kind, _), v in cyc.items() if kind == "self") == tick_total
