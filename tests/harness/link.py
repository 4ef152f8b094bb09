"""The real firmware in the harness, driven like a host would: protocol frames over
USART0 (built and parsed with gyrocart.protocol), encoders and the flywheel tach held
or moving, and the firmware's variables watched.

    with Cart(fw_elf, syms, ["timing"]) as c:
        c.boot()                                   # until the tick runs
        ident = c.ask(messages.hello)              # a parsed Identity
        c.wheel_rpm(5000)                          # tach pulses from now on
        c.ask(messages.arm)                        # INIT -> SPINUP

Time advances in whole control ticks unless a step length is given; every step moves
the wheel by its rate, so the firmware always sees a consistent tachometer.
"""

import fwstate
import hilclient as hc
from fwstate import TICK
from gyrocart.hil import board
from gyrocart.protocol import FrameDecoder, messages, parse_frame

BOOT_MAX = 40 * TICK       # start-up takes ~70k cycles; give up well after that


class Cart:
    def __init__(self, elf, syms, names=(), **kw):
        names = list(names)
        if "ticks" not in names:
            names.append("ticks")
        self.h, self.w = fwstate.start(elf, syms, names, **kw)
        self.dec = FrameDecoder()
        self.seq = 0
        self.frames = []          # every frame from the firmware, parsed, in order
        self.raw_frames = []      # the same as gyrocart.protocol Frames
        self.out = []             # (cycle, byte) of everything the firmware sent
        self.cycle = 0            # nominal end of the last step
        self.state = None         # decoded watch after the last step
        self.last = None          # StepOut of the last step
        self.tilt = None          # positions sent with each step (None: not driven yet)
        self.gimbal = None
        self.wheel = 0.0
        self.wheel_per_cycle = 0.0
        self.pending = []         # UART bytes to inject with the next step

    # ---- lockstep --------------------------------------------------------------
    def step(self, cycles=TICK, tilt=None, gimbal=None, **kw):
        """One harness step.  tilt/gimbal: a position to move to linearly over the step
        (or [(offset, pos)] samples).  Returns the decoded watch."""
        args = dict(kw)
        for name, pos in (("tilt", tilt), ("gimbal", gimbal)):
            if pos is None:
                continue
            samples = pos if isinstance(pos, list) else [(cycles, float(pos))]
            args[name] = samples
            setattr(self, name, samples[-1][1])
        if self.wheel_per_cycle:
            self.wheel += self.wheel_per_cycle * cycles
            args["wheel"] = [(cycles, self.wheel)]
        if self.pending:
            args["uart"] = list(args.get("uart", [])) + [(0, b) for b in self.pending]
            self.pending = []
        r = self.h.step(cycles, **args)
        if not r.alive:
            raise AssertionError("the MCU stopped")
        self.out += [(self.cycle + o, b) for o, b in r.uart]
        self.cycle += cycles
        for f in self.dec.feed(bytes(b for _, b in r.uart)):
            self.raw_frames.append(f)
            self.frames.append(parse_frame(f))
        self.last = r
        self.state = self.w.decode(r)
        return self.state

    def raw(self, name):
        """The bytes of a watched variable after the last step."""
        return self.w.raw(self.last, name)

    def wheel_rpm(self, rpm, cpr=100):
        """Tach pulses from now on at rpm (cpr pulses per revolution: param wheel_cpr)."""
        self.wheel_per_cycle = rpm * cpr / 60.0 / board.clock().f_cpu

    def boot(self, chunk=TICK // 4):
        """Step until the firmware has (re)started and run its first control tick: ticks
        seen at 0 (power-on RAM, or .bss cleared by the C start-up after a reset), then
        above 0."""
        start = self.cycle
        cleared = False
        while self.cycle - start < BOOT_MAX:
            ticks = self.step(chunk)["ticks"]
            cleared = cleared or ticks == 0
            if cleared and ticks > 0:
                return self.state
        raise AssertionError("no control tick within %d cycles of start" % BOOT_MAX)

    def until(self, pred, max_ticks, cycles=TICK):
        for _ in range(max_ticks):
            self.step(cycles)
            if pred(self):
                return self.state
        raise AssertionError("condition not reached within %d steps" % max_ticks)

    def watchdog_reset(self, max_ms=200, then=()):
        """Stop the tick as a debugger would (TCCR0 = 0), so the main loop stops kicking
        the watchdog; step until the reset.  `then`: pokes applied one tick after the
        stop (a tick that was running has finished by then).  Returns ms from the stop
        to the reset."""
        self.step(TICK, pokes=[(hc.io_register(self.h.elf, "TCCR0"), 0)])
        for ms in range(1, max_ms):
            self.step(TICK, pokes=then if ms == 1 else ())
            if self.last.flags & hc.OUT_RESET:
                return ms
        raise AssertionError("no watchdog reset within %d ms" % max_ms)

    # ---- protocol ----------------------------------------------------------------
    def send(self, raw):
        """Queue bytes for the next step (the harness paces them at the line rate)."""
        self.pending += list(raw)

    def ask(self, build, *args, max_ticks=50, cycles=TICK):
        """Send one request (a gyrocart.protocol.messages builder and its arguments after
        the seq) and step until its reply; return the parsed reply."""
        self.seq = (self.seq + 1) & 0xFF
        frame = build(self.seq, *args)
        req_type = frame[3]
        self.send(frame)
        seen = len(self.frames)
        for _ in range(max_ticks):
            self.step(cycles)
            for raw, f in zip(self.raw_frames[seen:], self.frames[seen:]):
                if raw.type == req_type | 0x80 and raw.seq == self.seq:
                    return f
            seen = len(self.frames)
        raise AssertionError("no reply to request 0x%02x within %d steps" % (req_type, max_ticks))

    def status(self):
        r = self.ask(messages.status)
        assert isinstance(r, messages.StatusReport), r
        return r

    def status_state(self):
        """Supervisor state: from the watched last_out if watched, else by STATUS."""
        if "last_out" in self.w.names:
            return self.state["last_out"]["state"]
        return self.status().state

    def of_type(self, cls):
        return [f for f in self.frames if isinstance(f, cls)]

    # ---- harness -------------------------------------------------------------
    def close(self):
        return self.h.close(check=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return self.h.__exit__(*exc)


def table(cart):
    """The parameter table as the firmware describes it (PARAM_DESC for every id)."""
    first = cart.ask(messages.param_desc, 0)
    descs = [first] + [cart.ask(messages.param_desc, i) for i in range(1, first.count)]
    return messages.ParamTable.from_descs(descs)


def set_params(cart, tab, physical):
    """PARAM_SET {name: raw} in one frame; assert it was accepted."""
    entries = [(tab[n].id, v) for n, v in physical.items()]
    r = cart.ask(messages.param_set, entries)
    assert r.status == messages.Status.OK, r
    return r


def set_params_rearmed(cart, tab, physical):
    """set_params while BALANCING for a set that holds parameters of class idle (signs,
    limits: the firmware refuses to change them while balancing, E_LOCKED): DISARM to
    READY, set, ARM again.  Returns the PARAM_SET reply."""
    r = cart.ask(messages.disarm)
    assert r.status == messages.Status.OK and r.state == 2, r          # READY
    reply = set_params(cart, tab, physical)
    r = cart.ask(messages.arm)
    assert r.status == messages.Status.OK and r.state == 3, r          # BALANCING
    return reply


def balancing(cart, tab=None, rpm=5000, gains_zero=False, m2=0):
    """Bring the real firmware to BALANCING the way an operator would: the tilt passes
    the index (upright = state 0 for --index-state 0) and comes back to it, the flywheel
    turns at rpm (tach edges), ARM starts the flywheel (SPINUP), the speed measurement
    reaches wheel_arm (READY), ARM balances.  With gains_zero the law's gains and the
    friction compensation (dither, observer) are set to 0 first, so the gimbal duty is exactly m2
    (a known driver input)."""
    if tab is None:
        tab = table(cart)
    if gains_zero:
        set_params(cart, tab, {"k_alpha": 0, "c_alpha": 0, "k_phi": 0, "k_phidot": 0, "m2": m2, "dither": 0,
                                "obs_hz": 0})
    cart.step(TICK, tilt=1.5)          # off the index
    cart.step(TICK, tilt=0.5)          # back across it: index edge, reference latched
    cart.wheel_rpm(rpm, tab_default(tab, "wheel_cpr"))
    r = cart.ask(messages.arm)
    assert (r.status, r.state) == (0, 1), r              # SPINUP
    cart.until(lambda c: c.status_state() == 2, 40, cycles=4 * TICK)   # READY
    r = cart.ask(messages.arm)
    assert (r.status, r.state) == (0, 3), r              # BALANCING
    return tab


def tab_default(tab, name):
    return tab[name].default
