"""Control-tick cycles of a firmware ELF, measured from outside while it runs a HIL scenario.

The scenario runs in lockstep with the Python plant (gyrocart.hil.Runner) exactly as
`gyrocart sim` runs it, but on bench/build/gyrocart-hil-trace (the unmodified harness
plus the cycle tracer, bench/trace/hil_trace.c), which writes one record per tick.

Conventions of the figures (all in CPU cycles at 16 MHz):
- isr: the tick interrupt's own cycles, from the vector's JMP to its RETI, without the
  interrupts that preempt it (it runs with interrupts enabled), plus the 4 cycles of
  the chip's interrupt response (push PC, vector), which simavr services in zero cycles
  (ATmega128 datasheet, "Interrupt Response Time");
- isr_span: vector entry to the end of RETI, preempting interrupts included;
- func: control_tick's own cycles (control_tick_gains since the gain schedule), CALL and
  RET included (rate filters + law + sign);
- law: the law's inlined instructions (and any routine they call);
- update offset: from the Timer0 compare match that raised the tick to the start of the
  instruction that writes OCR1AL (the gimbal duty, the second and committing byte of the
  16-bit write) or TCCR1A (the PWM COM bits); jitter = max - min of the offset.
  The compare matches are taken on the ideal 16000-cycle grid through the earliest one
  (simavr raises the flag at the first instruction boundary at or after the match, so
  a raise can be up to one instruction late; the grid removes that).
- duty_effective: when the new OCR1A value reaches the pin, the next Timer1 BOTTOM after
  the write (OCR1x is double-buffered in fast PWM); its jitter is 0 when every write of
  the run falls inside the same PWM period of the tick, else a multiple of 800.
- stack: RAMEND - the lowest SP seen at any instruction boundary of the whole run.
"""

import os
import tempfile

import numpy as np

from gyrocart.hil import board

from . import build, elfinfo

CHIP_INT_RESPONSE = 4        # cycles: ATmega128 datasheet, interrupt response time
TICK = board.clock().tick    # cycles per control tick (firmware/board.h, config.h)
PWM_TOP = 799                # firmware/drv/motors.h MOTOR_PWM_TOP: 20 kHz at clk/1
FIELDS = ("match", "entry", "exit", "own", "func", "law", "ocra", "ocrb", "tccr", "nested")


def control_function(syms):
    """The function the tick calls for rate filters + law: control_tick_gains since the
    gain schedule, control_tick before."""
    return "control_tick_gains" if "control_tick_gains" in syms else "control_tick"


def law_spans(kind):
    root = build.ROOT
    if kind == "fixed":
        return [("control.c",) + elfinfo.function_span(os.path.join(root, "firmware/logic/control.c"), "law"),
                ("mul16.h",) + elfinfo.function_span(os.path.join(root, "firmware/logic/mul16.h"), "mul_ss16"),
                ("mul16.h",) + elfinfo.function_span(os.path.join(root, "firmware/logic/mul16.h"), "msub_ss16")]
    return [("control_float.c",) + elfinfo.function_span(os.path.join(root, "bench/float/control_float.c"), "law_with")]


def parse_trace(path):
    recs, tail, prof = [], {}, {}
    with open(path) as f:
        for line in f:
            p = line.split()
            if p[0] == "T":
                recs.append([int(x) for x in p[1:]])
            elif p[0] == "H":
                prof[int(p[1])] = int(p[2])
            elif p[0] == "V":
                tail.setdefault("preempt_by", {})[int(p[1])] = int(p[2])
            else:
                tail[p[0]] = int(p[1])
    tail["profile"] = prof
    arr = np.array(recs, dtype=np.int64).reshape(-1, len(FIELDS))
    return {k: arr[:, i] for i, k in enumerate(FIELDS)}, tail


def _vector_names(header=None):
    """{vector number: name} from avr-libc's ATmega128 header (gyrocart.hil.avrlibc finds it)."""
    import re
    from gyrocart.hil.avrlibc import m128_header
    from gyrocart.hil.harness import HarnessError
    try:
        text = open(header or m128_header()).read()
    except (OSError, HarnessError):
        return {}
    return {int(n): name for name, n in re.findall(r"#define\s+(\w+)_vect_num\s+(\d+)", text)}


def _vector_name(elf, v, _names={}):
    if not _names:
        _names.update(_vector_names())
    return "%d %s" % (v, _names.get(v, "?"))


def _where(elf, pc):
    """'function+offset' of a flash byte address."""
    if pc is None:
        return None
    best = None
    for name, (addr, size) in elfinfo.symbols(elf).items():
        if addr <= pc < addr + max(size, 1) and addr < 0x800000 and size:
            best = "%s+%#x" % (name, pc - addr)
    return best or hex(pc)


