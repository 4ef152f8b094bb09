"""The experiments on the cart: preconditions, what the person holds, what is sent, what
is recorded (the firmware's capture at the tick rate: gyrocart.device.capture).

Safety: nothing here arms the cart to balance or saves a parameter.  The body experiment
needs the cart balancing: the person arms it (`gyrocart arm`) and lets go before; identify
only steps the law's trim m2 (a LIVE parameter, RAM only) and puts it back in every case.  The gimbal is driven
only by MOTOR_TEST pulses (bounded and ended by the firmware itself, refused while
balancing); the flywheel by the firmware's own spin-up (ARM in INIT starts SPINUP only),
with three spin-up parameters changed in RAM and put back in every case.  On any error or
Ctrl-C a running pulse is stopped (the gimbal braked), the spin-up stopped (DISARM: INIT,
the flywheel coasting), the parameters put back, and a running capture is stopped by the
capture itself.
"""

import numpy as np

from .. import exits
from ..device import names
from ..device.errors import DeviceError, DeviceRefused
from ..errors import UsageError
from ..progress import progress
from . import plan

STILL_RPM = 30           # the flywheel is at rest below this
TILT_MAX_DEG = 10.0      # the cart held upright within this
REST_RECORDS = 1         # a gimbal segment must begin with a record at rest before its pulse
PRE_TICKS = 20           # ticks recorded before each pulse (the MOTOR_TEST request's latency)
MIN_SETTLE_MS = 150      # of plan.SETTLE_MS, the least kept after a pulse when the buffer is short


class Prompt:
    """The person: say(text), and ask(tag, text) waits for Enter (Quit on 'q' or end)."""

    def __init__(self, answers, out):
        self.answers, self.out = answers, out

    def say(self, text):
        self.out.write(text + "\n")
        self.out.flush()

    def ask(self, tag, text):
        self.out.write("[%s] %s\n  (Enter = go, q = quit) > " % (tag, text))
        self.out.flush()
        line = self.answers.readline()
        if not line or line.strip().lower() == "q":
            self.out.write("\n")
            raise Quit("identify: stopped at [%s]: nothing was changed on the cart" % tag)


class Quit(DeviceError):
    """The person stopped the session (q, or no more answers)."""

    exit_status = exits.INTERRUPTED


def snapshot(cart):
    """One telemetry sample: state, phi, alpha, wheel_rpm now."""
    with cart.stream(50) as s:
        x = next(iter(s.samples(count=1)), None)
    if x is None:
        raise DeviceError("identify: no telemetry from the cart")
    return x


def tilt_deg(cart, counts):
    from ..device.units import Encoders
    p = cart.get([n for n in ("tilt_cpr", "gimbal_cpr", "gimbal_gear") if n in cart.params().by_name])
    return Encoders.from_params(p).tilt_deg(counts)


def check_idle(cart, what):
    """The preconditions every experiment shares: INIT, flywheel at rest, cart upright."""
    x = snapshot(cart)
    if x.state != names.INIT:
        raise DeviceRefused("identify %s: the cart is in %s; it must be in INIT (not armed, flywheel "
                            "stopped): `gyrocart stop` first" % (what, names.state_name(x.state)))
    if abs(x.wheel_rpm) >= STILL_RPM:
        raise DeviceRefused("identify %s: the flywheel turns at %d rpm; wait until it has stopped"
                            % (what, x.wheel_rpm))
    tilt = tilt_deg(cart, x.phi)
    if abs(tilt) > TILT_MAX_DEG:
        raise DeviceRefused("identify %s: the cart leans %.1f deg; hold it upright (within %g deg)"
                            % (what, tilt, TILT_MAX_DEG))
    return x


WHEEL_AT_SPEED = 0.05    # the body experiment wants the flywheel within this of wheel_rpm


