"""Files a run writes: CSV of the rows, a PNG plot, a VCD of the exchanged signals, JSON.

The VCD holds what crossed the harness boundary once per control tick (encoder
counts, bridge commands and pins, firmware state), not pin edges inside a tick:
the harness times those edges but does not trace them.
"""

import csv
import json
import math

import numpy as np

from .recorder import COLUMNS, csv_header, csv_row

def write_csv(run, path):
    """Every row the run kept, in the format the recorder streams (recorder.csv_row)."""
    R = run.rows
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(csv_header())
        cols = [R[c] for c in COLUMNS]
        floats = tuple(c.dtype.kind == "f" for c in cols)
        for row in zip(*cols):
            w.writerow(csv_row(row, floats))


def state_changes(run):
    return [(t, text[6:]) for t, text in run.events if text.startswith("state ")]


def write_plot(run, path, title=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    R = run.rows
    t = R["t"]
    fig, ax = plt.subplots(4, 1, sharex=True, figsize=(9, 9))
    ax[0].plot(t, np.degrees(R["phi"]), lw=1)
    ax[0].set_ylabel("phi (deg)")
    ax[1].plot(t, np.degrees(R["alpha"]), lw=1, color="tab:orange")
    ax[1].set_ylabel("alpha (deg)")
    # what drives the gimbal: the signed duty, 0 while the bridge brakes (BRAKE pin high)
    ax[2].plot(t, 100 * np.where(R["gimbal_brake"], 0.0, R["gimbal_cmd"]), lw=1, color="tab:green")
    ax[2].set_ylabel("gimbal drive (% duty)")
    ax[3].plot(t, R["omega_rpm"], lw=1, color="tab:red")
    ax[3].set_ylabel("flywheel (rpm)")
    ax[3].set_xlabel("t (s), 0 = release")
    # state names at the top; one closer than ~4 % of the time span to the previous
    # label goes lower, so a quick INIT -> READY -> BALANCING stays readable
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    last_tc, level = None, 0
    for tc, name in state_changes(run):
        for a in ax:
            a.axvline(tc, color="0.5", lw=0.8, ls="--")
        level = (level + 1) % 3 if last_tc is not None and tc - last_tc < 0.04 * span else 0
        last_tc = tc
        ax[0].annotate(name, (tc, 1.0 - 0.3 * level), xycoords=("data", "axes fraction"), rotation=90,
                       va="top", ha="right", fontsize=7, color="0.3")
    for a in ax:
        a.grid(True, lw=0.3)
    fig.suptitle(title or "HIL: %s" % run.scenario.name)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_vcd(run, path):
    """Value change dump at 1 us resolution of the per-tick exchanged signals."""
    R = run.rows
    sigs = [("tilt_count", "integer", 32), ("gimbal_count", "integer", 32), ("fw_tilt", "integer", 16),
            ("fw_gimbal", "integer", 16), ("gimbal_cmd", "real", 64), ("wheel_cmd", "real", 64),
            ("gimbal_brake", "wire", 1), ("wheel_brake", "wire", 1), ("led", "wire", 1),
            ("state", "integer", 8), ("phi", "real", 64), ("alpha", "real", 64)]
    ids = {name: chr(33 + i) for i, (name, _, _) in enumerate(sigs)}
    t0 = float(R["t"][0]) if len(R["t"]) else 0.0
    with open(path, "w") as f:
        f.write("$timescale 1us $end\n$scope module gyrocart_hil $end\n")
        for name, kind, width in sigs:
            f.write("$var %s %d %s %s $end\n" % (kind, width, ids[name], name))
        f.write("$upscope $end\n$enddefinitions $end\n")
        last = {}
        for i in range(len(R["t"])):
            lines = []
            for name, kind, width in sigs:
                v = R[name][i]
                if last.get(name) == v:
                    continue
                last[name] = v
                if kind == "real":
                    lines.append("r%.9g %s" % (float(v), ids[name]))
                elif kind == "wire":
                    lines.append("%d%s" % (int(bool(v)), ids[name]))
                else:
                    lines.append("b%s %s" % (format(int(v) & ((1 << width) - 1), "b"), ids[name]))
            if lines:
                f.write("#%d\n%s\n" % (int(round((float(R["t"][i]) - t0) * 1e6)), "\n".join(lines)))


def to_json(summary, criteria):
    d = dict(summary)
    d["criteria"] = [{"name": n, "passed": bool(p), "detail": det} for n, p, det in criteria]
    d["passed"] = all(p for _, p, _ in criteria)
    return json.dumps(d, indent=2, sort_keys=True, default=lambda o: None if isinstance(o, float) and math.isnan(o) else str(o))


def format_summary(summary, criteria):
    s = summary
    lines = ["scenario %s: %.2f s simulated in %.2f s (%.1fx real time)" % (
        s["scenario"], s["sim_s"], s["wall_s"], s["speed_factor"] or 0)]
    lines.append("  settled: %s%s" % ("yes" if s["settled"] else "no",
                                      ", after %.3f s" % s["settle_time_s"] if s["settled"] else ""))
    lines.append("  max |phi|: %.3f deg, max |alpha|: %.3f deg" % (s["max_abs_phi_deg"] or 0,
                                                                   s["max_abs_alpha_deg"] or 0))
    r = s.get("rest")
    if r:
        lines.append("  residual oscillation from %g s on: max |phi| %.3f deg, max |alpha| %.3f deg, "
                     "gimbal duty %.1f %% RMS" % (r["after_s"], r["max_abs_phi_deg"], r["max_abs_alpha_deg"],
                                                  r["gimbal_duty_rms_pct"]))
    lines.append("  firmware state at the end: %s, faults: %s" % (
        s["final_state"] or "unknown (no telemetry)",
        "none" if not s["firmware_faults"] else "0x%04x" % s["firmware_faults"]))
    if s["injected_faults"]:
        lines.append("  injected: %s" % "; ".join(s["injected_faults"]))
    if s["resets"] or s["mcu_stopped"]:
        lines.append("  MCU resets: %d%s" % (s["resets"], ", MCU STOPPED" if s["mcu_stopped"] else ""))
    for r in s.get("resumes") or ():
        lines.append("  reset at %.3f s: first control tick after %s, gimbal driven again after %s"
                     % (r["t"], "never" if r["first_tick_s"] is None else "%.1f ms" % (1e3 * r["first_tick_s"]),
                        "never" if r["driving_s"] is None else "%.1f ms" % (1e3 * r["driving_s"])))
    br = s.get("bridges")
    if br:
        m, o = br["max_current_a"], br["over_rating_s"]
        lines.append("  bridges: largest current gimbal %.2f A, wheel %.2f A; above the continuous rating "
                     "%.3f / %.3f s; current-limit trips %d / %d; thermal flag low %.3f / %.3f s"
                     % (m["gimbal"], m["wheel"], o["gimbal"], o["wheel"], br["current_limit_trips"]["gimbal"],
                        br["current_limit_trips"]["wheel"], br["thermal_flag_s"]["gimbal"],
                        br["thermal_flag_s"]["wheel"]))
        if br["floating_s"]:
            lines.append("  bridge inputs FLOATING (no drive, no pull) for %.4f s" % br["floating_s"])
    ge = s.get("gimbal_encoder")
    if ge:
        lines.append("  gimbal encoder: edges at most %.0f /s (closest pair), %d in one tick; illegal "
                     "transitions: firmware %s, on the pins %s" % (ge["max_edges_per_s"], ge["max_edges_per_tick"],
                                                                   ge["illegal_firmware"], ge["illegal_harness"]))
    for name, ok, det in criteria:
        lines.append("  %s %s: %s" % ("PASS" if ok else "FAIL", name, det))
    return "\n".join(lines)
