"""The cart as the HIL harness runs it: motors, bridges, sensors and a fixed-step integrator.

    plant = Plant(cart)                      # upright, wheel at the cart's speed
    plant.step(1e-3, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0)
    plant.phi, plant.alpha, plant.phidot, plant.alphadot, plant.Omega, plant.theta, plant.tilt

Duties are signed in [-1, 1] (sign-magnitude PWM: the sign is the LMD18201 DIR pin, the
magnitude the PWM duty); brake is the BRAKE pin (see motor.py for what that does).
Inputs are held over the step (the firmware updates them once per control tick).

Integration: one classical RK4 step per call (`substeps` to subdivide).  The fastest
mechanical mode is the nutation, w_n = H/sqrt(J k5), 41 rad/s for the scaled cart, so
w_n dt = 0.04 at dt = 1 ms and RK4's local error (w dt)^5/120 is about 1e-9.  The next
fastest are the closed-loop damping pole (about C_alpha/k5, ~100/s), the sensor's 80 Hz
low-pass (503/s) and the smoothed Coulomb friction (N tau_c/(omega_c k5), ~60/s): the
largest lambda dt is 0.5, inside RK4's stability limit 2.78 and accurate to ~3e-4 per
step for the sensor filter.  Winding inductance is neglected (motor.py).

Encoder edges inside a step: the positions (phi, alpha, theta, tilt) and their rates are
kept at both ends of the last step (`p0, v0, p1, v1`), so `interpolate(s)` gives the
cubic Hermite position at fraction s of the step and `edges(channel)` the fractions at
which a sensor count changes.
"""

import math

from .dynamics import make_accel
from .sensors import TWO_PI, count

CHANNELS = ("tilt", "gimbal", "tach")


