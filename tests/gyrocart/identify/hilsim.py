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


def write_scenario(path, cart_path):
    with open(SCENARIO) as f:
        text = f.read()
    with open(path, "w") as f:
        f.write('cart = "%s"\n' % cart_path + text)
    return path


class Sim(sim_hand.Sim):
    """sim_hand.Sim at SPEED, its arguments in this module's order."""

    def __init__(self, scenario, cwd, eeprom, extra=()):
        super().__init__(scenario, eeprom, cwd, SPEED, extra)
