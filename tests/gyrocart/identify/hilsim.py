"""The simulated cart on the bench for identify: `gyrocart sim SCENARIO --pty --hand` on
hil/scenarios/bringup.toml (the flywheel at rest, the cart held upright, nothing sent to
the firmware) with a cart file of our choosing: the truth.  .port is USART0, .hand(cmd)
sends a hand command and waits for its "ok" (hil/hand.py: `gimbal free`, `gimbal 0`)."""

import os

import sim_hand
from repo_paths import ROOT

SCENARIO = os.path.join(ROOT, "hil", "scenarios", "bringup.toml")
ELF = os.path.join(ROOT, "firmware", "build", "gyrocart.elf")
HIL = os.path.join(ROOT, "hil", "build", "gyrocart-hil")
SPEED = 30.0


def write_scenario(path, cart_path, noise=None, seed=None, params=None):
    """The bench scenario on the cart file cart_path; noise: {key: value} of its [noise]
    section (tilt_counts, gimbal_counts, gimbal_edge_counts, ...: docs/sim.md), seed: its
    noise seed, params: {wire name: raw} the firmware is given at boot ([firmware] params)."""
    with open(SCENARIO) as f:
        text = f.read()
    if params:
        assert text.count("\n[firmware]\n") == 1
        text = text.replace("\n[firmware]\n", "\n[firmware]\nparams = { %s }\n" % ", ".join(
            "%s = %d" % kv for kv in sorted(params.items())))
    head = 'cart = "%s"\n' % cart_path + ("seed = %d\n" % seed if seed is not None else "")
    tail = "\n[noise]\n" + "".join("%s = %r\n" % kv for kv in noise.items()) if noise else ""
    with open(path, "w") as f:
        f.write(head + text + tail)
    return path


class Sim(sim_hand.Sim):
    """sim_hand.Sim at SPEED, its arguments in this module's order."""

    def __init__(self, scenario, cwd, eeprom, extra=()):
        super().__init__(scenario, eeprom, cwd, SPEED, extra)
