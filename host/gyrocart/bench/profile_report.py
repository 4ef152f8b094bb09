"""Name the addresses of a `gyrocart-hil --profile` file from the ELF: cycles per control
tick by function, self and inclusive (profile.h says what is counted).

    .venv/bin/python -m gyrocart.bench.profile_report firmware/build/gyrocart.elf profile.txt [N]
"""

import bisect
import os
import subprocess
import sys

# Sorted [(start, end, name)] of the ELF's code symbols: the package reads the table.
from gyrocart.hil.symbols import functions  # noqa: F401


def load(path):
    """(ticks, {("self"|"incl", addr): cycles}) of a profile file."""
    ticks, cyc = 0, {}
    with open(path) as f:
        for line in f:
            kind, *rest = line.split()
            if kind == "ticks":
                ticks = int(rest[0])
            elif kind == "tccr1a-overflow":
                raise ValueError("%s: more distinct commit offsets than the harness keeps" % path)
            else:
                cyc[(kind, int(rest[0]))] = int(rest[1])
    return ticks, cyc


def commit_offsets(cyc):
    """{offset from the tick's entry: count} of the TCCR1A writes (the motor commit)."""
    return {a: v for (k, a), v in cyc.items() if k == "tccr1a" and v}


def report(elf, path, top=30, minus=None):
    """Print the profile; with minus (an earlier profile of the same deterministic run),
    only what happened after it."""
    funcs = functions(elf)
    starts = [f[0] for f in funcs]

    def name(addr):
        if addr < 35 * 4:
            return "vector %d" % (addr // 4)
        i = bisect.bisect_right(starts, addr) - 1
        if i >= 0 and funcs[i][0] <= addr < funcs[i][1]:
            return funcs[i][2]
        return "0x%x" % addr

    ticks, cyc = load(path)
    if minus:
        t0, c0 = load(minus)
        ticks -= t0
        cyc = {k: v - c0.get(k, 0) for k, v in cyc.items()}
    offs = commit_offsets(cyc)
    if offs:
        print("motor commit (TCCR1A write) at %s cycles after the tick's entry"
              % ", ".join("%d (%d x)" % (o, n) for o, n in sorted(offs.items())))
    self_c, incl_c = {}, {}
    for (kind, addr), v in cyc.items():
        if kind not in ("self", "incl"):
            continue
        d = self_c if kind == "self" else incl_c
        n = name(addr)
        d[n] = d.get(n, 0) + v
    if not ticks:
        raise SystemExit("no tick in the profile")
    total = incl_c.get("vector 15", 0)
    print("%d ticks, %.1f cycles per tick (the Timer0 compare interrupt, nested interrupts included)"
          % (ticks, total / ticks))
    print("\n%-34s %10s %10s" % ("function", "self/tick", "incl/tick"))
    for n in sorted(set(self_c) | set(incl_c), key=lambda n: -max(self_c.get(n, 0), incl_c.get(n, 0)))[:top]:
        print("%-34s %10.1f %10.1f" % (n, self_c.get(n, 0) / ticks, incl_c.get(n, 0) / ticks))


def by_line(elf, path, top=40, minus=None):
    """Self cycles per tick by source line (avr-addr2line: the innermost line, so code
    inlined from another function is charged to its own source)."""
    ticks, cyc = load(path)
    if minus:
        t0, c0 = load(minus)
        ticks -= t0
        cyc = {k: v - c0.get(k, 0) for k, v in cyc.items()}
    addrs = sorted(a for (k, a), v in cyc.items() if k == "self" and v)
    out = subprocess.run(["avr-addr2line", "-e", str(elf)] + ["0x%x" % a for a in addrs],
                         check=True, capture_output=True, text=True).stdout.split("\n")
    lines = {}
    for a, where in zip(addrs, out):
        where = where.split(" (")[0].replace(os.getcwd() + "/", "")
        lines[where] = lines.get(where, 0) + cyc[("self", a)]
    files = {}
    for where, v in lines.items():
        f = where.rsplit(":", 1)[0]
        files[f] = files.get(f, 0) + v
    print("\n%-50s %10s" % ("source file (inlined code counted where it is written)", "self/tick"))
    for f, v in sorted(files.items(), key=lambda kv: -kv[1]):
        print("%-50s %10.1f" % (f, v / ticks))
    print("\n%-50s %10s" % ("source line", "self/tick"))
    for where, v in sorted(lines.items(), key=lambda kv: -kv[1])[:top]:
        print("%-50s %10.1f" % (where, v / ticks))


if __name__ == "__main__":
    report(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 30)
