"""Helpers for the model tests: cart documents built in code (no files needed)."""

import copy
import math
import random

try:
    import tomllib
except ImportError:
    import tomli as tomllib

from gyrocart.model.cart import SCALED_CART, parse_cart


def scaled_doc():
    with open(SCALED_CART, "rb") as f:
        return tomllib.load(f)


def random_doc(rng, configuration="single", load=True, curve=True):
    """A cart document with every parameter random (positive where it must be)."""
    doc = copy.deepcopy(scaled_doc())
    doc["configuration"] = configuration
    u = rng.uniform
    doc["g"] = u(5, 15)
    # principal moments within a factor 2 of each other: the triangle inequality
    # every rigid body obeys (the cart loader refuses others) always holds
    def moments(lo):
        return u(lo, 2 * lo), u(lo, 2 * lo), u(lo, 2 * lo)
    I1, I2, I3 = moments(0.03)
    doc["body"] = dict(m_B=u(1, 5), I_B11=I1, I_B22=I2, I_B33=I3, d1=u(-0.05, 0.2))
    I1, I2, I3 = moments(4e-4)
    doc["cage"] = dict(m_C=u(0.1, 1), I_C11=I1, I_C22=I2, I_C33=I3)
    I_G11 = u(1e-4, 1e-3)
    doc["wheel"] = dict(m_G=u(0.1, 1), I_G11=I_G11, I_G33=I_G11 * u(0.3, 2), d2=u(-0.05, 0.2),
                        Omega_rpm=u(-6000, 6000))
    if load:
        I1, I2, I3 = moments(0.005)
        doc["load"] = dict(m_L=u(0.1, 2), I_L11=I1, I_L22=I2,
                           I_L33=I3, x_l=u(-0.1, 0.1), y_l=u(-0.1, 0.1), z_l=u(-0.1, 0.2))
    if curve:
        doc["track"] = dict(kind="curve", r=rng.choice([-1, 1]) * u(0.5, 3), d_w=u(0.1, 0.5),
                            speed=u(-2, 2), gamma=0.0)
    doc["gimbal_motor"]["J_m"] = u(0, 1e-5)
    doc["wheel_motor"]["J_m"] = u(0, 1e-5)
    return doc


def random_cart(seed, **kw):
    return parse_cart(random_doc(random.Random(seed), **kw), "random-%d" % seed)