class Plant:
    def __init__(self, cart, phi=0.0, alpha=0.0, phidot=0.0, alphadot=0.0, Omega=None,
                 psidot=None, sigma=None, substeps=1):
        self.cart = cart
        self.substeps = int(substeps)
        self._accel = make_accel(cart, psidot, sigma, dynamic_omega=True)
        self._wc = TWO_PI * cart.tilt_bandwidth_hz
        self.t = 0.0
        self.phi, self.alpha, self.phidot, self.alphadot = float(phi), float(alpha), float(phidot), float(alphadot)
        self.Omega = float(cart.Omega if Omega is None else Omega)
        self.theta = 0.0          # wheel angle relative to the cage, rad (tachometer)
        self.tilt = self.phi      # tilt sensor's low-pass output, rad (before offset/quantization)
        self.i_gimbal = 0.0       # winding currents at the start of the last step, A
        self.i_wheel = 0.0
        self.M_u = 0.0            # gimbal torque and wheel torque at the start of the last step, N m
        self.M_w = 0.0
        self.overcurrent = False  # a winding current exceeded the bridge's I_peak in the last step
        self._ends()
        self.p0, self.v0 = self.p1, self.v1

    # ---- state at the ends of the step, for interpolation ----
    def _ends(self):
        self.p1 = (self.phi, self.alpha, self.theta, self.tilt)
        self.v1 = (self.phidot, self.alphadot, self.Omega, self._wc * (self.phi - self.tilt))

    def _motor_lin(self, duty, brake, motor):
        """(i0, i1) with current = i0 + i1*emf, or None when brake needs the exact (coast) law."""
        Rt = motor.R + 2.0 * self.cart.bridge.R_ds_on
        if not brake:
            return max(-1.0, min(1.0, duty)) * self.cart.bridge.V_s / Rt, -1.0 / Rt
        if abs(duty) >= 1.0:
            return 0.0, -1.0 / Rt
        return None

    def step(self, dt, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0):
        """Advance by dt seconds with the bridge inputs held."""
        from .motor import winding_current
        c = self.cart
        gm, wm, br = c.gimbal_motor, c.wheel_motor, c.bridge
        accel = self._accel
        wc = self._wc
        tanh = math.tanh
        Ng = gm.N
        gKe, gKt, gbm, gtc, gwc = gm.K_e * Ng, gm.K_t * Ng, gm.b_m * Ng * Ng, gm.tau_c * Ng, gm.omega_c / Ng
        nw = 2.0 if c.double else 1.0     # one wheel motor per wheel
        wKe, wKt, wbm, wtc, wwc = wm.K_e, wm.K_t * nw, wm.b_m * nw, wm.tau_c * nw, wm.omega_c
        lg = self._motor_lin(gimbal_duty, gimbal_brake, gm)
        lw = self._motor_lin(wheel_duty, wheel_brake, wm)
        if lg is None:
            gd = max(-1.0, min(1.0, gimbal_duty))
            def ig(emf):
                return winding_current(gd, True, emf, gm, br)
        else:
            g0, g1 = lg
            def ig(emf):
                return g0 + g1 * emf
        if lw is None:
            wd = max(-1.0, min(1.0, wheel_duty))
            def iw(emf):
                return winding_current(wd, True, emf, wm, br)
        else:
            w0, w1 = lw
            def iw(emf):
                return w0 + w1 * emf
        Fd = float(F_d)

        if lg is not None and lw is not None:
            # linear current law: torque = A + B*speed - friction, folded per step for speed
            gA, gB = gKt * g0, gKt * g1 * gKe - gbm
            wA, wB = wKt * w0, wKt * w1 * wKe - wbm

            def f(phi, alpha, phid, alphad, Om, tilt):
                phidd, alphadd, Omd = accel(phi, alpha, phid, alphad, Om,
                                            gA + gB * alphad - gtc * tanh(alphad / gwc), Fd,
                                            wA + wB * Om - wtc * tanh(Om / wwc))
                return phidd, alphadd, Omd, wc * (phi - tilt)
        else:
            def f(phi, alpha, phid, alphad, Om, tilt):
                Mu = gKt * ig(gKe * alphad) - gbm * alphad - gtc * tanh(alphad / gwc)
                Mw = wKt * iw(wKe * Om) - wbm * Om - wtc * tanh(Om / wwc)
                phidd, alphadd, Omd = accel(phi, alpha, phid, alphad, Om, Mu, Fd, Mw)
                return phidd, alphadd, Omd, wc * (phi - tilt)

        self.p0, self.v0 = self.p1, self.v1
        # currents and torques at the start of the step (reported, not integrated)
        i_g, i_w = ig(gKe * self.alphadot), iw(wKe * self.Omega)
        self.i_gimbal, self.i_wheel = i_g, i_w
        self.M_u = gKt * i_g - gbm * self.alphadot - gtc * tanh(self.alphadot / gwc)
        self.M_w = wKt * i_w - wbm * self.Omega - wtc * tanh(self.Omega / wwc)
        self.overcurrent = abs(i_g) > br.I_peak or abs(i_w) > br.I_peak

        x1, x2, v1, v2, Om, th, ti = (self.phi, self.alpha, self.phidot, self.alphadot,
                                      self.Omega, self.theta, self.tilt)
        n = self.substeps
        h = dt / n
        hh = 0.5 * h
        h6 = h / 6.0
        for _ in range(n):
            a1, b1, o1, t1 = f(x1, x2, v1, v2, Om, ti)
            a2, b2, o2, t2 = f(x1 + hh * v1, x2 + hh * v2, v1 + hh * a1, v2 + hh * b1, Om + hh * o1, ti + hh * t1)
            va, vb, oa = v1 + hh * a1, v2 + hh * b1, Om + hh * o1
            a3, b3, o3, t3 = f(x1 + hh * va, x2 + hh * vb, v1 + hh * a2, v2 + hh * b2, Om + hh * o2, ti + hh * t2)
            vc, vd, ob = v1 + hh * a2, v2 + hh * b2, Om + hh * o2
            ve, vf, oc = v1 + h * a3, v2 + h * b3, Om + h * o3
            a4, b4, o4, t4 = f(x1 + h * vc, x2 + h * vd, ve, vf, oc, ti + h * t3)
            x1 += h6 * (v1 + 2.0 * (va + vc) + ve)
            x2 += h6 * (v2 + 2.0 * (vb + vd) + vf)
            th += h6 * (Om + 2.0 * (oa + ob) + oc)
            v1 += h6 * (a1 + 2.0 * (a2 + a3) + a4)
            v2 += h6 * (b1 + 2.0 * (b2 + b3) + b4)
            Om += h6 * (o1 + 2.0 * (o2 + o3) + o4)
            ti += h6 * (t1 + 2.0 * (t2 + t3) + t4)
        self.phi, self.alpha, self.phidot, self.alphadot, self.Omega, self.theta, self.tilt = x1, x2, v1, v2, Om, th, ti
        self.t += dt
        self._dt = dt
        self._ends()

    # ---- sensors ----
    def counts(self):
        """(tilt, gimbal, tach) encoder counts now."""
        c = self.cart
        return (count(self.tilt, c.tilt_cpr, c.tilt_offset),
                count(self.alpha, c.gimbal_cpr, c.gimbal_offset),
                count(self.theta, c.tach_cpr))

    def interpolate(self, s):
        """Cubic Hermite (phi, alpha, theta, tilt) at fraction s in [0, 1] of the last step."""
        dt = getattr(self, "_dt", 0.0)
        s2, s3 = s * s, s * s * s
        h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2
        return tuple(h00 * p0 + h10 * dt * v0 + h01 * p1 + h11 * dt * v1
                     for p0, v0, p1, v1 in zip(self.p0, self.v0, self.p1, self.v1))

    def edges(self, channel):
        """[(s, count), ...]: fractions s of the last step at which the channel's count
        changed, and the count from then on, in time order.  Assumes the angle is monotonic
        within the step (a reversal inside one step only loses edge pairs, never the net count)."""
        c = self.cart
        idx, cpr, off = {"tilt": (3, c.tilt_cpr, c.tilt_offset),
                         "gimbal": (1, c.gimbal_cpr, c.gimbal_offset),
                         "tach": (2, c.tach_cpr, 0.0)}[channel]
        n0 = count(self.p0[idx], cpr, off)
        n1 = count(self.p1[idx], cpr, off)
        if n0 == n1:
            return []
        dt = getattr(self, "_dt", 0.0)
        p0, v0, p1, v1 = self.p0[idx], self.v0[idx] * dt, self.p1[idx], self.v1[idx] * dt
        up = n1 > n0
        out = []
        for n in (range(n0 + 1, n1 + 1) if up else range(n0, n1, -1)):
            level = n * TWO_PI / cpr - off            # boundary crossed into count n (up) or out of n (down)
            # bisection on the Hermite cubic (monotonic by assumption)
            lo, hi = 0.0, 1.0
            for _ in range(30):
                s = 0.5 * (lo + hi)
                s2, s3 = s * s, s * s * s
                p = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * v0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * v1
                if (p < level) == up:
                    lo = s
                else:
                    hi = s
            out.append((0.5 * (lo + hi), n if up else n - 1))
        return out
