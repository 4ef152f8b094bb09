"""PWM, DIR/BRAKE, LED, THERMAL FLAG inputs, ADC and the flywheel tachometer, through the pins.

The motor outputs are checked in the states the real firmware reaches (supervisor.h):
INIT brakes the gimbal and lets the flywheel coast, SPINUP drives the flywheel,
BALANCING drives the gimbal.  To know the exact duty the driver is given, the law's
gains and the friction compensation (dither, observer) are set to 0 over the protocol, so the
gimbal duty is M_2 (control.h: rounded bias, no other term), and the flywheel loop is
made to saturate at wheel_duty.  What
the test then checks is the driver: Timer1 registers (read back by the harness) and
the DIR/BRAKE pins for each command, per motors.h.
"""

import fwstate
import hilclient as hc
import link
from fwstate import TICK
from gyrocart.protocol import messages

DRIVE, BRAKE, COAST = 0, 1, 2
TOP = 799
MOTOR_PINS = hc.PIN_GIMBAL_DIR | hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_DIR | hc.PIN_WHEEL_BRAKE
INIT, SPINUP, READY, BALANCING = 0, 1, 2, 3


def outputs(c, ticks=2):
    """Run whole ticks; the step's (gimbal_high, wheel_high, motor pins), after checking
    that the output was constant over the step (average == end value)."""
    c.step(TICK)                      # the next tick commits the command of the last one
    c.step(ticks * TICK)
    r = c.last
    # one sample per 800 cycles on the harness's timeline (one may fall on the boundary)
    assert r.n_duty_samples >= ticks * TICK // 800 - 1
    assert r.gimbal_high_sum == r.gimbal_high * r.n_duty_samples
    assert r.wheel_high_sum == r.wheel_high * r.n_duty_samples
    assert r.pwm_top == TOP                   # fast PWM mode 14, clock running: 20 kHz
    return r.gimbal_high, r.wheel_high, r.pins & MOTOR_PINS


def test_startup_coasts_both_bridges_until_init_brakes_the_gimbal(fw_elf, syms):
    """From motors_init to the first tick both bridges coast (PWM low, BRAKE high: every
    switch off).  PWM low with BRAKE low - what the pins held before - turns both sourcing
    switches on (LMD18201 truth table) and brakes a flywheel still turning after a
    watchdog reset.  The first tick commits INIT: gimbal braked on purpose (PWM high,
    BRAKE high), flywheel coasting."""
    coast = (0, 0, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_BRAKE)
    with link.Cart(fw_elf, syms) as c:
        states = []
        while True:
            s = c.step(2000)
            r = c.last
            out = (r.gimbal_high, r.wheel_high, r.pins & MOTOR_PINS)
            if out not in ((0, 0, 0), coast):
                break
            states.append(out)
            assert s["ticks"] == 0 and c.cycle < link.BOOT_MAX
        # pins not driven (reset, C start-up: < 2 ms), then coasting until what changed
        # them: the first tick (it commits at its start, counts itself at its end)
        first = states.index(coast)
        assert first * 2000 <= 30000 and set(states[first:]) == {coast}, states
        assert s["ticks"] <= 1 and c.step(4000)["ticks"] == 1
        assert r.pwm_top == TOP
        assert outputs(c) == (TOP + 1, 0, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_BRAKE)


def test_a_reversal_goes_through_one_disconnected_tick(fw_elf, syms):
    """DIRECTION never changes while the timer drives a bridge's PWM (its edges fall at any
    instant relative to the commit): a change of sign is committed as one tick with the
    PWM disconnected (low) and the old direction, then the new direction with the PWM."""
    with link.Cart(fw_elf, syms, ["last_out", "cmd_gimbal"]) as c:
        c.boot()
        tab = link.balancing(c, gains_zero=True, m2=300)
        c.step(3 * TICK)
        assert (c.state["cmd_gimbal"]["com"] != 0, c.state["cmd_gimbal"]["dir"] != 0) == (True, True)
        c.send(messages.param_set(200, [(tab["m2"].id, -300)]))
        seen = []
        for _ in range(40):
            s = c.step(TICK)
            cmd = s["cmd_gimbal"]
            seen.append((cmd["com"] != 0, cmd["dir"] != 0, bool(c.last.pins & hc.PIN_GIMBAL_DIR)))
            if seen[-1][:2] == (True, False):
                break
        # planned commands: connected forwards, then disconnected forwards, then
        # connected backwards - never connected with a direction change in between
        plans = [p[:2] for p in seen]
        assert plans[-2:] == [(False, True), (True, False)], seen
        assert c.state["last_out"]["gimbal_duty"] == -300


