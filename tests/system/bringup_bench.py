"""The bench of the bring-up tests: the simulated cart on a pty with a hand channel
(`gyrocart sim --pty --hand`), `gyrocart bringup` run as a child process, and a
scripted person between them who reads each prompt, does with the simulated hand
what the prompt asks (tilt, move the gimbal, let go of it, look at the flywheel),
waits until the hand has done it in simulated time, and answers.

The person knows only the physical conventions the prompts state ("tilt it to its
RIGHT", "does it turn COUNTERCLOCKWISE?"), never which wire the scenario reversed:
what bringup finds comes from the simulated encoders and motors.
"""

import os
import re
import select
import subprocess
import sys
import time

import sim_hand
from repo_paths import ROOT
SCENARIOS = os.path.join(ROOT, "hil", "scenarios")
CART = os.path.join(ROOT, "host", "gyrocart", "data", "scaled-cart.toml")
REPLY_TIMEOUT = 0.5       # s per attempt (the tool's default 0.1 s is for real hardware)
SPEED = 8.0               # paced at most this fast; the tool reads in cart time
TAG = re.compile(r"\[([a-z.]+)\][^\[]*> $", re.S)


def write_cart(path, tilt_offset_rad):
    """The scaled cart with its tilt index off upright by `tilt_offset_rad`."""
    text = open(CART).read()
    new, n = re.subn(r"(\[tilt_encoder\][^\[]*?\noffset\s*=\s*)[-0-9.eE]+", r"\g<1>%r" % tilt_offset_rad, text)
    assert n == 1, "tilt_encoder offset not found in the cart file"
    with open(path, "w") as f:
        f.write(new)
    return path


def wiring_toml(reverse):
    return "\n[wiring]\n" + "".join("reverse_%s = true\n" % r for r in reverse)


def write_scenario(path, base, reverse=(), cart=None, extra=""):
    """hil/scenarios/BASE.toml with a [wiring] section (and a cart file) added."""
    text = open(os.path.join(SCENARIOS, base + ".toml")).read()
    if cart:
        text = 'cart = "%s"\n' % cart + text
    with open(path, "w") as f:
        f.write(text + wiring_toml(reverse) + extra)
    return path


class Sim(sim_hand.Sim):
    """sim_hand.Sim at this bench's SPEED."""

    def __init__(self, scenario, eeprom, cwd, extra=()):
        super().__init__(scenario, eeprom, cwd, SPEED, extra)


# What the person does for each prompt (tag -> list of hand commands), then answers "".
ACTIONS = {
    "tilt.index": ["tilt 4", "tilt -4", "tilt 4", "tilt 0"],
    "tilt.upright": ["tilt 0"],
    "tilt.right": ["tilt 10"],
    "gimbal.rest": ["tilt 0", "gimbal 0"],
    "gimbal.forward": ["gimbal 20"],
    "motor.pulse": ["gimbal 0", "gimbal free"],
    "flywheel.start": ["gimbal 0"],
    "flywheel.hold": ["tilt 0", "gimbal free"],
    "flywheel.nudge": ["tilt 2"],
}
AFTER = {   # done after answering (the prompt asked for it along with the question)
    "flywheel.direction": ["tilt 0", "gimbal 0"],
}


def run_bringup(sim, log, extra=(), timeout=240, repeat=(), eye=True):
    """Run `gyrocart bringup` against the sim as the scripted person, who answers `r`
    (repeat) the first time each tag in `repeat` is asked, and, with eye=False, cannot
    tell which way the flywheel turns (only the gyroscope check then decides).
    Returns (exit status, stdout text, [tags asked in order])."""
    repeat = set(repeat)
    # a generous reply timeout: the simulated cart answers late when the machine is busy
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "--port", sim.port, "bringup",
                             "--timeout", str(REPLY_TIMEOUT), "--log", log] + list(extra),
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out, tags = b"", []
    end = time.monotonic() + timeout
    try:
        while True:
            r, _, _ = select.select([proc.stdout], [], [], max(0.0, end - time.monotonic()))
            if not r:
                raise AssertionError("bringup stuck; output so far:\n" + out.decode())
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                break
            out += chunk
            m = TAG.search(out.decode(errors="replace"))
            if not m or not out.endswith(b"> "):
                continue
            tag = m.group(1)
            tags.append(tag)
            if tag.endswith(".retry"):
                answer = "q"                  # a step failed: stop, the test reports it
            elif tag == "flywheel.direction":
                for cmd in AFTER[tag]:
                    sim.hand(cmd)
                answer = ("y" if sim.hand("look").split()[-1] == "ccw" else "n") if eye else "r"
            elif tag in repeat:
                repeat.discard(tag)
                answer = "r"
            elif tag == "save.confirm":
                answer = "y"
            else:
                for cmd in ACTIONS.get(tag, []):
                    sim.hand(cmd)
                answer = ""
            proc.stdin.write((answer + "\n").encode())
            proc.stdin.flush()
            out += b"<" + answer.encode() + b">\n"
        err = proc.stderr.read().decode()
        status = proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return status, out.decode() + err, tags


BALANCE = """name = "after-bringup"
description = "the cart bringup set up, released from phi0 = 2 deg"
duration = {duration}
seed = 1
{cart}
[initial]
phi_deg = 2.0
alpha_deg = 0.0
flywheel = "{flywheel}"
hold_s = {hold}

[firmware]
# the scaled cart's parameters as in hil/scenarios/balance.toml; the signs and the trim
# are NOT sent: they are what the EEPROM holds
# (wheel_ramp 5000 rpm/s: from rest the motor's own limit, READY after ~2.6 s of hold)
params = {{ gimbal_cpr = 2000, gimbal_gear = 1510, alpha_limit = 3000, wheel_duty = 799, wheel_kp = 2560, wheel_ki = 800, wheel_ramp = 5000 }}

[gains]
K_alpha = -0.1434
C_alpha = 0.05578
K_phi = 3.1765

[criteria]
final_state = "balancing"
settle_within_s = {settle}
settle_tol_deg = 1.0
max_phi_deg = 6.0
"""


def write_balance(path, reverse=(), cart=None, from_rest=False):
    """A balance run of the same (mis)wired cart.  With from_rest the firmware spins the
    flywheel up itself while the cart is held (its direction is then the motor's)."""
    text = BALANCE.format(duration=3.0, settle=2.5, cart='cart = "%s"' % cart if cart else "",
                          flywheel="rest" if from_rest else "at_speed",
                          hold=3.0 if from_rest else 0.5)
    with open(path, "w") as f:
        f.write(text + wiring_toml(reverse))
    return path


def run_balance(scenario, eeprom, cwd):
    """`gyrocart sim SCENARIO --eeprom EEPROM --json`: (exit status, summary dict)."""
    import json
    r = subprocess.run([sys.executable, "-m", "gyrocart", "sim", scenario, "--eeprom", eeprom,
                        "--json"], capture_output=True, text=True, cwd=cwd, timeout=300)
    try:
        doc = json.loads(r.stdout)
    except ValueError:
        raise AssertionError("gyrocart sim: %s %s" % (r.stdout, r.stderr))
    return r.returncode, doc
