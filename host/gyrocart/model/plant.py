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
fastest are the closed-loop damping pole (about C_alpha/k5, ~100/s), the smoothed Coulomb
friction (N^2 tau_c/(omega_c k5), ~370/s) and the sensor's 80 Hz low-pass (503/s): the
largest lambda dt is 0.5, inside RK4's stability limit 2.78 and accurate to ~3e-4 per
step for the sensor filter.  Measured against scipy's DOP853: angles within 1 urad after
300 steps, and two substeps cut the error 45-fold.  Winding inductance is neglected (motor.py).

Encoder edges inside a step: the positions (phi, alpha, theta, tilt) and their rates are
kept at both ends of the last step (`p0, v0, p1, v1`), so `interpolate(s)` gives the
cubic Hermite position at fraction s of the step and `edges(channel)` the fractions at
which a sensor count changes.
"""

import math

from .dynamics import make_accel
from .motor import winding_current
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
        self._last = (0.0, False, 0.0, False, self.alphadot, self.Omega)
        self._ends()
        self.p0, self.v0 = self.p1, self.v1

    # ---- state at the ends of the step, for interpolation ----
    def _ends(self):
        self.p1 = (self.phi, self.alpha, self.theta, self.tilt)
        self.v1 = (self.phidot, self.alphadot, self.Omega, self._wc * (self.phi - self.tilt))

    def _torque_law(self, duty, brake, motor, n_motors, ratio):
        """(A, B, exact) with torque = A + B*speed - Coulomb(speed) at the output shaft, or
        exact = a function current(emf) when BRAKE needs the coast law (slow path)."""
        br = self.cart.bridge
        Rt = motor.R + 2.0 * br.R_ds_on
        Kt = motor.K_t * ratio * n_motors
        visc = motor.b_m * ratio * ratio * n_motors
        emf_per_speed = motor.K_e * ratio
        d = max(-1.0, min(1.0, duty))
        if not brake:
            return Kt * d * br.V_s / Rt, -Kt * emf_per_speed / Rt - visc, None
        if abs(d) >= 1.0:
            return 0.0, -Kt * emf_per_speed / Rt - visc, None
        return 0.0, -visc, lambda emf: Kt * winding_current(d, True, emf, motor, br)

    def _current(self, duty, brake, motor, emf):
        return winding_current(max(-1.0, min(1.0, duty)), brake, emf, motor, self.cart.bridge)

    def step(self, dt, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0):
        """Advance by dt seconds with the bridge inputs held.  Duties are clipped to [-1, 1];
        F_d (N) is the disturbance force at b, positive toward positive phi."""
        c = self.cart
        gm, wm = c.gimbal_motor, c.wheel_motor
        accel = self._accel
        wc = self._wc
        tanh = math.tanh
        Ng = gm.N
        nw = 2.0 if c.double else 1.0     # one wheel motor per wheel
        gtc, gwc = gm.tau_c * Ng, gm.omega_c / Ng
        wtc, wwc = wm.tau_c * nw, wm.omega_c
        gA, gB, gX = self._torque_law(gimbal_duty, gimbal_brake, gm, 1.0, Ng)
        wA, wB, wX = self._torque_law(wheel_duty, wheel_brake, wm, nw, 1.0)
        Fd = float(F_d)
        if gX is None and wX is None:
            def f(phi, alpha, phid, alphad, Om, tilt):
                phidd, alphadd, Omd = accel(phi, alpha, phid, alphad, Om,
                                            gA + gB * alphad - gtc * tanh(alphad / gwc), Fd,
                                            wA + wB * Om - wtc * tanh(Om / wwc))
                return phidd, alphadd, Omd, wc * (phi - tilt)
        else:
            gKe, wKe = gm.K_e * Ng, wm.K_e

            def f(phi, alpha, phid, alphad, Om, tilt):
                Mu = gA + gB * alphad - gtc * tanh(alphad / gwc) + (gX(gKe * alphad) if gX else 0.0)
                Mw = wA + wB * Om - wtc * tanh(Om / wwc) + (wX(wKe * Om) if wX else 0.0)
                phidd, alphadd, Omd = accel(phi, alpha, phid, alphad, Om, Mu, Fd, Mw)
                return phidd, alphadd, Omd, wc * (phi - tilt)

        self.p0, self.v0 = self.p1, self.v1
        x1, x2, v1, v2, Om, th, ti = (self.phi, self.alpha, self.phidot, self.alphadot,
                                      self.Omega, self.theta, self.tilt)
        # currents and torques at the start of the step are computed on demand (properties)
        self._last = (gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, v2, Om)

        n = self.substeps
        h = dt / n
        hh = 0.5 * h
        h6 = h / 6.0
        for _ in range(n):
            a1, b1, o1, t1 = f(x1, x2, v1, v2, Om, ti)
            va, vb, oa = v1 + hh * a1, v2 + hh * b1, Om + hh * o1
            a2, b2, o2, t2 = f(x1 + hh * v1, x2 + hh * v2, va, vb, oa, ti + hh * t1)
            vc, vd, ob = v1 + hh * a2, v2 + hh * b2, Om + hh * o2
            a3, b3, o3, t3 = f(x1 + hh * va, x2 + hh * vb, vc, vd, ob, ti + hh * t2)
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
        self.p1 = (x1, x2, th, ti)
        self.v1 = (v1, v2, Om, wc * (x1 - ti))

    # ---- currents and torques at the start of the last step (computed when asked) ----
    @property
    def i_gimbal(self):
        """Gimbal winding current, A."""
        gd, gb, _, _, ad, _ = self._last
        gm = self.cart.gimbal_motor
        return self._current(gd, gb, gm, gm.K_e * gm.N * ad)

    @property
    def i_wheel(self):
        """Wheel winding current (each motor), A."""
        _, _, wd, wb, _, Om = self._last
        return self._current(wd, wb, self.cart.wheel_motor, self.cart.wheel_motor.K_e * Om)

    @property
    def M_u(self):
        """Gimbal torque at the cage, N m."""
        from .motor import output_torque
        gd, gb, _, _, ad, _ = self._last
        return output_torque(max(-1.0, min(1.0, gd)), gb, ad, self.cart.gimbal_motor, self.cart.bridge)[0]

    @property
    def M_w(self):
        """Torque on the wheel(s) about c3, N m."""
        from .motor import output_torque
        _, _, wd, wb, _, Om = self._last
        n = 2.0 if self.cart.double else 1.0
        return n * output_torque(max(-1.0, min(1.0, wd)), wb, Om, self.cart.wheel_motor, self.cart.bridge)[0]

    @property
    def overcurrent(self):
        """True if a winding current exceeded the bridge's I_peak at the start of the last step."""
        ip = self.cart.bridge.I_peak
        return abs(self.i_gimbal) > ip or abs(self.i_wheel) > ip

    @property
    def state(self):
        """A dict of the state (SI units) and the last step's currents and torques."""
        return dict(t=self.t, phi=self.phi, alpha=self.alpha, phidot=self.phidot, alphadot=self.alphadot,
                    Omega=self.Omega, theta=self.theta, tilt=self.tilt, i_gimbal=self.i_gimbal,
                    i_wheel=self.i_wheel, M_u=self.M_u, M_w=self.M_w, overcurrent=self.overcurrent)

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
        dp = p1 - p0
        # the Hermite cubic in power form: p(s) = c0 + c1 s + c2 s^2 + c3 s^3
        c0, c1 = p0, v0
        c2 = 3.0 * dp - 2.0 * v0 - v1
        c3 = -2.0 * dp + v0 + v1
        for n in (range(n0 + 1, n1 + 1) if up else range(n0, n1, -1)):
            level = n * TWO_PI / cpr - off            # boundary crossed into count n (up) or out of n (down)
            # Newton from the linear guess.  It converges quadratically, so stopping after a
            # correction below 1e-6 leaves an error of order 1e-12 of a step (an AVR clock
            # cycle is 6e-5 of a 1 ms step)
            s = (level - p0) / dp
            step = 1.0
            for _ in range(6):
                dr = c1 + s * (2.0 * c2 + 3.0 * c3 * s)
                if dr == 0.0:
                    break
                step = (c0 + s * (c1 + s * (c2 + s * c3)) - level) / dr
                s -= step
                if -1e-6 < step < 1e-6:
                    break
            if not (0.0 <= s <= 1.0) or abs(step) >= 1e-6:
                lo, hi = 0.0, 1.0            # not monotonic enough for Newton: bisect
                for _ in range(40):
                    s = 0.5 * (lo + hi)
                    if (c0 + s * (c1 + s * (c2 + s * c3)) < level) == up:
                        lo = s
                    else:
                        hi = s
                s = 0.5 * (lo + hi)
            out.append((s, n if up else n - 1))
        return out