def test_duty_dir_brake_through_the_states(fw_elf, syms):
    with link.Cart(fw_elf, syms, ["last_out"]) as c:
        c.boot()
        tab = link.table(c)
        # gimbal duty = m2; flywheel loop saturates at wheel_duty as soon as the set point
        # ramps above the (still) wheel
        link.set_params(c, tab, {"k_alpha": 0, "c_alpha": 0, "k_phi": 0, "k_phidot": 0, "dither": 0, "obs_hz": 0,
                                 "m2": 400, "duty_max": TOP, "wheel_kp": 32767,
                                 "wheel_ki": 0, "wheel_duty": 250})
        assert outputs(c) == (TOP + 1, 0, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_BRAKE)   # INIT

        r = c.ask(messages.arm)
        assert (r.status, r.state) == (0, SPINUP)
        c.until(lambda c: c.state["last_out"]["wheel_duty"] == 250, 60)
        # flywheel driven forwards at 250 (high for 251 counts), gimbal still braked
        assert outputs(c) == (TOP + 1, 251, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_DIR)

        link.set_params(c, tab, {"wmotor_sign": -1})
        c.step(TICK)
        assert c.state["last_out"]["wheel_duty"] == -250
        assert outputs(c) == (TOP + 1, 251, hc.PIN_GIMBAL_BRAKE)          # DIR low
        link.set_params(c, tab, {"wmotor_sign": 1})

        # the index, and the wheel at speed: READY, then BALANCING
        c.step(TICK, tilt=1.5)
        c.step(TICK, tilt=0.5)
        c.wheel_rpm(6000, tab["wheel_cpr"].default)
        c.until(lambda c: c.state["last_out"]["state"] == READY, 40, cycles=4 * TICK)
        # above its set point the flywheel loop gives duty 0: the flywheel coasts
        # (OC1B off, BRAKE high), rather than being braked by the bridge
        c.until(lambda c: c.state["last_out"]["wheel_duty"] == 0, 40)
        W = hc.PIN_WHEEL_BRAKE
        assert outputs(c) == (TOP + 1, 0, hc.PIN_GIMBAL_BRAKE | W)
        r = c.ask(messages.arm)
        assert (r.status, r.state) == (0, BALANCING)
        assert outputs(c) == (401, 0, hc.PIN_GIMBAL_DIR | W)

        cases = [
            ({"m2": -TOP}, -TOP, (TOP + 1, 0, W)),                  # 100 %, DIR low
            ({"m2": TOP}, TOP, (TOP + 1, 0, hc.PIN_GIMBAL_DIR | W)),
            ({"m2": 1}, 1, (2, 0, hc.PIN_GIMBAL_DIR | W)),           # shortest pulse
            ({"m2": 0}, 0, (0, 0, W)),                              # disconnected, low
            ({"m2": 100, "gmotor_sign": -1}, -100, (101, 0, W)),
            ({"m2": 300, "duty_max": 200, "gmotor_sign": 1}, 200, (201, 0, hc.PIN_GIMBAL_DIR | W)),
        ]
        for params, duty, expected in cases:
            # signs and the duty clamp are of class idle: set in READY, then re-armed
            idle = any(tab[n].cls == messages.ParamClass.IDLE for n in params)
            (link.set_params_rearmed if idle else link.set_params)(c, tab, params)
            c.step(TICK)
            assert c.state["last_out"]["gimbal_duty"] == duty, params
            assert outputs(c) == expected, params

        r = c.ask(messages.disarm)                  # BALANCING -> READY: gimbal braked
        assert (r.status, r.state) == (0, READY)
        assert outputs(c) == (TOP + 1, 0, hc.PIN_GIMBAL_BRAKE | W)
        r = c.ask(messages.disarm)                  # READY -> INIT: flywheel coasts
        assert (r.status, r.state) == (0, INIT)
        assert outputs(c) == (TOP + 1, 0, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_BRAKE)


def test_duty_average_sees_a_change_mid_step(fw_elf, syms):
    """The commit happens at a tick, inside a step spanning several ticks; the average
    over the step lies strictly between the old and the new duty."""
    with link.Cart(fw_elf, syms, ["last_out"]) as c:
        c.boot()
        tab = link.balancing(c, gains_zero=True, m2=0)
        assert outputs(c)[0] == 0
        c.send(messages.param_set(200, [(tab["m2"].id, 600)]))
        c.step(8 * TICK)
        r = c.last
        assert c.state["last_out"]["state"] == BALANCING
        assert r.gimbal_high == 601
        avg = r.gimbal_high_sum / r.n_duty_samples
        assert 0 < avg < 601


def test_status_led_blinks_at_1hz(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, [])
    with h:
        levels = []
        for _ in range(25):                       # 2.5 s in 100 ms steps
            r = h.step(100 * TICK)
            levels.append(bool(r.pins & hc.PIN_STATUS_LED))
        toggles = sum(a != b for a, b in zip(levels, levels[1:]))
        assert 4 <= toggles <= 5                  # every 500 ticks


