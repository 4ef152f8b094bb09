"""The harness boundary: plant angles -> encoder positions, bridge pins -> plant inputs.

Encoder positions go to the harness in quadrature states (one per x4 count) for the
tilt and gimbal and in pulses for the tachometer, as real numbers; the harness
moves linearly between the points we give and times every edge to the cycle
(docs/hil.md).  We give `n_sub` points per step on the plant's cubic Hermite
path (Plant.interpolate), so edges follow the curved trajectory inside the step.

    tilt state   = (tilt_sensor + tilt_offset) * tilt_cpr / 2 pi  (+ noise, + injected jump)
    gimbal state = (alpha + gimbal_offset) * gimbal_cpr / 2 pi
    tach pulses  = theta * (tach_cpr / 4) / 2 pi

(Cart.tilt_cpr etc. are x4 counts per revolution; the tach pin carries channel A only,
tach_cpr / 4 pulses per revolution, one rising edge each for Timer2).

The bridges: the harness reports, at the end of each step, each PWM channel's high
time per period (from the Timer1 registers), and the DIR/BRAKE pins - while the MCU does
not drive a pin (in reset, during the start-up time the fuses select, before motors_init)
the level of its external pull (board.h), and which inputs float with no pull at all
(read low here, and reported: BridgeMonitor).  The firmware
commits new commands once per tick, just after the tick interrupt's entry; the
runner puts its step boundaries just after that commit, so the values read at the
end of step k are the ones the bridge holds for all of step k+1.

Wiring mistakes (a scenario's [wiring] section, for the bring-up tests): an encoder
with A and B swapped counts the other way (its scale is negated; the index stays
where it is), a motor with its two leads swapped turns the other way for the same
bridge inputs (its duty is negated; brake stays brake).  The tachometer has one
channel and counts either way, so it has nothing to swap.
"""

import math

from . import board as _board
from . import harness as H

TWO_PI = 2.0 * math.pi
# mV at the ADC per A: firmware/board.h's shunt on pin 7 (BOARD_SENSE_MOHM) x amplifier gain
SENSE_MV_PER_A = _board.sense_mv_per_a()


class Wiring:
    """Which sensor or motor is wired reversed (all False: as designed)."""
    __slots__ = ("tilt_encoder", "gimbal_encoder", "gimbal_motor", "flywheel_motor")

    def __init__(self, tilt_encoder=False, gimbal_encoder=False, gimbal_motor=False,
                 flywheel_motor=False):
        self.tilt_encoder, self.gimbal_encoder = bool(tilt_encoder), bool(gimbal_encoder)
        self.gimbal_motor, self.flywheel_motor = bool(gimbal_motor), bool(flywheel_motor)

    @classmethod
    def from_scenario(cls, section):
        """From a Scenario.wiring dict ({"reverse_tilt_encoder": bool, ...}) or None."""
        if not section:
            return cls()
        return cls(**{k: section.get("reverse_" + k, False) for k in cls.__slots__})

    def reversed(self):
        return [k for k in self.__slots__ if getattr(self, k)]


AS_DESIGNED = Wiring()


class Bridge:
    __slots__ = ("gimbal_duty", "gimbal_brake", "wheel_duty", "wheel_brake")

    def __init__(self, gd=0.0, gb=False, wd=0.0, wb=False):
        self.gimbal_duty, self.gimbal_brake, self.wheel_duty, self.wheel_brake = gd, gb, wd, wb

    def gimbal_driving(self):
        """True when the gimbal bridge is driving the motor (not braked, not shorted-off)."""
        return self.gimbal_duty != 0.0 and not self.gimbal_brake


def bridge_from(out, wiring=AS_DESIGNED):
    """The bridge inputs the MCU holds at the end of a step (a harness StepOut), as the
    motors see them (a motor wired reversed sees the opposite duty).

    The plant's averaged winding law (model/motor.py winding_current) takes a signed duty
    and the BRAKE level: with BRAKE low the PWM-high part of the period drives (sign from
    DIRECTION) and the low part shorts the winding; with BRAKE high the PWM-high part
    shorts and the low part coasts - the LMD18201 data sheet's truth table (SNVS092,
    Table 1) row by row, which tests/gyrocart/hil/test_bridge_model.py states and checks."""
    top1 = out.pwm_top + 1
    pins = out.pins
    g = out.gimbal_high / top1
    w = out.wheel_high / top1
    if not pins & H.PIN_GIMBAL_DIR:
        g = -g
    if not pins & H.PIN_WHEEL_DIR:
        w = -w
    if wiring.gimbal_motor:
        g = -g
    if wiring.flywheel_motor:
        w = -w
    return Bridge(g, bool(pins & H.PIN_GIMBAL_BRAKE), w, bool(pins & H.PIN_WHEEL_BRAKE))


