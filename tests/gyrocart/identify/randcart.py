"""Carts drawn at random around the shipped one, and the prior a person would start from.

draw(seed): every mechanical and motor value of scaled-cart.toml times a factor drawn
uniformly in [0.5, 1.5] (seeded numpy Generator), friction included, K_e with K_t's factor
(one constant in SI); redrawn until the file is a cart (the triangle inequality of each
body's moments).  The encoders, the bridge, g and the operating speed stay.
prior_for(truth): the shipped file with what a person measures before identifying (the
winding resistances with an ohmmeter, the gear ratio from the gearhead's label) copied
from the truth; everything else at the shipped ASSUMED values.
"""

import re

import numpy as np

from gyrocart.model.cart import SCALED_CART, parse_cart
from gyrocart.tomlfile import tomllib

VARIED = {
    "body": ("m_B", "I_B11", "I_B22", "I_B33", "d1"),
    "cage": ("m_C", "I_C11", "I_C22", "I_C33"),
    "wheel": ("m_G", "I_G11", "I_G33", "d2"),
    "gimbal_motor": ("R", "K_t", "N", "b_m", "tau_c", "omega_c", "J_m"),
    "wheel_motor": ("R", "K_t", "b_m", "tau_c", "omega_c", "J_m"),
}
MEASURED = {"gimbal_motor": ("R", "N"), "wheel_motor": ("R",)}


def shipped_text():
    return open(SCALED_CART).read()


def set_values(text, values):
    """The file's text with {(section, key): value} replaced, comments kept."""
    out, sec = [], ""
    for line in text.splitlines():
        m = re.match(r"^\s*\[([A-Za-z0-9_]+)\]", line)
        if m:
            sec = m.group(1)
        m = re.match(r"^(\s*)([A-Za-z0-9_]+)(\s*=\s*)([^#\n]*?)(\s*#.*)?$", line)
        if m and (sec, m.group(2)) in values:
            line = "%s%s%s%r%s" % (m.group(1), m.group(2), m.group(3), float(values[(sec, m.group(2))]),
                                  m.group(5) or "")
        out.append(line)
    return "\n".join(out) + "\n"


def draw(seed):
    """(text, Cart) of a random cart."""
    rng = np.random.default_rng(seed)
    text = shipped_text()
    doc = tomllib.loads(text)
    while True:
        vals = {}
        for sec, keys in VARIED.items():
            for key in keys:
                vals[(sec, key)] = doc[sec][key] * rng.uniform(0.5, 1.5)
            if "K_e" in doc[sec]:
                vals[(sec, "K_e")] = vals[(sec, "K_t")] / doc[sec]["K_t"] * doc[sec]["K_e"]
        new = set_values(text, vals)
        try:
            return new, parse_cart(tomllib.loads(new), "random cart %d" % seed)
        except Exception:
            continue


def prior_for(truth_text):
    """(text, Cart) of the prior: shipped values, the measured ones from the truth."""
    doc = tomllib.loads(truth_text)
    vals = {(sec, key): doc[sec][key] for sec, keys in MEASURED.items() for key in keys}
    text = set_values(shipped_text(), vals)
    return text, parse_cart(tomllib.loads(text), "prior")


def top_rpm(cart):
    """The flywheel's steady speed (rpm) at full duty: its motor's torque at the supply
    against its back-EMF, viscous and Coulomb friction (model/motor.py's steady state)."""
    m, b = cart.wheel_motor, cart.bridge
    R_t = m.R + 2 * b.R_ds_on
    W = (b.V_s * m.K_t / R_t - m.tau_c) / (m.K_t * m.K_e / R_t + m.b_m)
    return W * 30.0 / 3.141592653589793


def operating_speed(text, keep=0.96, lower_to=0.85):
    """(text, Cart) with the flywheel's operating speed wheel.Omega_rpm lowered, when it
    is above `keep` of the speed the wheel motor reaches at full duty (the shipped cart
    runs at 5000 of its 5230 rpm: 0.956), to `lower_to` of that speed (to 100 rpm): the
    operating speed is the person's choice (like the gains), and a drawn motor with a
    larger back-EMF constant may not reach the shipped 5000 rpm at all (the firmware then
    never gets to READY).  Unchanged otherwise."""
    cart = parse_cart(tomllib.loads(text), "cart")
    rpm = tomllib.loads(text)["wheel"]["Omega_rpm"]
    top = top_rpm(cart)
    if rpm <= keep * top:
        return text, cart
    new = set_values(text, {("wheel", "Omega_rpm"): 100.0 * int(lower_to * top / 100.0)})
    return new, parse_cart(tomllib.loads(new), "cart")
