"""`make bench`: performance figures of the real firmware ELF; prints a table and writes
bench/results.json.

    python -m gyrocart.bench.run [--elf F] [--json F] [--quick]

Each measurement is made here, in this run (nothing is copied from elsewhere).  A missed
target is printed, marked MISSED, and the exit status stays 0; a measurement that could
not be made is printed as FAILED with its reason and the exit status is 1.
"""

import argparse
import json
import os
import sys
import time
import traceback

from . import build, elfinfo

ROOT = build.ROOT
CYCLE_SCENARIO = "balance"          # the default scenario (hil/scenarios/balance.toml)
MIN_TICKS = 10_000

# target: (json key path, comparison, limit, unit)
TARGETS = {
    "law_max": ("<=", 300, "cycles"),
    "isr_max": ("<=", 1000, "cycles"),
    "isr_median": ("<=", 1000, "cycles"),
    "update_jitter": ("<=", 16, "cycles"),
    "flash": ("<=", 24 * 1024, "bytes"),
    "ram_total": ("<=", 2048, "bytes"),
    "hil_x": (">=", 30, "x real time"),
    "hil_ratio": (">=", 0.6, "of the harness alone"),
}


def _met(name, value):
    op, lim, _ = TARGETS[name]
    return value <= lim if op == "<=" else value >= lim


class Bench:
    def __init__(self):
        self.results = {}
        self.failed = {}

    def section(self, name, fn):
        t0 = time.time()
        try:
            self.results[name] = fn()
        except Exception as exc:       # a measurement that could not be made: reported, exit 1
            self.failed[name] = "%s: %s" % (type(exc).__name__, exc)
            traceback.print_exc(file=sys.stderr)
        self.results.setdefault("_wall_s", {})[name] = round(time.time() - t0, 2)


def cycles_section(elf, duration):
    from . import cycles
    res, _ = cycles.measure(elf, CYCLE_SCENARIO, duration=duration, kind="fixed")
    if res["ticks"] < MIN_TICKS:
        raise RuntimeError("only %d ticks traced (need %d)" % (res["ticks"], MIN_TICKS))
    return res


def schedule_section(elf, duration):
    from . import cycles
    return cycles.schedule_cost(elf, CYCLE_SCENARIO, duration)


def compensation_section(elf, duration):
    from . import cycles
    return cycles.compensation_cost(elf, CYCLE_SCENARIO, duration)


def capture_section(elf):
    from . import cycles
    return cycles.capture_cost(elf, CYCLE_SCENARIO)


def float_section(elf_fixed_res, duration):
    from . import cycles
    elf = build.float_elf()
    res, _ = cycles.measure(elf, CYCLE_SCENARIO, duration=duration, kind="float")
    if res["ticks"] < MIN_TICKS:
        raise RuntimeError("only %d ticks traced (need %d)" % (res["ticks"], MIN_TICKS))
    res["footprint"] = elfinfo.footprint(elf)
    if elf_fixed_res:
        res["law_ratio_fixed_to_float"] = elf_fixed_res["law"]["median"] / res["law"]["median"]
        res["func_ratio_fixed_to_float"] = elf_fixed_res["func"]["median"] / res["func"]["median"]
    return res


def footprint_section(elf, cyc):
    fp = elfinfo.footprint(elf)
    if not cyc or cyc.get("stack_high_water") is None:
        raise RuntimeError("no stack high-water mark: the cycle run failed")
    fp["stack_high_water"] = cyc["stack_high_water"]
    fp["stack_high_water_firmware"] = cyc.get("stack_high_water_firmware")
    fp["ram_total"] = fp["static_ram"] + fp["stack_high_water"]
    return fp


def model_section():
    from gyrocart.model import bench as mb
    r = mb.run(n_rhs=20000, n_steps=1000, n_gains=100000)
    return {"rhs_per_s": r["rhs_single_per_s"], "rhs_double_per_s": r["rhs_double_per_s"],
            "plant_steps_per_s": r["plant_steps_per_s"], "gain_sets_per_s": r["gain_sets_per_s"]}


def fmt_row(label, value, target=None):
    mark = ""
    if target is not None:
        op, lim, unit = TARGETS[target]
        mark = "%s %g %s  %s" % (op, lim, unit, "ok" if _met(target, value[0]) else "MISSED")
        value = value[1]
    return "  %-46s %-28s %s" % (label, value, mark)


def stat_s(s):
    return "%d / %g / %d" % (s["min"], s["median"], s["max"])