class Encoders:
    """Scales and offsets from the cart file; `jump_*` are injected count errors (faults)."""

    def __init__(self, cart, wiring=AS_DESIGNED):
        self.k_tilt = cart.tilt_cpr / TWO_PI            # counts per rad, as built (> 0)
        self.k_gimbal = cart.gimbal_cpr / TWO_PI
        # A/B swapped: the count runs the other way (the index stays at the same angle)
        self.s_tilt = -1.0 if wiring.tilt_encoder else 1.0
        self.s_gimbal = -1.0 if wiring.gimbal_encoder else 1.0
        self.k_tach = cart.tach_cpr / 4 / TWO_PI     # channel A pulses: one rising edge each
        self.tilt_offset = cart.tilt_offset
        self.gimbal_offset = cart.gimbal_offset
        self.jump_tilt = 0.0
        self.jump_gimbal = 0.0

    def tilt(self, tilt_angle):
        return self.s_tilt * (tilt_angle + self.tilt_offset) * self.k_tilt + self.jump_tilt

    def gimbal(self, alpha):
        return self.s_gimbal * (alpha + self.gimbal_offset) * self.k_gimbal + self.jump_gimbal

    def tach(self, theta):
        return theta * self.k_tach

    def tilt_count(self, tilt_angle):
        return math.floor(self.tilt(tilt_angle))

    def gimbal_count(self, alpha):
        return math.floor(self.gimbal(alpha))


# LMD18201 protection (data sheet SNVS092).  The current limit shuts the power switches
# off when the output current reaches about 10 A and retries periodically; under a
# lasting overload the chip cycles in and out of thermal shutdown, so the flag goes low.
I_LIMIT = 10.0                  # A, current-limit threshold (typical)
T_FLAG = 145.0                  # deg C junction: THERMAL FLAG goes low
T_SHUTDOWN = 170.0              # deg C junction: outputs off
T_AMBIENT = 25.0                # deg C, ASSUMED
THERMAL_TAU_S = 20.0            # ASSUMED: junction + case + heat sink, one time constant
TEMP_RES = 0.5                  # deg C: the highest junction temperature is reported to this


