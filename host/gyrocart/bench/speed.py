"""HIL speed: simulated seconds per wall second of the default scenario in lockstep with
the plant (gyrocart.hil.Runner as `gyrocart sim` runs it: the harness in-process,
gyrocart.hil.inproc, and the C plant with the per-millisecond loop in C, where hil/build
has them; also with the Python plant, the runner making every step, and over pipes with
both processes pinned to one CPU, for comparison), and of the harness alone on the same firmware for the same simulated time
(gyrocart-hil --free-run: inputs held, no plant), measured in one bench run, best of
`repeat` (other load on the machine only ever slows a run down).  The harness alone runs
with the options the Runner gives it (--duty-sample 0: gyrocart.hil.runner starts the
harness so), and also with the harness's default duty sampling, for reference."""

RUNNER_HARNESS_OPTIONS = ["--duty-sample", "0"]     # as gyrocart.hil.runner.Runner.run

import re
import resource
import subprocess

from gyrocart.hil.harness import default_harness_path, repo_root
from gyrocart.hil.runner import Runner, c_plant_available
from gyrocart.hil.scenario import load_scenario


def free_run(elf, seconds, options=(), cpu=None):
    """Simulated s per wall s; cpu: a list that gets the run's CPU us per simulated ms."""
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run([default_harness_path(), "--free-run", "%g" % seconds] + list(options) + [str(elf)],
                       capture_output=True, text=True, timeout=300)
    m = re.search(r"= ([\d.]+)x real time", p.stderr)
    if p.returncode != 0 or not m:
        raise RuntimeError("free-run failed: %s" % p.stderr.strip())
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if cpu is not None:
        cpu.append((c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) / (seconds * 1e3) * 1e6)
    return float(m.group(1))


def _lockstep(elf, scn, repeat, inprocess, plant=None):
    hil = []
    sim_s = None
    cpu = None
    for _ in range(repeat):
        c0, s0 = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
        run = Runner(scn, str(elf), pin=True, inprocess=inprocess, plant=plant).run()
        c1, s1 = resource.getrusage(resource.RUSAGE_CHILDREN), resource.getrusage(resource.RUSAGE_SELF)
        if run.dead or run.wall_s <= 0:
            raise RuntimeError("the HIL run did not complete")
        x = run.sim_s / run.wall_s
        if not hil or x > max(hil):
            # CPU per simulated ms: where the time of the best run went
            ms = run.sim_s * 1e3
            cpu = {"harness_us_per_ms": (c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) / ms * 1e6,
                   "python_us_per_ms": (s1.ru_utime + s1.ru_stime - s0.ru_utime - s0.ru_stime) / ms * 1e6,
                   "wall_us_per_ms": run.wall_s / ms * 1e6}
        hil.append(x)
        sim_s = run.sim_s
    return hil, sim_s, cpu, run.inprocess


def measure(elf, scenario="balance", repeat=3):
    scn = load_scenario(scenario, repo_root())
    hil, sim_s, cpu, inproc = _lockstep(elf, scn, repeat, None)       # as gyrocart sim runs
    pipes, _, cpu_pipes, _ = _lockstep(elf, scn, repeat, False) if inproc else (hil, sim_s, cpu, False)
    # the Python plant: the runner makes every step (the path the loop in C replaces)
    py, _, cpu_py, _ = _lockstep(elf, scn, repeat, None, plant="python")
    alone_cpu = []
    alone = max(free_run(elf, sim_s, RUNNER_HARNESS_OPTIONS, alone_cpu) for _ in range(repeat))
    alone_sampling = max(free_run(elf, sim_s) for _ in range(repeat))
    best = max(hil)
    return {"scenario": scenario, "sim_s": sim_s, "hil_x": best, "harness_alone_x": alone,
            "harness_alone_duty_sampling_x": alone_sampling, "harness_options": RUNNER_HARNESS_OPTIONS,
            "ratio_hil_to_harness": best / alone, "runs_x": hil, "cpu": cpu, "inprocess": inproc,
            "hil_pipes_x": max(pipes), "cpu_pipes": cpu_pipes, "hil_python_plant_x": max(py),
            "cpu_python_plant": cpu_py, "harness_alone_cpu_us_per_ms": min(alone_cpu),
            # CPU time per simulated ms depends far less on the machine's other load than wall time
            "ratio_cpu_hil_to_harness": min(alone_cpu) / (cpu["harness_us_per_ms"] + cpu["python_us_per_ms"]),
            "plant": "c" if c_plant_available() else "python"}
