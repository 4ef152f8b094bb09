"""HIL speed: simulated seconds per wall second of the default scenario in lockstep with
the Python plant (gyrocart.hil.Runner, both processes pinned to one CPU as `gyrocart sim`
runs them), and of the harness alone on the same firmware for the same simulated time
(gyrocart-hil --free-run: inputs held, no plant), measured in one bench run, best of
`repeat` (other load on the machine only ever slows a run down)."""

import re
import subprocess

from gyrocart.hil.harness import default_harness_path, repo_root
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario


def free_run(elf, seconds):
    p = subprocess.run([default_harness_path(), "--free-run", "%g" % seconds, str(elf)],
                       capture_output=True, text=True, timeout=300)
    m = re.search(r"= ([\d.]+)x real time", p.stderr)
    if p.returncode != 0 or not m:
        raise RuntimeError("free-run failed: %s" % p.stderr.strip())
    return float(m.group(1))


def measure(elf, scenario="balance", repeat=2):
    scn = load_scenario(scenario, repo_root())
    hil = []
    sim_s = None
    for _ in range(repeat):
        run = Runner(scn, str(elf), pin=True).run()
        if run.dead or run.wall_s <= 0:
            raise RuntimeError("the HIL run did not complete")
        hil.append(run.sim_s / run.wall_s)
        sim_s = run.sim_s
    alone = max(free_run(elf, sim_s) for _ in range(repeat))
    best = max(hil)
    return {"scenario": scenario, "sim_s": sim_s, "hil_x": best, "harness_alone_x": alone,
            "ratio_hil_to_harness": best / alone, "runs_x": hil}