def test_gimbal_duty_outside_balancing_is_within_the_edge_budget(fw_elf, syms):
    """Outside BALANCING the gimbal moves freely, and a free-running gimbal motor's encoder
    edges (about 136k/s at full duty) are more than the decoder takes (60k/s measured
    clean): the edge budget allows GIMBAL_FREE_DUTY_MAX = 799 * 40k / 136k = 235.  Only a
    bring-up pulse drives the gimbal there, and the firmware takes at most MT_DUTY_MAX =
    200 (checked against 235 at build time, logic/motortest.c; no run-time cap is left to
    test): the largest pulse of either sign reaches the bridge as asked, a larger one is
    refused and leaves the gimbal braked."""
    top = messages.MOTOR_TEST_DUTY_MAX
    assert top <= 235
    with link.Cart(fw_elf, syms, ["last_out"]) as c:
        c.boot()
        for duty in (top, -top):
            r = c.ask(messages.motor_test, duty, 500)
            assert r.status == 0, r
            c.step(3 * TICK)
            assert c.state["last_out"]["state"] == INIT
            assert c.state["last_out"]["gimbal_duty"] == duty and c.last.gimbal_high == top + 1
        assert c.ask(messages.motor_test, 0, 0).status == 0            # stop
        c.step(3 * TICK)
        braked = c.last.gimbal_high
        assert c.state["last_out"]["gimbal_duty"] == 0 and braked != top + 1
        r = c.ask(messages.motor_test, top + 1, 500)
        assert r.status == messages.Status.E_BAD_VALUE, r
        c.step(3 * TICK)
        assert c.state["last_out"]["gimbal_duty"] == 0 and c.last.gimbal_high == braked
        # while balancing the law's duty is not bound by it (duty_max, 600 by default, applies)
        link.balancing(c, gains_zero=True, m2=500)
        c.step(3 * TICK)
        assert c.last.gimbal_high == 501


def test_status_led_is_active_low(fw_elf, syms):
    """The Robostix's own LED on PG3 lights with the pin low (its published support
    header: "setting the pin to 0 turns the LED on"): steady lit (pin low) while
    BALANCING, dark (pin high) in FAULT."""
    with link.Cart(fw_elf, syms, ["last_out"]) as c:
        c.boot()
        link.balancing(c)
        lit = []
        for _ in range(6):
            c.step(100 * TICK)
            lit.append(not c.last.pins & hc.PIN_STATUS_LED)
        assert c.state["last_out"]["state"] == BALANCING and all(lit)
        c.step(20 * TICK, levels=hc.LVL_WHEEL_THERMAL)          # gimbal bridge too hot
        assert c.state["last_out"]["state"] == 5                # FAULT
        dark = []
        for _ in range(12):
            c.step(100 * TICK)
            dark.append(bool(c.last.pins & hc.PIN_STATUS_LED))
        assert all(dark)


def test_thermal_flags_and_adc_reach_the_tick(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, ["tick_in"])
    with h:
        fwstate.boot(h, w)
        s = w.decode(h.step(3 * TICK, adc_mv=(754, 2500)))["tick_in"]
        assert s["thermal"] == 0
        # ADC = Vin * 1024 / Vref (datasheet), Vref = AVCC = 5 V; allow the 1 LSB of rounding
        assert abs(s["adc0"] - 754 * 1024 / 5000) <= 1
        assert abs(s["adc1"] - 2500 * 1024 / 5000) <= 1
        s = w.decode(h.step(2 * TICK, levels=hc.LVL_WHEEL_THERMAL))["tick_in"]
        assert s["thermal"] == 0x01                 # gimbal flag asserted (pin low)
        s = w.decode(h.step(2 * TICK, levels=hc.LVL_GIMBAL_THERMAL))["tick_in"]
        assert s["thermal"] == 0x02
        s = w.decode(h.step(2 * TICK, levels=0))["tick_in"]
        assert s["thermal"] == 0x03


def test_flywheel_tach_counts_in_timer2(fw_elf, syms):
    """7.25 pulses per tick: Timer2 (clocked from T2) counts every rising edge; the tick's
    per-tick edge count is 7 or 8 and sums to the pulses given."""
    h, w = fwstate.start(fw_elf, syms, ["tick_in", "tach_last"])
    with h:
        s = w.decode(fwstate.boot(h, w))
        start = s["tach_last"]
        pos, per_tick = 0.0, []
        for _ in range(40):
            pos += 7.25
            s = w.decode(h.step(TICK, wheel=[(TICK, pos)]))
            per_tick.append(s["tick_in"]["wheel_edges"])
        s = w.decode(h.step(2 * TICK))
        assert set(per_tick[2:]) <= {7, 8}
        assert (s["tach_last"] - start) % 256 == int(pos) % 256