class BridgeMonitor:
    """Both LMD18201s as the chip protects itself, for the runner (one call per step).

    Junction temperature: first order, T' = (T_amb + theta P - T) / tau with the conduction
    loss P = i^2 2 R_ds(on) of the two conducting switches.  theta is not in the cart file:
    it is the heat sinking that makes the data sheet's continuous rating (I_continuous)
    settle exactly at the flag temperature - ASSUMED, as is tau.  The flag pin is low from
    T_FLAG or in a step in which the current limit tripped; from T_SHUTDOWN, and in a step
    whose current would pass I_LIMIT, the outputs are off (the motor coasts).

    It also keeps what the run's results report: the largest current, the time above
    I_continuous, the current-limit trips, the time the flag was low, and the time any
    bridge input floated (no MCU drive, no pull)."""

    def __init__(self, cart):
        br = cart.bridge
        self.cart = cart
        self.r_sw = 2.0 * br.R_ds_on
        self.i_cont = br.I_continuous
        self.theta = (T_FLAG - T_AMBIENT) / (br.I_continuous ** 2 * self.r_sw)
        self.temp = [T_AMBIENT, T_AMBIENT]            # gimbal, wheel junctions
        self.max_temp = [T_AMBIENT, T_AMBIENT]
        self.max_current = [0.0, 0.0]
        self.over_rating_s = [0.0, 0.0]
        self.limit_trips = [0, 0]
        self.flag_s = [0.0, 0.0]
        self.floating_s = 0.0
        self.first_floating = None
        self._tripped = [False, False]
        self._kp = self.theta * self.r_sw        # deg C per A^2 at the steady state
        self._quiet = (0.0, 0.0, T_AMBIENT, T_AMBIENT)
        gm, wm = cart.gimbal_motor, cart.wheel_motor
        # |emf| below these the current cannot reach I_LIMIT (|i| <= (V_s + |emf|) / R_t)
        self._emf_g = I_LIMIT * (gm.R + self.r_sw) - br.V_s
        self._emf_w = I_LIMIT * (wm.R + self.r_sw) - br.V_s
        self._kg = gm.K_e * gm.N
        self._kw = wm.K_e
        self._a = {}

    def limit(self, plant, bridge):
        """Before a step: (gimbal_off, wheel_off), True where that bridge's outputs are off
        for the step (current limit or thermal shutdown): the runner then coasts the motor."""
        tg, tw = self._tripped
        if tg or tw:
            self._tripped = [False, False]
        temp = self.temp
        g_off, w_off = temp[0] >= T_SHUTDOWN, temp[1] >= T_SHUTDOWN
        ad, om = plant.alphadot, plant.Omega
        # the plant's own winding law (Plant._current: model/motor.py winding_current)
        if abs(ad) * self._kg > self._emf_g and abs(plant._current(
                bridge.gimbal_duty, bridge.gimbal_brake, self.cart.gimbal_motor, self._kg * ad)) >= I_LIMIT:
            g_off = self._tripped[0] = True
        if abs(om) * self._kw > self._emf_w and abs(plant._current(
                bridge.wheel_duty, bridge.wheel_brake, self.cart.wheel_motor, self._kw * om)) >= I_LIMIT:
            w_off = self._tripped[1] = True
        return g_off, w_off

    def after(self, t, dt, i_gimbal, i_wheel, events):
        """After a step with winding currents i_gimbal, i_wheel (A): update the junctions;
        returns the LVL_* thermal-flag bits that are high (no warning)."""
        a = self._a.get(dt)
        if a is None:
            a = self._a[dt] = 1.0 - math.exp(-dt / THERMAL_TAU_S)
        temp = self.temp
        kp = self._kp
        tg = temp[0] = temp[0] + (T_AMBIENT + kp * i_gimbal * i_gimbal - temp[0]) * a
        tw = temp[1] = temp[1] + (T_AMBIENT + kp * i_wheel * i_wheel - temp[1]) * a
        ag, aw = abs(i_gimbal), abs(i_wheel)
        # the common step: nothing new to record
        if ag <= self._quiet[0] and aw <= self._quiet[1] and tg <= self._quiet[2] and \
                tw <= self._quiet[3] and not (self._tripped[0] or self._tripped[1]):
            return H.LVL_GIMBAL_THERMAL | H.LVL_WHEEL_THERMAL
        levels = H.LVL_GIMBAL_THERMAL | H.LVL_WHEEL_THERMAL
        for k, ai, tj, bit in ((0, ag, tg, H.LVL_GIMBAL_THERMAL), (1, aw, tw, H.LVL_WHEEL_THERMAL)):
            if ai > self.max_current[k]:
                self.max_current[k] = ai
            if ai > self.i_cont:
                self.over_rating_s[k] += dt
            if tj > self.max_temp[k]:
                self.max_temp[k] = tj
            if self._tripped[k]:
                self.limit_trips[k] += 1
                if self.limit_trips[k] == 1:
                    events.append((t, "over-current: %s bridge current limit (%.1f A)"
                                   % (("gimbal", "wheel")[k], I_LIMIT)))
            if self._tripped[k] or tj >= T_FLAG:
                levels &= ~bit
                self.flag_s[k] += dt
        # below these (largest current so far, the rating; the highest junction temperature
        # so far plus TEMP_RES, the flag) a step changes no record
        self._quiet = (min(self.max_current[0], self.i_cont), min(self.max_current[1], self.i_cont),
                       min(self.max_temp[0] + TEMP_RES, T_FLAG), min(self.max_temp[1] + TEMP_RES, T_FLAG))
        return levels

    def floating(self, t, dt, mask, events):
        """A step in which bridge inputs (HIL_PIN_* mask) floated: no drive, no pull."""
        self.floating_s += dt
        if self.first_floating is None:
            self.first_floating = t
            events.append((t, "bridge inputs floating (no pull): 0x%02x" % mask))

    def summary(self):
        return {
            "max_current_a": {"gimbal": round(self.max_current[0], 3), "wheel": round(self.max_current[1], 3)},
            "over_rating_s": {"gimbal": round(self.over_rating_s[0], 4), "wheel": round(self.over_rating_s[1], 4)},
            "current_limit_trips": {"gimbal": self.limit_trips[0], "wheel": self.limit_trips[1]},
            "thermal_flag_s": {"gimbal": round(self.flag_s[0], 4), "wheel": round(self.flag_s[1], 4)},
            "max_junction_c": {"gimbal": round(self.max_temp[0], 2), "wheel": round(self.max_temp[1], 2)},
            "floating_s": round(self.floating_s, 4),
        }


def sense_mv(current):
    """Current-sense voltage (mV) of an LMD18201 carrying `current` A, clipped to the ADC range."""
    return int(min(5000.0, abs(current) * SENSE_MV_PER_A))


def wheel_supply_scale(plant_cfg, t):
    """The flywheel bridge's supply as a fraction of the cart file's V_s at scenario time t
    (scenario [plant] wheel_supply_*): 1 until wheel_supply_at_s, then falling linearly
    over wheel_supply_ramp_s to wheel_supply_to.  The runner multiplies the wheel's PWM
    duty by it: with the averaged sign-magnitude PWM the winding sees duty x V_s, so a
    supply k V_s and duty d is the same as the full supply at duty k d."""
    t0 = plant_cfg["wheel_supply_at_s"]
    if t0 < 0 or t < t0:
        return 1.0
    to, ramp = plant_cfg["wheel_supply_to"], plant_cfg["wheel_supply_ramp_s"]
    if ramp <= 0 or t >= t0 + ramp:
        return to
    return 1.0 + (to - 1.0) * (t - t0) / ramp
