"""Fault injectors, registered by kind: what a scenario's [[fault]] does to one step.

As a simulator's fault parameters (ArduPilot SITL's SIM_*), each kind names one
injector class in INJECTORS; the scenario loader accepts exactly these kinds
(scenario.parse_scenario), and a new kind is one class with @injector("name").

An injector is built from its scenario entry (a dict: t, duration, kind and the
kind's own keys) and, each step its time window covers, applies itself to the
step's StepFaults: the thermal flag levels, the pokes into the MCU's memory, the
tilt encoder stuck, encoder jumps.  The runner calls, per step, `for_step(tm)` of
a Faults (all injectors of a run, in scenario order).
"""

from . import harness as H
from . import layouts


INJECTORS = {}                # kind -> injector class, in registration order


def injector(*kinds):
    """Class decorator: register the class as the injector of these fault kinds."""
    def register(cls):
        for k in kinds:
            if k in INJECTORS:
                raise ValueError("fault kind %r registered twice" % k)
            INJECTORS[k] = cls
        return cls
    return register


class StepFaults:
    """What the faults do to one step: the harness's LVL_* levels, pokes, a stuck tilt."""
    __slots__ = ("levels", "pokes", "stuck")

    def __init__(self, levels):
        self.levels = levels
        self.pokes = ()
        self.stuck = False


class Injector:
    """One fault of a scenario.  `apply(tm, sf)` is called for each step whose middle `tm`
    (scenario time, s) lies in [t, t + duration) (duration 0: from t on)."""

    def __init__(self, fault, encoders, events, elf=None):
        self.f = fault
        self.kind = fault["kind"]
        self.t = fault["t"]
        self.duration = fault["duration"]
        self.enc = encoders
        self.events = events      # the run's (t, text) list
        self.elf = elf            # the firmware (its registers' addresses, layouts.py)

    def active(self, tm):
        return self.t <= tm and (self.duration == 0 or tm < self.t + self.duration)

    def apply(self, tm, sf):
        raise NotImplementedError


@injector("thermal_gimbal", "thermal_wheel")
class ThermalFlag(Injector):
    """A bridge's thermal warning flag held low (a hot LMD18201) while active."""
    BITS = {"thermal_gimbal": H.LVL_GIMBAL_THERMAL, "thermal_wheel": H.LVL_WHEEL_THERMAL}

    def apply(self, tm, sf):
        sf.levels &= ~self.BITS[self.kind]


@injector("tilt_encoder_jump", "gimbal_encoder_jump")
class EncoderJump(Injector):
    """Once: the encoder's position jumps by `counts` (a slipped coupling, lost edges)."""
    done = False

    def apply(self, tm, sf):
        if self.done:
            return
        self.done = True
        if self.kind == "tilt_encoder_jump":
            self.enc.jump_tilt += self.f["counts"]
        else:
            self.enc.jump_gimbal += self.f["counts"]
        self.events.append((self.t, "fault %s %+g counts" % (self.kind, self.f["counts"])))


@injector("tilt_encoder_stuck")
class TiltStuck(Injector):
    """The tilt encoder sends no edges while active."""

    def apply(self, tm, sf):
        sf.stuck = True


@injector("stop_tick")
class StopTick(Injector):
    """Once: a debugger's write stopping Timer0 (TCCR0 = 0): the watchdog must bite."""
    done = False

    def apply(self, tm, sf):
        if self.done:
            return
        self.done = True
        # TCCR0's data-space address from the ELF's debug information (layouts.py)
        sf.pokes = ((layouts.load(self.elf).address("TCCR0"), 0),)
        self.events.append((self.t, "fault stop_tick (TCCR0 = 0)"))


@injector("thermal_gimbal_glitch", "thermal_wheel_glitch", "index_glitch")
class Glitch(Injector):
    """Noise on a line: the thermal flag pin low for one step (which LVL_* bit), or a
    1 us pulse on the tilt index line (HIL_LVL_INDEX_GLITCH in the middle of the step);
    one glitch each period_s (0: one only), from t."""
    n = None                  # the last glitch's number

    def apply(self, tm, sf):
        per = self.f["period_s"]
        n = int((tm - self.t) / per) if per > 0 else 0
        first = self.n is None
        if (first or n > self.n) and (per > 0 or first):
            if first:
                self.events.append((self.t, "fault " + self.kind))
            self.n = n
            if self.kind == "index_glitch":
                sf.levels |= H.LVL_INDEX_GLITCH
            else:
                sf.levels &= ~ThermalFlag.BITS[self.kind[:-len("_glitch")]]


@injector("brownout")
class Brownout(Injector):
    """Once: the MCU's supply dips below the brown-out level (the motors' does not)."""
    done = False

    def apply(self, tm, sf):
        if self.done:
            return
        self.done = True
        sf.levels |= H.LVL_BROWNOUT
        self.events.append((self.t, "fault brownout (MCU reset, BORF)"))


class Faults:
    """All faults of a run (scenario order: by t), applied step by step."""

    def __init__(self, faults, encoders, events, elf=None):
        self.injectors = [INJECTORS[f["kind"]](f, encoders, events, elf) for f in faults]

    def for_step(self, tm, levels):
        """The StepFaults of the step whose middle is tm, starting from the bridges' own
        flag levels."""
        sf = StepFaults(levels)
        inj = self.injectors
        if inj and inj[0].t <= tm:
            for i in inj:
                if i.active(tm):
                    i.apply(tm, sf)
        return sf
