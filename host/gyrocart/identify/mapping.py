"""From fitted combinations to the cart file's fields (docs/identify.md, "What is fixed").

gimbal (experiment a): k5 -> cage.I_C22 = k5 - I_G11 - N^2 J_m (I_G11 and J_m at the
  values in force: J_m's prior, I_G11 the prior or as moved below); K_t -> gimbal_motor.K_t
  and K_e (one value in SI); tau_c, omega_c as they are.  b_m keeps its prior (the recorded
  angle sees only the total damping N^2 (K_t K_e / R_t + b_m): b_m is 0.3 % of it on the
  shipped cart), R and N are the person's measurements in the prior file.
flywheel (experiment b): I_G33 (wheel + rotor) -> wheel.I_G33 = I - J_m (J_m's prior);
  K_t -> wheel_motor.K_t and K_e; b_m, tau_c as they are; omega_c keeps its prior.
body (experiment c): J = k9 + k4 and k7 g -> body.d1 = (k7 - d2 (m_C + m_G)) / m_B and
  body.I_B11 = J - k4 - k8 - the load's part (k4, k8's other terms, the masses at the
  values in force: k4 the prior's, the new d1 in k8); m_B, d2 and the masses keep their
  priors (only k7 and J are seen).  I_B11's sigma comes from J's and k7 g's with their
  correlation (the fit's covariance).
A rigid body's principal moments obey the triangle inequality (cart.py checks it): when an
identified moment breaks it against priors, the priors move just enough (the wheel's I_G11
to I_G33 / 2, the cage's I_C11 and I_C33 to keep I_C22 <= I_C11 + I_C33 and each below the
sum of the others), and the file says so; I_G11 is moved before I_C22 is derived, so k5
stays what was identified.  A value the fit gives only to worse than MAX_REL (omega_c, the
width of the smoothed Coulomb law, on some carts) is written as not determined, prior kept.
"""

import math

from .body import body_fields
from .cartfile import Entries
from .flywheel import with_wheel
from .gimbal import with_gimbal

GIMBAL = "gimbal"
FLYWHEEL = "flywheel"
BODY = "body"
MARGIN = 1e-5        # a moved moment clears the triangle inequality by this (the file's 6 digits)
MIN_I_B11 = 0.5      # of the prior's I_B11: below, the body's unmeasured m_B moves (entries_for)
MAX_REL = 0.10       # a fitted value known to worse than this (1 sigma) is not determined: prior kept


def determined(res, key):
    return res.sigma[key] <= MAX_REL * abs(res.values[key])


def _vague(res, key, experiment):
    return "the %s experiment gives it only to +- %.0f %%" % (experiment, 100 * res.sigma[key] /
                                                             abs(res.values[key]))


def _triangle(e, section, what, mine, others, keys):
    """Move the two other principal moments `others` (values, in `keys` order) so that
    the identified moment `mine` keeps the body rigid; returns the new pair."""
    a, b = others
    if mine > (a + b) * (1.0 - MARGIN):
        f = mine / (a + b) * (1.0 + MARGIN)
        a, b = a * f, b * f
    if a > (mine + b) * (1.0 - MARGIN):
        a = (mine + b) * (1.0 - MARGIN)
    if b > (mine + a) * (1.0 - MARGIN):
        b = (mine + a) * (1.0 - MARGIN)
    for key, new, old in zip(keys, (a, b), others):
        if new != old:
            e.move(section, key, new, "moved so that the %s stays a rigid body with the "
                   "identified %s (not measured)" % (section if section != "body" else "body", what))
    return a, b