def check_balancing(cart, what="body"):
    """The body experiment's preconditions: BALANCING, the flywheel at its wheel_rpm, the
    cart near upright."""
    x = snapshot(cart)
    if x.state != names.BALANCING:
        raise DeviceRefused("identify %s: the cart is in %s; it must be balancing: hold it upright, "
                            "`gyrocart arm`, let go, then run the body experiment"
                            % (what, names.state_name(x.state)))
    target = cart.get(["wheel_rpm"])["wheel_rpm"] if "wheel_rpm" in cart.params().by_name else None
    if target and abs(x.wheel_rpm - target) > WHEEL_AT_SPEED * target:
        raise DeviceRefused("identify %s: the flywheel turns at %d rpm, not at its wheel_rpm %d: wait "
                            "until it is at speed" % (what, x.wheel_rpm, target))
    tilt = tilt_deg(cart, x.phi)
    if abs(tilt) > TILT_MAX_DEG:
        raise DeviceRefused("identify %s: the cart leans %.1f deg (more than %g)" % (what, tilt, TILT_MAX_DEG))
    return x


BODY_CHANNELS = ("phi", "alpha", "gimbal_duty", "wheel_duty", "wheel_count")


def body_experiment(cart, person, steps=None):
    """Steps of the law's trim m2 while the cart balances; returns [dict(phi, alpha,
    gimbal_duty (law sense), wheel_duty, wheel_count (unwrapped))], one per step, counts and PWM steps
    per tick.  m2 is put back to the value found, whatever happens (error, Ctrl-C, the
    cart falling); the cart is left in the state it was in."""
    capture = _capture()
    steps = plan.BODY_STEPS if steps is None else steps
    check_balancing(cart)
    table = cart.params()
    if "m2" not in table.by_name:
        raise UsageError("identify body: this firmware has no m2")
    m2 = table.lookup("m2")
    (base,) = cart.get_raw([m2])
    sign = int(cart.get(["gmotor_sign"])["gmotor_sign"]) if "gmotor_sign" in table.by_name else 1
    room = cart.capture_status().capacity // len(BODY_CHANNELS)
    records = min(room, plan.BODY_RECORDS)
    if records < plan.BODY_MIN_RECORDS:
        raise DeviceRefused("identify body: the cart's capture buffer holds %d records of %d channels; "
                            "the body experiment needs %d" % (room, len(BODY_CHANNELS), plan.BODY_MIN_RECORDS))
    person.ask("identify.body",
               "BODY: the cart balances by itself now: hands off the cart, the cage and the flywheel, "
               "nothing for it to lean on, but stay ready to catch it. The trim m2 steps %s duty "
               "(the gimbal moves to a new angle, the cart sways briefly); %.0f s in all."
               % (", ".join("%+d" % v for v in steps), plan.body_seconds(steps)))
    segs = []
    try:
        for i, value in enumerate(steps):
            raw = int(max(m2.min, min(m2.max, base + value)))
            progress("body step %d of %d: m2 %+d" % (i + 1, len(steps), raw))
            rec = capture(cart, BODY_CHANNELS, records, during=lambda: cart.set_raw([(m2, raw)]))
            state = snapshot(cart).state
            if state != names.BALANCING:
                raise DeviceRefused("identify body: the cart stopped balancing at step %d (now %s): "
                                    "m2 put back, nothing written" % (i + 1, names.state_name(state)))
            segs.append(dict(phi=np.asarray(rec["phi"]), alpha=np.asarray(rec["alpha"]),
                             gimbal_duty=np.asarray(rec["gimbal_duty"]) * sign,
                             wheel_duty=np.asarray(rec["wheel_duty"]),
                             wheel_count=unwrap16(rec["wheel_count"])))
            _rest(cart, plan.BODY_REST_MS)
    finally:
        try:
            cart.set_raw([(m2, base)])
        except Exception as exc:
            raise DeviceError("identify body: could not put m2 back to %d (%s): it holds the "
                              "experiment's value in RAM until the cart restarts (the EEPROM was "
                              "not written)" % (base, exc)) from None
    return segs


