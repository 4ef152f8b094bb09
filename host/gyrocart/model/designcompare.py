"""The designed set (LQR gains + the friction compensation designed with them) against the
firmware's defaults, on carts drawn at random around the shipped one: the table in docs/model.md.

Each cart: the shipped cart file with its body roll inertia I_B11 (x 0.5 .. 1.5), its
centre-of-mass height d1 (x 0.7 .. 1.3) and its flywheel speed (3000 .. 6000 rpm) drawn -
the cart file a user would design from - and the cart actually built: that file with its
gimbal friction drawn in 0.5x .. 2x (log-uniform), which the design does not know.  Every
set is checked on the built cart (designcheck.check).  A disturbance observer carries the
model of the cart file it was converted from: the designed set's, the drawn file's; the
firmware defaults', the shipped file's (the firmware's obs_k5, obs_cm, obs_h defaults), whatever
cart they run on.

    python -m gyrocart.model.designcompare --carts 12 --seed 1     # the docs table (markdown)
"""

import argparse
import math
import sys

import numpy as np

from . import designcheck as D
from .cart import load_cart
from .compensation import FIRMWARE_DEFAULT, Compensation
from .design import lqr
from .gains import Gains

# The firmware's default gains before the friction compensation, uncompensated
OLD_DEFAULTS = (Gains(-0.1434, 0.0558, 3.1765), Compensation())
# ... and today's: the LQR set with alpha weighted at 10 deg and the firmware's default
# compensation, the disturbance observer (160 Hz, limit 0.2 N m; its model the shipped cart's)
NEW_DEFAULTS = (D.FIRMWARE_GAINS, FIRMWARE_DEFAULT)
# ... and the same gains with the compensation that was the default before the observer: the
# 0.2 N m 50 Hz dither (a column of the table, for comparison)
DITHER_DEFAULTS = (D.FIRMWARE_GAINS, Compensation(dither=0.2, dither_ticks=10))

RANGES = dict(I_B11=(0.5, 1.5), d1=(0.7, 1.3), rpm=(3000.0, 6000.0), friction=(0.5, 2.0))


def draw(n, seed, base=None):
    """n carts: [dict(label, file=Cart designed from, built=Cart checked on, draw=dict)]."""
    base = load_cart(None) if base is None else base
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        d = dict(I_B11=rng.uniform(*RANGES["I_B11"]), d1=rng.uniform(*RANGES["d1"]),
                 rpm=rng.uniform(*RANGES["rpm"]),
                 friction=math.exp(rng.uniform(*np.log(RANGES["friction"]))))
        file_cart = base.with_(I_B11=base.I_B11 * d["I_B11"], d1=base.d1 * d["d1"],
                               Omega=d["rpm"] * math.pi / 30.0)
        out.append(dict(label="cart %d" % (i + 1), file=file_cart,
                        built=D.with_friction(file_cart, d["friction"]), draw=d))
    return out


def shipped():
    c = load_cart(None)
    return dict(label="shipped", file=c, built=c, draw=dict(I_B11=1.0, d1=1.0, rpm=c.Omega * 30 / math.pi,
                                                            friction=1.0))


def compare(carts, maxima=None, progress=None):
    """Per cart: the designed set's and the defaults' checks on the built cart."""
    rows = []
    shipped_file = load_cart(None)
    for k, c in enumerate(carts):
        if progress:
            progress("%s (%d of %d): designing" % (c["label"], k + 1, len(carts)))
        # design's own rule: the alpha weight stepped down while the set does worse than the
        # defaults on the file's friction carts (D.design_on_rungs)
        rungs = D.ALPHA_RUNGS_DEG if not (maxima or {}).get("alpha") else [math.degrees(maxima["alpha"])]
        designs = D.designable(rungs, lambda a: Gains(**lqr(c["file"], dict(maxima or {}, alpha=math.radians(a)))["gains"]))
        rungs = list(designs)
        rung, res = D.design_on_rungs(c["file"], designs.__getitem__, rungs)
        G, comp = designs[rung], Compensation(**res["compensation"])
        row = dict(label=c["label"], draw=c["draw"], gains=G.as_dict(), alpha_deg=rung, compensation=comp.as_dict(),
                   compensation_note=res["compensation_note"], candidates=res["compensation_candidates"],
                   comparison=res["comparison"])
        for name, (g, cp), model in (("designed", (G, comp), c["file"]),
                                     ("old_defaults", OLD_DEFAULTS, shipped_file),
                                     ("new_defaults", NEW_DEFAULTS, shipped_file),
                                     ("dither_defaults", DITHER_DEFAULTS, shipped_file)):
            row[name] = D.check(c["built"], g, cp, observer_cart=model)
        rows.append(row)
    return rows


def _comp_cell(c):
    parts = []
    if c["observer_hz"]:
        parts.append("observer %d Hz" % c["observer_hz"])
    if c["dither"]:
        parts.append("dither %.3g N m" % c["dither"])
    return " + ".join(parts) or "none"


def _alpha_cell(r):
    """The alpha weight taken, with an asterisk where no rung did as well as the defaults."""
    return "%g deg%s" % (r["alpha_deg"], "" if r["comparison"]["rungs"][r["comparison"]["taken"]]["at_least_as_well"]
                         else " *")


def _cell(r):
    if r["fell_at"] is not None:
        return "falls %.1f s" % r["fell_at"]
    s = "%.2f / %.2f" % (r["phi_max_deg"], r["alpha_max_deg"])
    s += ", %.1f s" % r["settle_s"] if r["settle_s"] is not None else ", -"
    return s if r["at_rest"] else "**%s**" % s


def markdown(rows):
    head = ("| cart | I_B11 | d1 | rpm | friction | alpha weight | designed compensation | designed "
            "| new defaults (observer) | dither defaults | old defaults |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        d = r["draw"]
        lines.append("| %s | %.2fx | %.2fx | %.0f | %.2fx | %s | %s | %s | %s | %s | %s |" % (
            r["label"], d["I_B11"], d["d1"], d["rpm"], d["friction"], _alpha_cell(r), _comp_cell(r["compensation"]),
            _cell(r["designed"]), _cell(r["new_defaults"]), _cell(r["dither_defaults"]),
            _cell(r["old_defaults"])))
    tally = []
    for name in ("designed", "new_defaults", "dither_defaults", "old_defaults"):
        rest = sum(r[name]["at_rest"] for r in rows)
        falls = sum(r[name]["fell_at"] is not None for r in rows)
        tally.append("%s: at rest on %d of %d, falls on %d" % (name.replace("_", " "), rest, len(rows), falls))
    same = sum(D.at_least_as_well({"built": r["designed"]}, {"built": r["new_defaults"]})[0] for r in rows)
    tally.append("designed at least as well as the new defaults (at rest where they are, residual alpha at most "
                 "%g deg above theirs) on %d of %d" % (D.DEFAULTS_MARGIN_DEG, same, len(rows)))
    return "\n".join(lines) + "\n\n" + "; ".join(tally) + "\n"


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m gyrocart.model.designcompare", description=__doc__.split("\n")[0])
    p.add_argument("--carts", type=int, default=12, help="carts drawn (default 12), after the shipped one")
    p.add_argument("--seed", type=int, default=1, help="seed of the draw (default 1)")
    a = p.parse_args(argv)
    rows = compare([shipped()] + draw(a.carts, a.seed), progress=lambda s: print(s, file=sys.stderr, flush=True))
    sys.stdout.write(markdown(rows))


if __name__ == "__main__":
    main()