def entries_for(prior, gimbal=None, flywheel=None, body=None):
    """(Entries, identified Cart) from the FitResults of the experiments that ran."""
    e = Entries()
    cart = prior
    if flywheel is not None:
        v, s = flywheel.values, flywheel.sigma
        cart = with_wheel(cart, v)
        n_rotors = 2 if prior.double else 1
        I_wheel = v["I_G33"] - n_rotors * prior.wheel_motor.J_m
        e.fit("wheel", "I_G33", I_wheel, s["I_G33"], FLYWHEEL, "I_G33 + J_m = %.5g: J_m's prior "
              "taken off" % v["I_G33"])
        for key in ("K_t", "b_m", "tau_c"):
            e.fit("wheel_motor", key, v[key], s[key], FLYWHEEL)
        e.fit("wheel_motor", "K_e", v["K_t"], s["K_t"], FLYWHEEL, "K_e = K_t in SI")
        e.keep("wheel_motor", "omega_c", "the Coulomb law's width near rest is not seen at "
               "flywheel speeds")
        e.keep("wheel_motor", "J_m", "only I_G33 + J_m is seen")
        if I_wheel > 2.0 * cart.I_G11 * (1.0 - MARGIN):
            g11 = I_wheel / 2.0 * (1.0 + MARGIN)
            e.move("wheel", "I_G11", g11, "raised to I_G33 / 2 so that the wheel stays a "
                   "rigid body with the identified I_G33 (not measured)")
            cart = cart.with_(I_G11=g11)
    if gimbal is not None:
        v, s = dict(gimbal.values), gimbal.sigma
        if not determined(gimbal, "omega_c"):
            e.keep("gimbal_motor", "omega_c", _vague(gimbal, "omega_c", GIMBAL))
            v["omega_c"] = prior.gimbal_motor.omega_c
        cart = with_gimbal(cart, v)
        gm = prior.gimbal_motor
        I_C22 = v["k5"] - cart.I_G11 - gm.N ** 2 * gm.J_m
        e.fit("cage", "I_C22", I_C22, s["k5"], GIMBAL, "k5 = %.5g kg m^2 less I_G11 and N^2 J_m"
              % v["k5"])
        e.fit("gimbal_motor", "K_t", v["K_t"], s["K_t"], GIMBAL)
        e.fit("gimbal_motor", "K_e", v["K_t"], s["K_t"], GIMBAL, "K_e = K_t in SI")
        e.fit("gimbal_motor", "tau_c", v["tau_c"], s["tau_c"], GIMBAL)
        if determined(gimbal, "omega_c"):
            e.fit("gimbal_motor", "omega_c", v["omega_c"], s["omega_c"], GIMBAL)
        e.keep("gimbal_motor", "b_m", "not separable from the back-EMF damping by the angle alone")
        e.keep("gimbal_motor", "J_m", "only k5 = I_C22 + I_G11 + N^2 J_m is seen")
        c11, c33 = cart.I_C11, cart.I_C33
        if I_C22 > (c11 + c33) * (1.0 - MARGIN):
            f = I_C22 / (c11 + c33) * (1.0 + MARGIN)
            c11, c33 = c11 * f, c33 * f
        if c11 > (I_C22 + c33) * (1.0 - MARGIN):
            c11 = (I_C22 + c33) * (1.0 - MARGIN)
        if c33 > (I_C22 + c11) * (1.0 - MARGIN):
            c33 = (I_C22 + c11) * (1.0 - MARGIN)
        for key, new, old in (("I_C11", c11, cart.I_C11), ("I_C33", c33, cart.I_C33)):
            if new != old:
                e.move("cage", key, new, "moved so that the cage stays a rigid body with the "
                       "identified I_C22 (not measured)")
        cart = cart.with_(I_C11=c11, I_C33=c33)
    if body is not None:
        v = body.values
        I_B11, d1 = body_fields(cart, v)
        if I_B11 < MIN_I_B11 * prior.I_B11:
            # J holds less than the prior's m_B and d1 make of k8: the split is not seen, so
            # the unmeasured m_B moves (up: d1 = k7 / m_B shrinks, and k8 with it) until
            # I_B11 is the prior's share
            m_cg = cart.m_C + cart.m_G
            k7 = v["k7g"] / cart.g
            room = (v["J"] - cart.k["k4"] - cart.I_L11 - (cart.y_l ** 2 + cart.z_l ** 2) * cart.m_L
                    - MIN_I_B11 * prior.I_B11 - cart.d2 ** 2 * m_cg)
            if room > 0 and k7 > cart.d2 * m_cg:
                m_B = (k7 - cart.d2 * m_cg) ** 2 / room
                e.move("body", "m_B", m_B, "raised so that I_B11 stays positive with the identified "
                       "J and k7 (not measured: only k7 and J are seen)")
                cart = cart.with_(m_B=m_B)
                I_B11, d1 = body_fields(cart, v)
        g = cart.g
        # absolute covariance of (J, k7 g) from the fit's (of their logarithms)
        C = body.cov if body.cov is not None else [[body.rel("J") ** 2, 0.0], [0.0, body.rel("k7g") ** 2]]
        cJJ = C[0][0] * v["J"] ** 2
        ckk = C[1][1] * v["k7g"] ** 2
        cJk = C[0][1] * v["J"] * v["k7g"]
        dk = -2.0 * d1 / g                  # d I_B11 / d (k7 g), through k8 = m_B d1^2 + ...
        s_I = math.sqrt(max(cJJ + dk * dk * ckk + 2.0 * dk * cJk, 0.0))
        s_d1 = body.sigma["k7g"] / (g * cart.m_B)
        e.fit("body", "I_B11", I_B11, s_I, BODY, "J = k9 + k4 = %.5g kg m^2 less k4, k8 and the load's "
              "part" % v["J"])
        e.fit("body", "d1", d1, s_d1, BODY, "k7 g = %.5g N m: d1 with m_B, d2, m_C, m_G at their "
              "priors" % v["k7g"])
        if ("body", "m_B") not in e.moved:
            e.keep("body", "m_B", "only k7 = d1 m_B + d2 (m_C + m_G) is seen")
        b22, b33 = _triangle(e, "body", "I_B11", I_B11, (cart.I_B22, cart.I_B33), ("I_B22", "I_B33"))
        cart = cart.with_(I_B11=I_B11, d1=d1, I_B22=b22, I_B33=b33)
    return e, cart