def _stop_motor(cart):
    try:
        cart.motor_test(0, 1)
    except Exception:        # the error in flight is the one to report
        pass


def _capture():
    # the capture module arrives with the firmware's capture (docs/protocol.md, "Capture")
    try:
        from ..device.capture import capture
    except ImportError:
        raise UsageError("identify: this version of the tool has no capture (needed to record "
                         "at the tick rate)") from None
    return capture


def gimbal_experiment(cart, person, scale=1.0):
    """Run the gimbal pulses; returns [dict(duty (law sense, steps), alpha (counts), tick)]."""
    capture = _capture()
    check_idle(cart, "gimbal")
    sign = int(cart.get(["gmotor_sign"])["gmotor_sign"]) if "gmotor_sign" in cart.params().by_name else 1
    pulses = plan.gimbal_pulses(scale)
    person.ask("identify.gimbal",
               "GIMBAL: hold the cart upright and still, the flywheel at rest; leave the gimbal "
               "free (hands off the cage and the flywheel). %d short motor pulses swing it up to "
               "about 40 deg either way, %.0f s in all." % (len(pulses), plan.gimbal_seconds(scale)))
    # records of 2 channels the cart's buffer holds (it shrinks as the firmware's static
    # data grows): a record's settling after the pulse is cut to fit, the pulse never
    room = cart.capture_status().capacity // 2
    longest = max(ms for _, ms in pulses)
    if PRE_TICKS + longest + MIN_SETTLE_MS > room:
        raise DeviceRefused("identify gimbal: the cart's capture buffer holds %d records of 2 channels; "
                            "the longest pulse needs %d" % (room, PRE_TICKS + longest + MIN_SETTLE_MS))
    segs = []
    try:
        for i, (duty, ms) in enumerate(pulses):
            progress("gimbal pulse %d of %d: duty %+d for %d ms" % (i + 1, len(pulses), duty, ms))
            rec = capture(cart, ["alpha", "gimbal_duty"], min(PRE_TICKS + ms + plan.SETTLE_MS, room),
                          during=lambda: cart.motor_test(duty, ms))
            u = rec["gimbal_duty"] * sign
            a = rec["alpha"]
            if not np.any(u != 0):
                raise DeviceRefused("identify gimbal: pulse %d did not run (the gimbal at its "
                                    "alpha_limit?)" % (i + 1))
            first = int(np.argmax(u != 0))
            if not at_rest_before(a, first):
                progress("gimbal pulse %d: the gimbal was not at rest when it began: left out" % (i + 1))
                continue
            segs.append(dict(duty=u, alpha=a, tick=rec["tick"]))
            _rest(cart, plan.REST_MS)
    except BaseException:
        _stop_motor(cart)
        raise
    if len(segs) < len(pulses) // 2:
        raise DeviceRefused("identify gimbal: only %d of %d pulses usable (the gimbal kept "
                            "moving: is it free, the cart held still?)" % (len(segs), len(pulses)))
    return segs


def at_rest_before(alpha, first):
    """Was the gimbal at rest over the records before the pulse began (record `first`; at
    least REST_RECORDS of them)?  At rest is within one count: an encoder that stopped on the edge between two
    counts may chatter between them with the least vibration (a real cart's does; so does
    the HIL's with position noise), and that is still rest - the fit's offset per pulse
    takes the half count."""
    if first < REST_RECORDS:
        return False
    before = np.asarray(alpha[:first])
    return int(before.max()) - int(before.min()) <= 1


def _rest(cart, ms):
    """Let `ms` ms of the cart's time pass (its own ticks: a simulated cart may run at
    another pace than the wall clock)."""
    with cart.stream(200) as s:
        for _ in s.samples(ticks=ms):
            pass


def unwrap16(v):
    """An i16 counter that wraps, as a steadily counting int array."""
    v = np.asarray(v, dtype=np.int64)
    d = np.diff(v)
    d = (d + 32768) % 65536 - 32768
    return np.concatenate([[v[0]], v[0] + np.cumsum(d)])