def profile_by_function(elf, prof, ticks, top=12):
    """Self cycles per tick of each function that ran in the tick, largest first."""
    funcs = sorted((a, a + n, name) for name, (a, n) in elfinfo.symbols(elf).items()
                   if n and a < 0x800000)
    per = {}
    for pc, cyc in prof.items():
        name = next((nm for lo, hi, nm in funcs if lo <= pc < hi), hex(pc))
        per[name] = per.get(name, 0) + cyc
    rows = sorted(per.items(), key=lambda kv: -kv[1])
    return [[name, round(c / ticks, 1)] for name, c in rows[:top]]


def stats(x):
    x = np.asarray(x)
    return {"min": int(x.min()), "median": float(np.median(x)), "p99": float(np.percentile(x, 99)),
            "max": int(x.max()), "n": int(x.size)}


def measure(elf, scenario="balance", duration=None, kind="fixed", per_tick=False, pause_hook=None):
    """Run the scenario on the traced harness; returns the figures (dict) and the run.
    per_tick: also the tick ISR's own cycles of every tick (res["isr_per_tick"], a list).
    pause_hook: the Runner's, called as hook(runner, step_index, harness) (capture_cost)."""
    from gyrocart.hil.harness import repo_root
    from gyrocart.hil.runner import Runner
    from gyrocart.hil.scenario import load_scenario
    exe = build.tracer()
    syms = elfinfo.symbols(elf)
    fname = control_function(syms)
    func = syms[fname][0]
    ranges = elfinfo.law_ranges(elf, fname, law_spans(kind))
    # a scenario name, or a Scenario already loaded (and changed: schedule_cost)
    scn = load_scenario(scenario, repo_root()) if isinstance(scenario, str) else scenario
    if duration is not None:
        scn = scn.with_(duration=duration)
    # one STATUS request 0.1 s before the end: the firmware's own (painted) stack
    # high-water mark, to compare with the lowest SP the tracer sees
    scn = scn.with_(serial=list(scn.serial) + [{"t": scn.duration - 0.1, "send": "status", "params": {}}])
    with tempfile.TemporaryDirectory() as d:
        cfg = os.path.join(d, "trace.cfg")
        out = os.path.join(d, "trace.txt")
        with open(cfg, "w") as f:
            f.write("out %s\nfunc %#x\n" % (out, func))
            for lo, hi in ranges:
                f.write("law %#x %#x\n" % (lo, hi))
        old = os.environ.get("GYROCART_TRACE")
        os.environ["GYROCART_TRACE"] = cfg
        try:
            runner = Runner(scn, elf, binary=exe)
            if pause_hook is not None:
                runner.pause_hook = lambda i, h: pause_hook(runner, i, h)
            run = runner.run()
        finally:
            if old is None:
                del os.environ["GYROCART_TRACE"]
            else:
                os.environ["GYROCART_TRACE"] = old
        if not os.path.exists(out):
            raise RuntimeError("the tracer wrote no records")
        r, tail = parse_trace(out)
    if run.resets:
        # a reset empties simavr's interrupt stack under the tracer: its tick bookkeeping
        # would be wrong from there on
        raise RuntimeError("the MCU reset %d times during the cycle run" % run.resets)
    n = r["entry"].size
    if n < 2:
        raise RuntimeError("only %d ticks traced" % n)
    # the compare-match grid: period exactly TICK (checked), phase of the earliest raise
    k = np.round((r["match"] - r["match"][0]) / TICK).astype(np.int64)
    phase = int(np.min(r["match"] - k * TICK))
    grid = phase + k * TICK
    raise_late = r["match"] - grid
    res = {
        "elf": os.path.relpath(elf, build.ROOT),
        "scenario": scn.name,
        "ticks": int(n),
        "isr": stats(r["own"] + CHIP_INT_RESPONSE),
        "isr_simavr": stats(r["own"]),
        "isr_span": stats(r["exit"] - r["entry"] + CHIP_INT_RESPONSE),
        "func": stats(r["func"]),
        "law": stats(r["law"]),
        "latency": stats(r["entry"] - grid),
        "match_raise_late": stats(raise_late),
        "preempted_ticks": int(np.count_nonzero(r["nested"])),
        "preemptions_by_vector": {_vector_name(elf, v): n for v, n in sorted(tail.get("preempt_by", {}).items())},
        "law_ranges": [[hex(a), hex(b)] for a, b in ranges],
        "profile_self_cycles_per_tick": profile_by_function(elf, tail["profile"], n),
        "min_sp": tail.get("S"),
        "ramend": tail.get("R"),
        "min_sp_at": _where(elf, tail.get("P")),
        "stack_high_water": (tail["R"] - tail["S"]) if "S" in tail and "R" in tail else None,
        "pwm_writes_outside_tick": tail.get("W"),
        "ticks_due_inside_a_tick": tail.get("N"),
        "sim_s": run.sim_s,
        "resets": run.resets,
    }
    if per_tick:
        res["isr_per_tick"] = (r["own"] + CHIP_INT_RESPONSE).tolist()
    for reg in ("ocra", "tccr"):
        has = r[reg] > 0
        if not np.all(has):
            raise RuntimeError("%d ticks without a write to %s" % (int(np.count_nonzero(~has)), reg))
        off = r[reg] - grid
        res["update_" + reg] = stats(off)
        res["update_" + reg]["jitter"] = int(off.max() - off.min())
        # how often the update is delayed (by an interrupt before it in the tick)
        res["update_" + reg]["ticks_at_min"] = int(np.count_nonzero(off == off.min()))
        # the same from the ISR's entry: without the entry latency
        res["update_" + reg + "_from_entry"] = stats(r[reg] - r["entry"])
    # the firmware's own figure (STATUS stack_free, from its painted stack), if asked for
    status = [fr for _, fr in run.replies if fr.type == 0x82 and len(fr.payload) >= 35]
    if status:
        # stack_free is of the stack's reserve, the top STACK_RESERVE bytes (drv/stack.h)
        room = board.define("STACK_RESERVE", "config.h")
        res["stack_high_water_firmware"] = room - int.from_bytes(status[-1].payload[33:35], "little")
    # When the gimbal's new duty reaches the pin: OCR1A is double-buffered in fast PWM
    # and takes the written value at the next BOTTOM of Timer1 (every PWM_TOP + 1 cycles
    # from Timer1's start; ATmega128 datasheet, fast PWM mode)
    if "B" in tail and tail.get("X") == 0 and tail["B"] > 0:
        period = PWM_TOP + 1
        eff = tail["B"] + period * -((tail["B"] - (r["ocra"] + 1)) // period)
        off = eff - grid
        res["duty_effective"] = stats(off)
        res["duty_effective"]["jitter"] = int(off.max() - off.min())
    states = np.asarray(run.rows.get("state", []))
    if states.size:
        res["balancing_ticks_fraction"] = float(np.mean(states == 3))
        res["final_state"] = int(states[-1])
    return res, run


# The gain schedule's cost: the same default scenario twice, once with the
# default one-point table and once with a two-point table whose points carry the SAME
# gains (2000 and 8000 rpm): the law, and so the whole run, is identical tick for tick,
# but at ~5000 rpm the schedule is inside a segment, so each time the speed measurement
# changes (every 16 ticks at most) the tick recomputes the gains on the blend path
# (segment search, position in the segment, four steps).  The per-tick difference of the
# tick ISR's own cycles is what the interpolation adds; it is nonzero on the recomputing
# ticks only (the others differ by the cache check alone, which both runs make).
SCHEDULE_PARAMS = {"sched_n": 2, "wheel_arm": 2000, "sched1_rpm": 8000}
SKIP_BOOT_TICKS = 50


def schedule_cost(elf, scenario="balance", duration=None):
    from gyrocart.hil.harness import repo_root
    from gyrocart.hil.scenario import load_scenario
    base, _ = measure(elf, scenario, duration, "fixed", per_tick=True)
    scn = load_scenario(scenario, repo_root())
    p = dict(scn.firmware["params"])
    missing = [g for g in ("k_alpha", "c_alpha", "k_phi") if g not in p]
    if missing:
        raise RuntimeError("scenario %s does not set %s: the two runs would differ" % (scenario, missing))
    pts = dict(SCHEDULE_PARAMS)
    for g in ("k_alpha", "c_alpha", "k_phi", "k_phidot"):
        pts["sched1_" + g] = p.get(g, 0)
    sched, _ = measure(elf, scn.with_(firmware=dict(scn.firmware, params=dict(p, **pts))), duration, "fixed",
                       per_tick=True)
    a, b = np.array(base.pop("isr_per_tick")), np.array(sched.pop("isr_per_tick"))
    if a.size != b.size or base["law"] != sched["law"] or base["func"] != sched["func"]:
        raise RuntimeError("the two runs differ beyond the interpolation (ticks %d vs %d)" % (a.size, b.size))
    # the first ticks differ anyway: the boot-time PARAM_SET is longer with the table
    d = (b - a)[SKIP_BOOT_TICKS:]
    hit = d != 0
    out = {"one_point": {k: base[k] for k in ("isr", "func", "law", "ticks")},
           "two_point": {k: sched[k] for k in ("isr", "func", "law", "ticks")},
           "table": pts,
           "ticks_compared": int(d.size), "boot_ticks_skipped": SKIP_BOOT_TICKS,
           "ticks_recomputing": int(np.count_nonzero(hit)),
           "added_on_recomputing_ticks": stats(d[hit]) if np.any(hit) else None,
           "added_isr_median_all_ticks": float(np.median(d)),
           "added_isr_max_all_ticks": int(d.max()), "added_isr_min_all_ticks": int(d.min())}
    return out


# The friction compensation's configurations (raw firmware parameters,
# firmware/logic/friction.h, observer.h), each stated whole over the scenario's (the
# default balance runs the observer): off, the 0.2 N m dither alone, every feedforward term
# on with the dither (ff_coulomb = N tau_c of the scaled cart, ff_width 0.05 rad/s, a small
# viscous part), and the disturbance observer alone at 160 Hz, the default (its model the
# table's defaults, the scaled cart's).
COMP_CONFIGS = {
    "off": {"ff_coulomb": 0, "ff_viscous": 0, "dither": 0, "obs_hz": 0},
    "dither": {"ff_coulomb": 0, "ff_viscous": 0, "dither": 2492, "dither_ticks": 10, "obs_hz": 0},
    "all three terms": {"ff_coulomb": 257, "ff_width": 385, "ff_viscous": 16, "dither": 2492, "dither_ticks": 10,
                        "obs_hz": 0},
    "observer 160 Hz (default)": {"ff_coulomb": 0, "ff_viscous": 0, "dither": 0, "obs_hz": 160},
}


def compensation_cost(elf, scenario="balance", duration=None):
    """The default scenario once per COMP_CONFIGS entry on the same ELF: control_tick
    (rate filters, law, M_c) and the tick ISR, and what each adds to the run without
    compensation (medians and maxima; the runs' trajectories differ, so tick by tick
    differences mean nothing)."""
    from gyrocart.hil.harness import repo_root
    from gyrocart.hil.scenario import load_scenario
    scn = load_scenario(scenario, repo_root())
    p = dict(scn.firmware["params"])
    out = {}
    for name, over in COMP_CONFIGS.items():
        res, _ = measure(elf, scn.with_(firmware=dict(scn.firmware, params=dict(p, **over))), duration, "fixed")
        out[name] = {k: res[k] for k in ("isr", "func", "law", "ticks")}
    off = out["off"]
    for name in COMP_CONFIGS:
        r = out[name]
        r["func_added_median"] = r["func"]["median"] - off["func"]["median"]
        r["func_added_max"] = r["func"]["max"] - off["func"]["max"]
        r["isr_added_median"] = r["isr"]["median"] - off["isr"]["median"]
    return out


CAPTURE_AT_S = 0.5           # capture_cost: the CAPTURE request, scenario time


def capture_cost(elf, scenario="balance", duration=2.0, masks=(0x06, 0xFF), decimate=1):
    """What a running capture adds to the tick: the scenario once without a capture and
    once per mask with one (CAPTURE at CAPTURE_AT_S, as many records as the buffer holds);
    the capture changes no output, so the runs are the same tick for tick and the
    difference of each tick's ISR cycles is the capture's own cost (the request's bytes
    and reply only add interrupts, which the ISR figure excludes).  Returns, per mask,
    the added cycles over the recording ticks and over the others (min / median / max)."""
    from gyrocart.hil.harness import repo_root
    from gyrocart.hil.phaselock import F_CPU
    from gyrocart.hil.scenario import load_scenario
    from gyrocart.protocol import messages as msg
    scn = load_scenario(scenario, repo_root())
    base, _ = measure(elf, scn, duration, "fixed", per_tick=True)
    out = {"scenario": scn.name, "duration_s": duration}
    for mask in masks:
        nch = bin(mask).count("1")
        sent = []

        def hook(runner, i, h, mask=mask, sent=sent):
            if not sent and (h.ideal - runner.origin) / F_CPU >= CAPTURE_AT_S:
                sent.append(runner.request(msg.MsgType.CAPTURE, bytes((mask, decimate)) + (1000 // nch).to_bytes(2, "little")))
        res, run = measure(elf, scn, duration, "fixed", per_tick=True, pause_hook=hook)
        a, b = np.array(base["isr_per_tick"]), np.array(res["isr_per_tick"])
        if a.size != b.size:
            raise RuntimeError("the runs traced %d and %d ticks" % (a.size, b.size))
        d = b - a
        n_rec = int(1000 // nch)
        changed = np.flatnonzero(d)
        if not changed.size:
            raise RuntimeError("mask 0x%02x: no tick changed: the capture did not run" % mask)
        # the recording ticks: from the first tick that changed, one every `decimate`
        rec = np.zeros(d.size, bool)
        rec[changed[0]:changed[0] + n_rec * decimate:decimate] = True
        out["mask_0x%02x" % mask] = {"channels": nch, "records": n_rec, "decimate": decimate,
                                      "ticks_changed": int(changed.size),
                                      "added_recording": stats(d[rec]),
                                      "added_other_ticks": stats(d[~rec]),
                                      "isr_with": stats(b[rec]), "isr_without": stats(a[rec])}
    return out
