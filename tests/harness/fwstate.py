"""Decoders of the firmware's RAM variables the HIL tests watch.

Each variable's layout (member offsets, sizes, signs) is read from the ELF's debug
information (gyrocart.hil.layouts), so nothing here restates a struct of firmware/.
A struct decodes to {member: value} (nested structs flattened, arrays of bytes as
bytes, others as name0, name1, ...), anything else to its value.
"""

from gyrocart.hil import board, layouts

import hilclient

TICK = board.clock().tick   # cycles per control tick
BOOT = 160000  # a fixed start-up allowance, only where nothing is watched (boot() is better)
BOOT_MAX = 40 * TICK   # start-up takes ~70k cycles (EEPROM record, configuration)

# Watched names that are a member of a bigger variable: name -> "variable.member".
# last_out: the last tick's decision, struct cart_out in app.c's struct cart `cart`.
MEMBERS = {"last_out": "cart.last"}


class Watched:
    """Watch a set of firmware variables of `elf`; decode them from a step result."""

    def __init__(self, syms, names, elf):
        lay = layouts.load(elf)
        self.names = list(names)
        self.spec = []
        self.types = []
        for n in self.names:
            path = MEMBERS.get(n, n)
            var = path.split(".")[0]
            off, t = lay.member(path)
            addr, size = syms[var]
            if off + t.size > size:
                raise AssertionError("%s: %d bytes at offset %d do not fit %s (%d bytes in the "
                                     "symbol table)" % (n, t.size, off, var, size))
            self.spec.append((addr + off, t.size))
            self.types.append(t)

    def raw(self, result, name):
        """The bytes of watched `name` in a step result."""
        return bytes(hilclient.split_watch(result.watch, self.spec)[self.names.index(name)])

    def decode(self, result):
        return {n: layouts.decode(t, raw) for n, t, raw in
                zip(self.names, self.types, hilclient.split_watch(result.watch, self.spec))}


def start(elf, syms, names, **kw):
    """The harness on elf, watching names (and always `ticks`, for boot())."""
    names = list(names)
    if "ticks" not in names:
        names.append("ticks")
    w = Watched(syms, names, elf)
    kw.setdefault("pin", False)
    h = hilclient.Harness(elf, watch=w.spec, **kw)
    return h, w


def boot(h, w, chunk=TICK // 4, outs=None, **first):
    """Step until the firmware has (re)started and run its first control tick: `ticks`
    seen at 0 (power-on RAM, or .bss cleared by the C start-up after a reset), then
    above 0.  `first` goes with the first step (e.g. initial encoder positions at
    offset 0).  Returns the last StepOut; every step's, if `outs` (a list) is given,
    are appended to it (what the MCU sends before its first tick, e.g. BOOT)."""
    done, cleared = 0, False
    while done < BOOT_MAX:
        r = h.step(chunk, **first)
        if outs is not None:
            outs.append(r)
        first = {}
        done += chunk
        ticks = w.decode(r)["ticks"]
        cleared = cleared or ticks == 0
        if cleared and ticks > 0:
            return r
    raise AssertionError("no control tick within %d cycles of start" % BOOT_MAX)