def report(b):
    r, out = b.results, []
    out.append("gyrocart benchmark (%s, load %.2f)" % (time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                                                       os.getloadavg()[0]))

    def failed(name):
        if name in b.failed:
            out.append("  %-46s FAILED: %s" % (name, b.failed[name]))
            return True
        if name not in r:
            out.append("  %-46s not run" % name)
            return True
        return False

    out.append("1. control tick (simavr cycles, min / median / max)")
    if not failed("cycles"):
        c = r["cycles"]
        out.append("  %d ticks of %s, %.0f %% of them BALANCING"
                   % (c["ticks"], CYCLE_SCENARIO, 100 * c.get("balancing_ticks_fraction", 0)))
        out.append(fmt_row("whole tick ISR (own, + 4 response)", (c["isr"]["max"], stat_s(c["isr"])), "isr_max"))
        out.append(fmt_row("  its median", (c["isr"]["median"], "%g" % c["isr"]["median"]), "isr_median"))
        out.append(fmt_row("  span incl. preempting ISRs", stat_s(c["isr_span"])))
        out.append(fmt_row("control law alone", (c["law"]["max"], stat_s(c["law"])), "law_max"))
        out.append(fmt_row("control_tick (rate filters + law)", stat_s(c["func"])))
        out.append(fmt_row("entry latency after compare match", stat_s(c["latency"])))
        out.append(fmt_row("ticks preempted by other interrupts", "%d: %s" % (
            c["preempted_ticks"], ", ".join("%s x%d" % (k.split()[1], n)
                                           for k, n in c["preemptions_by_vector"].items()))))
        j = max(c["update_ocra"]["jitter"], c["update_tccr"]["jitter"])
        out.append(fmt_row("PWM update offset (OCR1AL write)", stat_s(c["update_ocra"])))
        out.append(fmt_row("PWM update offset (TCCR1A write)", stat_s(c["update_tccr"])))
        out.append(fmt_row("PWM update jitter (max - min)", (j, "%d" % j), "update_jitter"))
        u = c["update_ocra"]
        out.append("  %-46s %.1f %% of ticks at the minimum offset, p99 %g"
                   % ("", 100.0 * u["ticks_at_min"] / u["n"], u["p99"]))
        out.append(fmt_row("  OCR1AL write from ISR entry (no latency)", stat_s(c["update_ocra_from_entry"])))
        if "duty_effective" in c:
            d = c["duty_effective"]
            out.append(fmt_row("  new duty on the pin (next Timer1 BOTTOM)", "%s, jitter %d" % (stat_s(d), d["jitter"])))
        out.append("  where the tick's own cycles go (self cycles per tick, mean):")
        prof = c["profile_self_cycles_per_tick"]
        for i in range(0, len(prof), 3):
            out.append("    " + "   ".join("%-22s %6.1f" % (n[:22], v) for n, v in prof[i:i + 3]))
    out.append("1b. gain schedule interpolation (same run, one-point table vs two points, same gains: cycles)")
    if not failed("schedule"):
        s = r["schedule"]
        out.append(fmt_row("tick ISR, one-point table", stat_s(s["one_point"]["isr"])))
        out.append(fmt_row("tick ISR, two points (inside a segment)", stat_s(s["two_point"]["isr"])))
        a = s["added_on_recomputing_ticks"]
        out.append(fmt_row("added on a recomputing tick", "none" if a is None else "%s (%d of %d ticks)" % (
            stat_s(a), s["ticks_recomputing"], s["ticks_compared"])))
        out.append(fmt_row("added, all ticks (min / median / max)", "%+d / %+g / %+d" % (
            s["added_isr_min_all_ticks"], s["added_isr_median_all_ticks"], s["added_isr_max_all_ticks"])))
    out.append("1c. gimbal friction compensation (same scenario, compensation off / dither / all terms / "
               "observer, the default: cycles)")
    if not failed("compensation"):
        for name, v in r["compensation"].items():
            out.append(fmt_row("control_tick, %s" % name, "%s  (%+g median, %+d max)" % (
                stat_s(v["func"]), v["func_added_median"], v["func_added_max"])))
            out.append(fmt_row("  tick ISR" , "%s  (%+g median)" % (stat_s(v["isr"]), v["isr_added_median"])))
    out.append("1d. capture at the tick rate (same scenario without / with a capture of N channels: tick ISR cycles)")
    if not failed("capture"):
        for name, v in r["capture"].items():
            if isinstance(v, dict) and v.get("added_recording"):
                o = v["added_other_ticks"]
                out.append(fmt_row("added while recording, %d channels" % v["channels"], "%s  (%d ticks)" % (
                    stat_s(v["added_recording"]), v["added_recording"]["n"])))
                out.append(fmt_row("  other ticks (min / median / max)", "%+d / %+g / %+d" % (
                    o["min"], o["median"], o["max"])))
    out.append("2. law in avr-libc float (benchmark-only build)")
    if not failed("float"):
        f = r["float"]
        out.append(fmt_row("float law alone", stat_s(f["law"])))
        out.append(fmt_row("float control_tick", stat_s(f["func"])))
        out.append(fmt_row("float whole tick ISR", stat_s(f["isr"])))
        if "law_ratio_fixed_to_float" in f:
            out.append(fmt_row("fixed / float, law (medians)", "%.3f (float %.1fx slower)"
                               % (f["law_ratio_fixed_to_float"], 1 / f["law_ratio_fixed_to_float"])))
            out.append(fmt_row("fixed / float, control_tick", "%.3f" % f["func_ratio_fixed_to_float"]))
        out.append(fmt_row("float build flash", "%d B" % f["footprint"]["flash"]))
    out.append("3. footprint")
    if not failed("footprint"):
        fp = r["footprint"]
        out.append(fmt_row("flash (.text + .data)", (fp["flash"], "%d B" % fp["flash"]), "flash"))
        out.append(fmt_row("static RAM (.data + .bss + .noinit)", "%d B" % fp["static_ram"]))
        out.append(fmt_row("stack high-water in HIL (lowest SP)", "%d B" % fp["stack_high_water"]))
        if fp.get("stack_high_water_firmware") is not None:
            out.append(fmt_row("  the firmware's own (painted, STATUS)", "%d B" % fp["stack_high_water_firmware"]))
        out.append(fmt_row("static RAM + stack", (fp["ram_total"], "%d B" % fp["ram_total"]), "ram_total"))
    out.append("4. HIL speed (simulated s per wall s)")
    if not failed("speed"):
        s = r["speed"]
        out.append(fmt_row("default scenario, lockstep with plant %s%s" % (
            s.get("plant", "python"), " (loop in C), in-process" if s.get("inprocess") else ""),
                           (s["hil_x"], "%.1fx" % s["hil_x"]), "hil_x"))
        if s.get("hil_python_plant_x") is not None:
            out.append(fmt_row("  the same with plant python (a return to Python per ms)",
                               "%.1fx" % s["hil_python_plant_x"]))
        if s.get("inprocess"):
            out.append(fmt_row("  the same over pipes (two processes, one CPU)", "%.1fx" % s["hil_pipes_x"]))
        out.append(fmt_row("harness alone, same firmware and options", "%.1fx" % s["harness_alone_x"]))
        out.append(fmt_row("  with the harness's default duty sampling", "%.1fx" % s["harness_alone_duty_sampling_x"]))
        out.append(fmt_row("ratio HIL / harness alone", (s["ratio_hil_to_harness"], "%.2f" % s["ratio_hil_to_harness"]),
                           "hil_ratio"))
        if s.get("ratio_cpu_hil_to_harness") is not None:
            out.append(fmt_row("  by CPU per sim. ms (%.0f us alone; less load-dependent)" % s["harness_alone_cpu_us_per_ms"],
                               "%.2f" % s["ratio_cpu_hil_to_harness"]))
        if s.get("cpu"):
            if s.get("inprocess"):
                out.append(fmt_row("  per sim. ms: CPU (harness + Python), wall",
                                   "%.0f / %.0f us" % (s["cpu"]["python_us_per_ms"], s["cpu"]["wall_us_per_ms"])))
            c = s.get("cpu_pipes") or s["cpu"]
            out.append(fmt_row("  per sim. ms over pipes: harness / Python CPU, wall",
                               "%.0f / %.0f / %.0f us" % (c["harness_us_per_ms"],
                                                        c["python_us_per_ms"], c["wall_us_per_ms"])))
    out.append("5. serial (simulated)")
    if not failed("serial"):
        s = r["serial"]
        out.append(fmt_row("PARAM_GET round trip at %d Bd" % s["baud"], "%.3f ms" % s["param_get_ms"]))
        out.append(fmt_row("atomic PARAM_SET of 4, round trip", "%.3f ms" % s["param_set4_ms"]))
    if not failed("telemetry"):
        t = r["telemetry"]
        out.append(fmt_row("highest telemetry rate, no lost frames", "%s Hz (firmware cap %d Hz)"
                           % (t["max_rate_hz"], t["firmware_cap_hz"])))
    out.append("6. campaigns (gyrocart campaign, %s)" % "campaigns/balance-uncertainty.toml")
    if not failed("campaign"):
        c = r["campaign"]
        h, m, cl = c["hil"], c["model"], c["cluster"]
        out.append(fmt_row("HIL runs per hour per worker (10 s balance)", "%d (%.2f s a run, %d runs)"
                           % (h["runs_per_hour_per_worker"], h["mean_wall_s"], h["runs"])))
        out.append(fmt_row("model-only runs per hour per worker", "%d (%.2f s a run, %d runs)"
                           % (m["runs_per_hour_per_worker"], m["mean_wall_s"], m["runs"])))
        out.append(fmt_row("%d HIL runs on a LocalCluster of 1 / 2 workers" % cl["one"]["runs"],
                           "%.1f / %.1f s: ratio %.2f" % (cl["one"]["wall_s"], cl["two"]["wall_s"],
                                                         cl["ratio_one_to_two"])))
        short = "" if cl["one"]["runs"] >= 1000 else (
            "%d runs, not 1000 (those would take ~%.0f min at one worker here); " % (
                cl["one"]["runs"], 1000 * cl["one"]["wall_s"] / cl["one"]["runs"] / 60))
        out.append("  %-46s %s%d cores, load %.2f; cluster start %.1f / %.1f s" % (
            "", short, cl["cores"], cl["load_avg_before"], cl["one"]["cluster_start_s"],
            cl["two"]["cluster_start_s"]))
    out.append("7. model (host Python)")
    if not failed("model"):
        m = r["model"]
        out.append(fmt_row("plant RHS evaluations per s", "%.0f" % m["rhs_per_s"]))
        out.append(fmt_row("gain sets per s, exact stability test", "%.0f" % m["gain_sets_per_s"]))
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="gyrocart.bench.run", description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", default=os.path.join(ROOT, "firmware", "build", "gyrocart.elf"))
    ap.add_argument("--json", default=os.path.join(ROOT, "bench", "results.json"))
    ap.add_argument("--duration", type=float, default=None,
                    help="scenario seconds after release for the cycle runs (default: the "
                         "scenario's own, 10 s + 1 s hold: > 10^4 ticks)")
    ap.add_argument("--only", action="append", help="run only these sections (repeatable)")
    ap.add_argument("--campaign-runs", type=int, default=None, metavar="N",
                    help="HIL runs of the 1-vs-2-worker campaign comparison (default 1000: about "
                         "25 min on two idle cores; 40 for a quick look)")
    a = ap.parse_args(argv)
    if a.campaign_runs is not None and a.campaign_runs < 1:
        ap.error("--campaign-runs must be at least 1")
    if not os.path.isfile(a.elf):
        print("bench: %s: no firmware ELF" % a.elf, file=sys.stderr)
        return 1
    from . import serial, speed
    b = Bench()
    want = (lambda n: not a.only or n in a.only)
    if want("cycles"):
        b.section("cycles", lambda: cycles_section(a.elf, a.duration))
    if want("schedule"):
        b.section("schedule", lambda: schedule_section(a.elf, a.duration))
    if want("compensation"):
        b.section("compensation", lambda: compensation_section(a.elf, a.duration))
    if want("capture"):
        b.section("capture", lambda: capture_section(a.elf))
    if want("float"):
        b.section("float", lambda: float_section(b.results.get("cycles"), a.duration))
    if want("footprint"):
        b.section("footprint", lambda: footprint_section(a.elf, b.results.get("cycles")))
    if want("speed"):
        b.section("speed", lambda: speed.measure(a.elf))
    if want("serial"):
        b.section("serial", lambda: serial.rtt(a.elf))
    if want("telemetry"):
        b.section("telemetry", lambda: serial.telemetry(a.elf))
    if want("campaign"):
        from . import campaign
        b.section("campaign", lambda: campaign.measure(a.elf, a.campaign_runs or campaign.CLUSTER_RUNS))
    if want("model"):
        b.section("model", model_section)
    text = report(b)
    print(text)
    missed = []
    c, fp, sp = b.results.get("cycles"), b.results.get("footprint"), b.results.get("speed")
    checks = []
    if c:
        checks += [("law_max", c["law"]["max"]), ("isr_max", c["isr"]["max"]), ("isr_median", c["isr"]["median"]),
                   ("update_jitter", max(c["update_ocra"]["jitter"], c["update_tccr"]["jitter"]))]
    if fp:
        checks += [("flash", fp["flash"]), ("ram_total", fp["ram_total"])]
    if sp:
        checks += [("hil_x", sp["hil_x"]), ("hil_ratio", sp["ratio_hil_to_harness"])]
    targets = {n: {"value": v, "op": TARGETS[n][0], "limit": TARGETS[n][1], "unit": TARGETS[n][2],
                   "met": _met(n, v)} for n, v in checks}
    missed = [n for n, t in targets.items() if not t["met"]]
    doc = {"results": b.results, "targets": targets, "missed": missed, "failed": b.failed,
           "elf": os.path.relpath(a.elf, ROOT), "load_avg": os.getloadavg()[0]}
    with open(a.json + ".tmp", "w") as f:
        json.dump(doc, f, indent=1, sort_keys=True)
    os.replace(a.json + ".tmp", a.json)
    print("  wrote %s%s%s" % (os.path.relpath(a.json, ROOT),
                              "; targets missed: " + ", ".join(missed) if missed else "",
                              "; MEASUREMENTS FAILED: " + ", ".join(b.failed) if b.failed else ""))
    return 1 if b.failed else 0


if __name__ == "__main__":
    sys.exit(main())
