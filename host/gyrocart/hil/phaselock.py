"""The phase lock: step boundaries just after the firmware's commit of its commands.

The firmware commits its bridge commands once per control tick, early in the tick
interrupt.  The runner's steps end COMMIT_MARGIN cycles after the ISR's entry, so
the bridge state the MCU holds at a step's end is the whole next step's input.
The entry is found from the watched variables: `ticks` (incremented by the ISR)
and `timing.cycles_last` (the ISR's own duration): entry = its end - its duration.

At boot (and after every MCU reset, once the C start-up has cleared .bss) the
runner takes short steps (BOOT_STEP cycles) until the first tick has run, then one
step to the new boundary.  PhaseLock holds that state and picks each step's length.
"""

import struct

from . import board, layouts

F_CPU = board.clock().f_cpu   # firmware/board.h
TICK = board.clock().tick     # cycles per control tick (firmware/config.h CONTROL_HZ)
BOOT_STEP = 100               # cycles per step while looking for the first tick (its resolution)
COMMIT_MARGIN = 400           # cycles after the tick ISR's entry: motors_commit() is done by then

# the firmware variables the runner watches, in the order of the reply, each its leading
# members through this one (None: all of it): the tick count, timing.cycles_last,
# tick_in.tick, the encoders' counts; enc_gimbal (struct quad) through `errors`, the
# firmware's illegal-transition counter, compared with the harness's truth.  Their
# layouts come from the ELF (layouts.py).
WATCHED = (("ticks", None), ("timing", "cycles_last"), ("tick_in", "tick"), ("enc_tilt", "count"),
           ("enc_gimbal", "errors"))


def watch_layout(syms, elf):
    """(watch, where, unpack) for the ELF's data symbols {name: (address, size)}:
    watch [(address, length)] for the harness, where {name: (offset, length)} in the
    reply's watched bytes, and unpack(bytes) -> (ticks, timing, tick, enc_tilt,
    enc_gimbal count, state, errors) when all of WATCHED are there (else None; its
    struct.Struct is unpack.__self__).  The one place that knows the watched variables."""
    watch, where, fmt = [], {}, "<"
    off = 0
    lay = layouts.load(elf)
    for name, through in WATCHED:
        if name not in syms or name not in lay:
            continue
        f, _ = layouts.struct_format(lay.variable(name), through)
        length = struct.calcsize(f)
        if syms[name][1] >= length:
            watch.append((syms[name][0], length))
            where[name] = (off, length)
            off += length
            fmt += f[1:]
    unpack = struct.Struct(fmt).unpack_from if len(where) == len(WATCHED) else None
    return watch, where, unpack


class Watched:
    """The watched firmware variables of a step's reply, by name."""

    def __init__(self, where):
        self.where = where

    def value(self, out, name, signed=False):
        """The variable's value in the reply `out` (a harness StepOut), None if not watched."""
        w = self.where.get(name)
        if w is None:
            return None
        o, n = w
        return int.from_bytes(out.watch[o:o + n], "little", signed=signed)


def next_boundary(ideal, timing):
    """The first step boundary after `ideal` (the harness's ideal cycle at the end of the
    step in which a tick ran; `timing` its duration): COMMIT_MARGIN after that tick's
    entry, a whole number of ticks later."""
    boundary = ideal - timing + COMMIT_MARGIN
    while boundary <= ideal:
        boundary += TICK
    return boundary


class PhaseLock:
    """Step lengths: whole ticks from a boundary after the commit, short steps while the
    tick's phase is unknown (boot, after a reset), the start-up hold in reset."""

    def __init__(self, watched):
        self.w = watched
        self.can_lock = "ticks" in watched.where and "timing" in watched.where
        self.locked = False       # the boot found the tick's phase
        self.relock = 0           # after an MCU reset: 1 wait for `ticks` cleared, 2 for its first tick
        self.boundary = None      # a shortened step ends here (the new phase)
        self.entry = None         # the ideal cycle of the last tick entry the lock found

    def boot(self, h, out, on_out, limit):
        """From power-on: short steps until the first tick has run (or `limit` cycles), then
        one step to the boundary.  on_out(out, cycles) sees each short step's reply.
        Returns the last reply."""
        boundary = None
        if self.can_lock:
            while h.ideal < limit:
                out = h.step(BOOT_STEP)
                on_out(out, BOOT_STEP)
                if out.dead:
                    break
                if self.w.value(out, "ticks"):
                    boundary = next_boundary(h.ideal, self.w.value(out, "timing"))
                    self.locked = True
                    break
        if boundary is None:
            boundary = ((h.ideal // TICK) + 1) * TICK
        if boundary > h.ideal:
            out = h.step(boundary - h.ideal)
        return out

    def step_cycles(self, out, c0):
        """The length of the step that starts at ideal cycle c0 (after the reply `out`)."""
        if out.hold_left:
            return min(out.hold_left, TICK)   # the MCU in reset: nothing to lock to
        if self.relock:
            return BOOT_STEP
        if self.boundary is not None:
            n, self.boundary = self.boundary - c0, None
            return n
        return TICK

    def after(self, out, h, reset):
        """After a step (reset: the MCU reset in it).  Returns True when the lock has just
        found the tick again after a reset (self.entry: that tick's entry)."""
        if reset:
            # the tick restarts at a new phase: short steps until its first tick
            # has run, then one step to the new boundary (as at boot)
            self.relock = 1 if self.locked else 0
        elif self.relock == 1 and self.w.value(out, "ticks") == 0:
            self.relock = 2      # the C start-up has cleared .bss: `ticks` is this run's
        elif self.relock == 2 and self.w.value(out, "ticks"):
            self.relock = 0
            timing = self.w.value(out, "timing")
            self.entry = h.ideal - timing
            self.boundary = next_boundary(h.ideal, timing)
            return True
        return False
