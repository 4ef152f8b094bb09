"""From fitted combinations to the cart file's fields (docs/identify.md, "What is fixed").

gimbal (experiment a): k5 -> cage.I_C22 = k5 - I_G11 - N^2 J_m (I_G11 and J_m at the
  values in force: J_m's prior, I_G11 the prior or as moved below); K_t -> gimbal_motor.K_t
  and K_e (one value in SI); tau_c, omega_c as they are.  b_m keeps its prior (the recorded
  angle sees only the total damping N^2 (K_t K_e / R_t + b_m): b_m is 0.3 % of it on the
  shipped cart), R and N are the person's measurements in the prior file.
flywheel (experiment b): I_G33 (wheel + rotor) -> wheel.I_G33 = I - J_m (J_m's prior);
  K_t -> wheel_motor.K_t and K_e; b_m, tau_c as they are; omega_c keeps its prior.
A rigid body's principal moments obey the triangle inequality (cart.py checks it): when an
identified moment breaks it against priors, the priors move just enough (the wheel's I_G11
to I_G33 / 2, the cage's I_C11 and I_C33 to keep I_C22 <= I_C11 + I_C33 and each below the
sum of the others), and the file says so; I_G11 is moved before I_C22 is derived, so k5
stays what was identified.  A value the fit gives only to worse than MAX_REL (omega_c, the
width of the smoothed Coulomb law, on some carts) is written as not determined, prior kept.
"""

from .cartfile import Entries
from .flywheel import with_wheel
from .gimbal import with_gimbal

GIMBAL = "gimbal"
FLYWHEEL = "flywheel"
MARGIN = 1e-5        # a moved moment clears the triangle inequality by this (the file's 6 digits)
MAX_REL = 0.10       # a fitted value known to worse than this (1 sigma) is not determined: prior kept


def determined(res, key):
    return res.sigma[key] <= MAX_REL * abs(res.values[key])


def _vague(res, key, experiment):
    return "the %s experiment gives it only to +- %.0f %%" % (experiment, 100 * res.sigma[key] /
                                                             abs(res.values[key]))


def entries_for(prior, gimbal=None, flywheel=None):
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
    return e, cart