SPIN_PARAMS = ("wheel_ramp", "wheel_kp", "wheel_duty")


def flywheel_experiment(cart, person, duty=plan.WHEEL_DUTY, spin_s=plan.SPIN_S, coast_s=plan.COAST_S):
    """Spin-up at a fixed duty, then the coast-down; returns dict(ticks, duty, count, ms).

    The firmware's own spin-up (SPINUP) is a speed loop following a ramp; with the ramp and
    the loop's gain at their maxima (RAM only, put back afterwards) it drives the wheel at
    exactly wheel_duty until the speed nears wheel_rpm (the capture shows the duty of every
    record: the fit uses the run at wheel_duty only).  DISARM (STOP outside BALANCING) then
    lets it coast.  The cart is never armed to balance: ARM in INIT only starts the spin-up."""
    capture = _capture()
    check_idle(cart, "flywheel")
    table = cart.params()
    missing = [n for n in SPIN_PARAMS if n not in table.by_name]
    if missing:
        raise UsageError("identify flywheel: this firmware has no %s" % ", ".join(missing))
    infos = [table.lookup(n) for n in SPIN_PARAMS]
    before = list(zip(infos, cart.get_raw(infos)))
    duty = int(min(duty, table.lookup("wheel_duty").max))
    changed = [(table.lookup("wheel_ramp"), table.lookup("wheel_ramp").max),
               (table.lookup("wheel_kp"), table.lookup("wheel_kp").max),
               (table.lookup("wheel_duty"), duty)]
    ms = int(round(spin_s * 1000))
    ticks = int(round((spin_s + coast_s) * 1000)) + 200
    dec = plan.WHEEL_DECIMATE
    room = cart.capture_status().capacity // 2
    while ticks // dec > room:
        dec += 1
    person.ask("identify.flywheel",
               "FLYWHEEL: hold the cart upright and still, and hold the gimbal still at its centre "
               "(the spinning flywheel pushes it when the cart moves). The flywheel is driven for "
               "%.0f s at %d %% duty, then coasts; %.0f s in all." % (
                   spin_s, round(100 * (duty + 1) / 800), spin_s + coast_s))
    try:
        cart.set_raw(changed)

        def drive():
            _rest(cart, 200)          # records at rest before the drive begins
            state = cart.arm()        # INIT: starts the spin-up (SPINUP), never balancing
            if state not in (names.SPINUP, names.READY):
                raise DeviceRefused("identify flywheel: the cart went to %s instead of SPINUP"
                                    % names.state_name(state))
            progress("flywheel driven at %d steps for %.1f s" % (duty, ms / 1000.0))
            _rest(cart, ms)
            cart.disarm()             # STOP: INIT, the flywheel coasts
            progress("flywheel coasting, recorded for %.1f s" % coast_s)
        rec = capture(cart, ["wheel_duty", "wheel_count"], ticks, decimate=dec, during=drive)
    finally:
        _idle_and_restore(cart, before)
    d = np.asarray(rec["wheel_duty"])
    if not np.any(d > 0):
        raise DeviceRefused("identify flywheel: the flywheel was not driven")
    tick = rec["tick"] - rec["tick"][0]
    return dict(ticks=tick, duty=d, count=unwrap16(rec["wheel_count"]), ms=ms)


def _idle_and_restore(cart, before):
    """Back to INIT (the flywheel coasting) and the spin-up parameters as they were."""
    try:
        if snapshot(cart).state != names.INIT:
            cart.disarm()
    except Exception:        # still put the parameters back; the error in flight is reported
        pass
    try:
        cart.set_raw(before)
    except Exception as exc:
        raise DeviceError("identify flywheel: could not put back %s (%s): they hold the "
                          "experiment's values in RAM until the cart restarts (the EEPROM was "
                          "not written)" % (", ".join(p.name for p, _ in before), exc)) from None
