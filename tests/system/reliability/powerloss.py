"""Power loss during an EEPROM save, on the real firmware in the harness.

The EEPROM starts with two records (slot A = OLD_A, slot B = OLD_B, B newer); the next
save (NEW) goes to slot A, overwriting the older record - the case where a torn save
could lose both.  For each cut point the harness runs from power-on: boot, PARAM_SET of
NEW, PARAM_SAVE, then exactly `cut` cycles after the save request it stops (QUIT: the
EEPROM image as it is at that cycle).  A new harness powers up on that image and the
parameters are read back with PARAM_GET: they must be exactly OLD_B or exactly NEW.

What simavr models: avr_eeprom.c stores a byte the instant EEWE is written and clears
EEWE at once (only the ready interrupt waits 3.4 ms), so in simulation each byte is
either old or new at any cycle; the firmware's save (one byte per main-loop pass,
storage.c: commit byte off, data, CRC, commit byte on) spans ~70 ticks.  On the chip a
byte takes 8.5 ms to program and a cut in that window can leave it neither old nor new:
each cut is therefore also tried with the byte the firmware writes next (the record byte
that changes first after the cut, from the image sweep) torn - erased (0xFF) and half-programmed (old AND
new) - by editing the image between power-off and power-on."""

import os
import shutil
import tempfile
from dataclasses import dataclass, field

from reliability import paths  # noqa: F401  (import paths)

import hilclient  # noqa: E402
import link  # noqa: E402
from fwstate import TICK  # noqa: E402
from gyrocart.protocol import messages  # noqa: E402

# Three distinct sets (raw values), differing in many parameters so a mix is visible.
OLD_A = {"tilt_trim": 11, "k_phidot": 101, "m2": 3, "wheel_kp": 2001}
OLD_B = {"tilt_trim": 22, "k_phidot": 202, "m2": -4, "wheel_kp": 2002}
NEW = {"tilt_trim": -33, "k_phidot": -303, "m2": 5, "wheel_kp": 2003, "k_alpha": -200,
       "c_alpha": 400, "k_phi": 2500}
TORN = ("erased", "half")


@dataclass
class PowerLoss:
    save_cycles: int = 0          # from the save request to its reply (uncut run)
    cuts: list = field(default_factory=list)          # cut offsets tried (cycles after the request)
    outcomes: dict = field(default_factory=dict)      # variant -> {"old": n, "new": n, "other": n}
    failures: list = field(default_factory=list)      # (cut, variant, what was read)
    write_order: list = field(default_factory=list)   # EEPROM addresses in the order they changed

    @property
    def trials(self):
        return sum(sum(v.values()) for v in self.outcomes.values())


def _read_all(cart, tab):
    out = {}
    for lo in range(0, len(tab), messages.MAX_IDS):     # one PARAM_GET holds 31 ids
        ids = list(range(lo, min(len(tab), lo + messages.MAX_IDS)))
        out.update(cart.ask(messages.param_get, ids).raw(tab.params))
    return out


def _powered(elf, syms, image_path):
    c = link.Cart(elf, syms, eeprom=image_path)
    c.boot()
    return c


def prepare(elf, syms, workdir):
    """The starting image (A = OLD_A, B = OLD_B) and the parameter table."""
    img = os.path.join(workdir, "base.bin")
    with _powered(elf, syms, img) as c:
        tab = link.table(c)
        for values in (OLD_A, OLD_B):
            link.set_params(c, tab, values)
            r = c.ask(messages.param_save, max_ticks=40, cycles=10 * TICK)
            assert r.status == 0, r
    return img, tab


def _cut_run(elf, syms, tab, base, out_img, cut):
    """Power-on on a copy of base, set NEW, save, cut `cut` cycles after the request
    (None: wait for the reply).  Returns cycles from the request to the reply if seen."""
    shutil.copy(base, out_img)
    c = _powered(elf, syms, out_img)
    try:
        link.set_params(c, tab, NEW)
        c.seq = (c.seq + 1) & 0xFF
        c.send(messages.param_save(c.seq))
        start = c.cycle
        if cut is None:
            seen = len(c.raw_frames)
            while c.cycle - start < 400 * TICK:
                c.step(TICK // 4)
                if any(f.type == 0x93 and f.seq == c.seq for f in c.raw_frames[seen:]):
                    return c.cycle - start
            raise AssertionError("no PARAM_SAVE reply")
        while c.cycle - start < cut:
            c.step(min(TICK, cut - (c.cycle - start)))
        return None
    finally:
        c.close()          # QUIT: the harness writes the EEPROM image as it is now


def _classify(got, tab, sets):
    for name, values in sets.items():
        want = {tab[n].id: tab[n].default for n in (d.name for d in tab.params)}
        want.update({tab[n].id: v for n, v in values.items()})
        if got == want:
            return name
    return "other"


def run(elf, stride=2000, tail_ticks=4, workdir=None, torn=True):
    """Cut every `stride` cycles from the save request to `tail_ticks` after its reply."""
    syms = hilclient.symbols(elf)
    own = workdir is None
    workdir = workdir or tempfile.mkdtemp(prefix="powerloss-")
    res = PowerLoss()
    try:
        base, tab = prepare(elf, syms, workdir)
        done = os.path.join(workdir, "done.bin")
        res.save_cycles = _cut_run(elf, syms, tab, base, done, None)
        old_img = open(base, "rb").read()
        new_img = open(done, "rb").read()
        end = res.save_cycles + tail_ticks * TICK
        res.cuts = list(range(0, end + 1, stride))
        # images at every cut first (the write order comes from them), then the reboots
        images = []
        first_change = {}
        for cut in res.cuts:
            p = os.path.join(workdir, "cut.bin")
            _cut_run(elf, syms, tab, base, p, cut)
            img = open(p, "rb").read()
            images.append(img)
            for a in range(len(img)):
                if img[a] != old_img[a] and a not in first_change:
                    first_change[a] = cut
        res.write_order = sorted(first_change, key=lambda a: (first_change[a], a))
        # the record area (the power-on counter at the end of the EEPROM is not the save's)
        rec = range(0, 0x200)
        for i, (cut, img) in enumerate(zip(res.cuts, images)):
            variants = [("as cut", img)]
            # the byte in flight: the first record byte that changes after this cut
            nxt = next((im for im in images[i + 1:] + [new_img]
                        if any(im[a] != img[a] for a in rec)), None)
            if torn and nxt is not None:
                for a in (a for a in rec if nxt[a] != img[a]):
                    for kind in TORN:
                        b = bytearray(img)
                        b[a] = 0xFF if kind == "erased" else (img[a] & nxt[a])
                        variants.append(("torn byte " + kind, bytes(b)))
            for name, data in variants:
                p = os.path.join(workdir, "boot.bin")
                with open(p, "wb") as f:
                    f.write(data)
                with _powered(elf, syms, p) as c:
                    got = _read_all(c, tab)
                kind = _classify(got, tab, {"old": OLD_B, "new": NEW})
                res.outcomes.setdefault(name, {"old": 0, "new": 0, "other": 0})[kind] += 1
                if kind == "other":
                    res.failures.append((cut, name, got))
    finally:
        if own:
            shutil.rmtree(workdir, ignore_errors=True)
    return res
