"""`make reliability`: run every reliability check (protocol fuzzing, serial garbage,
power loss during a save, fault injection, bad input to the host tool) at full size and
write docs/reliability.md from what they did - inputs tried, faults injected, outcomes,
counts.
Nothing in the document is written by hand; a check that fails is reported as failed and
the exit status is 1 (the document is still written).

    python -m reliability.run [--quick] [--out docs/reliability.md]

--quick uses the CI sizes (for trying the runner itself)."""

import argparse
import datetime
import os
import subprocess
import sys
import tempfile
import time

from gyrocart.hil import board
from reliability import paths

FULL = dict(fuzz_runs=1_000_000, garbage_items=10_000, powerloss_stride=1000)
QUICK = dict(fuzz_runs=40_000, garbage_items=600, powerloss_stride=32000)


def _git(*args):
    try:
        return subprocess.run(["git", "-C", paths.ROOT] + list(args), capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def _row(*cells):
    """A markdown table row; '|' inside a cell is escaped (|phi| would split it)."""
    return "| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in cells) + " |"


def _mark(ok):
    return "pass" if ok else "**FAIL**"


def section_fuzz(size, out, fails):
    from reliability import fuzz
    bindir = fuzz.build()
    out.append("## 1. Protocol fuzzing (libFuzzer, ASan + UBSan)\n")
    out.append("Targets in `tests/firmware/fuzz/`, built with Debian's clang "
               "(`-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all`), linked with "
               "the firmware's pure modules (`firmware/logic/*.c`). `fuzz_deframe`: raw byte "
               "streams into the frame receiver; oracles: every delivered frame has a valid CRC "
               "and length and is a run of the input in order, and a valid frame after any "
               "garbage is delivered once the line idles. `fuzz_dispatch`: frames with a valid "
               "CRC around fuzzed payloads (any type, length, EEPROM delay, tight transmit ring) "
               "into the dispatcher; oracles: one reply per request type 0x00-0x3F and none "
               "otherwise, clean output frames, every parameter in range, parameters change "
               "only on an OK reply to PARAM_SET/LOAD/DEFAULTS, HELLO answered at the end. "
               "A hang is one input running over %d s.\n" % fuzz.HANG_S)
    out.append("| target | inputs | processes | wall s | crashes / hangs / sanitizer or oracle reports | corpus kept (before -> after) | result |")
    out.append("|---|---|---|---|---|---|---|")
    for t in fuzz.TARGETS:
        new = tempfile.mkdtemp(prefix="fuzz-new-")
        t0 = time.time()
        r = fuzz.run(t, bindir, runs=size["fuzz_runs"], processes=2, keep_new=new)
        wall = time.time() - t0
        before = len(os.listdir(fuzz.corpus_dir(t)))
        added = fuzz.merge_into_corpus(t, bindir, new) if r.ok else 0
        ok = r.ok and r.inputs >= size["fuzz_runs"]
        fails += [] if ok else ["fuzz %s" % t]
        reports = len(r.failures) + len(r.artifacts)
        out.append(_row("`fuzz_%s`" % t, r.inputs, r.processes, "%.0f" % wall, "%d%s" % (
            reports, (" (%s)" % "; ".join(str(f) for f in r.failures + r.artifacts)) if reports else ""),
            "%d -> %d" % (before, before + added), _mark(ok)))
    out.append("\nCI (`tests/system/reliability/test_fuzz.py`) runs both for 25 s from the kept corpus.\n")


def section_garbage(size, out, fails):
    from reliability import garbage
    out.append("## 2. Corrupted and random frames while balancing (HIL, plant in the loop)\n")
    out.append(garbage.__doc__.split("\n\n", 1)[1].strip() + "\n")
    out.append("| line load | items | bytes | kinds | regenerated | MCU resets | result |")
    out.append("|---|---|---|---|---|---|---|")
    details = []
    for bps, label in ((garbage.BYTES_PER_STEP, "20 B/ms (88 % of 250 kBd)"), (5, "5 B/ms (22 %)")):
        r = garbage.run(size["garbage_items"], seed=7, bytes_per_step=bps)
        fails += [] if r.ok else ["garbage at %s" % label]
        out.append(_row(label, r.items, r.bytes, ", ".join("%s %d" % kv for kv in r.kinds.items()),
                        r.regenerated, "%d%s" % (r.resets, (" (causes %s, first at %.3f s)" % (
                            ", ".join("0x%02x" % c for c in r.reset_causes), r.first_reset_s))
                            if r.resets and r.first_reset_s is not None else ""), _mark(r.ok)))
        details.append((label, r))
    for label, r in details:
        out.append("\nChecks at %s:\n" % label)
        out.append("| check | result | detail |")
        out.append("|---|---|---|")
        for what, ok, detail in r.checks:
            out.append(_row(what, _mark(ok), detail))
    out.append("")


def section_powerloss(size, out, fails):
    from reliability import powerloss
    out.append("## 3. Power loss during an EEPROM save\n")
    out.append(powerloss.__doc__.split("\n\n", 1)[1].strip() + "\n")
    t0 = time.time()
    r = powerloss.run(paths.FW_ELF, stride=size["powerloss_stride"])
    ok = not r.failures and r.outcomes.get("as cut", {}).get("new", 0) > 0 \
        and r.outcomes.get("as cut", {}).get("old", 0) > 0
    fails += [] if ok else ["power loss"]
    rec = [a for a in r.write_order if a < 0x200]
    out.append("Save of NEW over slot A: %d cycles (%.1f ms) from the request to the reply; the "
               "record bytes it changed, in write order: %s. Cut every %d cycles from the request "
               "to 4 ticks after the reply: **%d cut points**, %d power-ups in all (%.0f s).\n" % (
                   r.save_cycles, r.save_cycles * 1e3 / board.clock().f_cpu, ", ".join("0x%03x" % a for a in rec),
                   size["powerloss_stride"], len(r.cuts), r.trials, time.time() - t0))
    out.append("Raw values: OLD_A = %s; OLD_B = %s; NEW = %s (every other parameter at its "
               "default).\n" % (powerloss.OLD_A, powerloss.OLD_B, powerloss.NEW))
    out.append("| image at power-up | power-ups | old set (OLD_B) | new set (NEW) | anything else | result |")
    out.append("|---|---|---|---|---|---|")
    for name, o in r.outcomes.items():
        out.append(_row(name, sum(o.values()), o["old"], o["new"], o["other"], _mark(o["other"] == 0)))
    if r.failures:
        out.append("\nFailures (cut, variant, values read): %s\n" % r.failures[:10])
    out.append("")


def section_faults(out, fails):
    from reliability import cartfaults, faults
    out.append("## 4. Fault injection\n")
    out.append(faults.__doc__.split("\n\n", 1)[1].strip() + "\n")
    out.append("Scenario files: `hil/scenarios/faults/*.toml` (plant in the loop). The held-cart "
               "checks (`reliability/cartfaults.py`, no plant) cover what the scenario runner "
               "cannot inject:\n")
    out.append("```\n" + cartfaults.__doc__.split("\n\n", 1)[1].rstrip() + "\n```\n")
    out.append("| fault | injected | expected reaction | observed | checks passed | result |")
    out.append("|---|---|---|---|---|---|")
    rows = [faults.run(n) for n in faults.SCENARIOS] + cartfaults.run_all()
    for r in rows:
        fails += [] if r.ok else ["fault %s" % r.name]
        bad = [w for w, ok, _ in r.checks if not ok]
        out.append(_row("`%s`" % r.name, r.injected, r.expected, r.observed, "%d of %d%s" % (
            len(r.checks) - len(bad), len(r.checks), (" (failed: %s)" % "; ".join(bad)) if bad else ""),
            _mark(r.ok)))
    out.append("")


def _portable(line, r):
    """A message as the report shows it: the run's temporary directory as $TMP, the
    repository's files relative to it and the simulated cart's pty as PTY, so the
    document names no path of the machine that made it."""
    line = line.replace(r.tmpdir + os.sep, "$TMP/").replace(paths.ROOT + os.sep, "")
    return line.replace(r.pty, "PTY") if r.pty else line


def section_tool(out, fails):
    from reliability import toolinput
    out.append("## 5. Bad input to the host tool\n")
    out.append(toolinput.__doc__.split("\n\n", 1)[1].strip() + "\n" if "\n\n" in toolinput.__doc__
               else toolinput.__doc__.strip() + "\n")
    r = toolinput.run()
    out.append("| group | input | exit (want) | message | result |")
    out.append("|---|---|---|---|---|")
    for c in r.cases:
        fails += [] if c.ok else ["tool: %s" % c.what]
        msg = [_portable(ln, r) for ln in c.stderr.splitlines() if ln.strip()]
        out.append(_row(c.group, c.what, "%s (%d)" % (c.status_got, c.status),
                        "`%s`" % (msg[-1] if msg else "")[:140], _mark(c.ok) + ("" if c.ok else " (%s)" % c.why)))
    fails += [] if r.params_unchanged else ["tool: parameters changed"]
    out.append("\nParameters on the device after all device cases: %s (%s).\n" % (
        r.params_detail.split("\n")[0], _mark(bool(r.params_unchanged))))
    out.append("%d cases, %d pass.\n" % (len(r.cases), sum(c.ok for c in r.cases)))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m reliability.run")
    ap.add_argument("--quick", action="store_true", help="CI sizes")
    ap.add_argument("--out", default=os.path.join(paths.ROOT, "docs", "reliability.md"))
    args = ap.parse_args(argv)
    size = QUICK if args.quick else FULL
    t0 = time.time()
    out, fails = [], []
    for name, fn in (("fuzz", lambda: section_fuzz(size, out, fails)),
                     ("garbage", lambda: section_garbage(size, out, fails)),
                     ("power loss", lambda: section_powerloss(size, out, fails)),
                     ("faults", lambda: section_faults(out, fails)),
                     ("tool", lambda: section_tool(out, fails))):
        print("reliability: %s ..." % name, file=sys.stderr, flush=True)
        try:
            fn()
        except Exception as exc:          # a check that cannot run is a failed check
            fails.append("%s: could not run: %r" % (name, exc))
            out.append("\n**%s could not run: %r**\n" % (name, exc))
    head = ["# Reliability\n",
            "Generated by `make reliability` (`reliability/run.py`%s) on %s UTC from commit `%s`, "
            "firmware `%s`, in %.0f s. Do not edit: run it again.\n" % (
                ", --quick" if args.quick else "",
                datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M"), _git("describe", "--always", "--dirty"),
                os.path.relpath(paths.FW_ELF, paths.ROOT), time.time() - t0),
            "**%s**\n" % ("All checks pass." if not fails else
                          "%d check(s) failed: %s." % (len(fails), "; ".join(fails))),
            "CI (`make test`) runs the same checks at smaller sizes in `tests/system/reliability/`.\n"]
    text = "\n".join(head + out) + "\n"
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, args.out)
    print("reliability: wrote %s (%d failed)" % (args.out, len(fails)), file=sys.stderr)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
