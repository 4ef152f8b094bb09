"""`make bench`, campaigns: runs per hour per worker (HIL and model-only) and the wall
time of one campaign on a LocalCluster of two workers against one.

The runs are those of campaigns/balance-uncertainty.toml (the 10 s default balance
over the scaled cart's uncertain values): HIL with the C plant, model-only with the
firmware's fixed-point law.  Per worker: runs made one after another in this process
(no cluster), 3600 / mean wall seconds.  The two-against-one comparison runs the same
CLUSTER_RUNS HIL runs on a LocalCluster of each size, timed from the first submission to
the last row (the cluster's start-up, a few seconds, is given apart); ideal is 2 on a
machine with two idle cores.
"""

import os
import tempfile
import time

from . import build

CAMPAIGN = os.path.join(build.ROOT, "campaigns", "balance-uncertainty.toml")
PER_WORKER_RUNS = {"hil": 6, "model": 6}
CLUSTER_RUNS = 1000           # the comparison's size (make bench BENCH_ARGS="--campaign-runs 40" for a quick one)


def _setup(elf):
    from ..campaign.spec import load_campaign
    from ..hil.fwparams import load_table
    return load_campaign(CAMPAIGN, build.ROOT, load_table(elf))


def per_worker(elf, mode, n):
    from ..campaign import cluster, runs
    camp = _setup(elf)
    walls, outcomes = [], []
    for i in range(n):
        t0 = time.perf_counter()
        row = runs.execute(cluster.job(camp, mode, i, build.ROOT, elf))
        walls.append(time.perf_counter() - t0)
        outcomes.append(row["outcome"])
    mean = sum(walls) / len(walls)
    return {"runs": n, "mean_wall_s": round(mean, 3), "runs_per_hour_per_worker": round(3600.0 / mean),
            "outcomes": outcomes}


def _cluster_wall(camp, elf, workers, n, out_dir):
    from ..campaign import cluster, store
    from ..campaign.runs import RESULT_COLUMNS
    t0 = time.perf_counter()
    client, lc = cluster.open_client(workers=workers)
    started = time.perf_counter() - t0
    try:
        camp.runs = n
        os.makedirs(out_dir)
        cols = ["index", "seed"] + [p.name for p in camp.params] + list(RESULT_COLUMNS)
        st = store.Store(out_dir, cols, dict(hash=camp.text_hash, mode="hil", columns=cols), resume=False)
        t1 = time.perf_counter()
        cluster.run_campaign(camp, "hil", st, build.ROOT, elf, client=client)
        wall = time.perf_counter() - t1
        st.close()
        workers_seen = len({r["worker"] for r in st.done.values()})
    finally:
        client.close()
        lc.close()
    return {"workers": workers, "runs": n, "wall_s": round(wall, 2), "cluster_start_s": round(started, 2),
            "workers_that_ran": workers_seen}


def measure(elf, cluster_runs=CLUSTER_RUNS):
    res = {"hil": per_worker(elf, "hil", PER_WORKER_RUNS["hil"]),
           "model": per_worker(elf, "model", PER_WORKER_RUNS["model"])}
    with tempfile.TemporaryDirectory(prefix="gyrocart-bench-campaign-") as d:
        one = _cluster_wall(_setup(elf), elf, 1, cluster_runs, os.path.join(d, "one"))
        two = _cluster_wall(_setup(elf), elf, 2, cluster_runs, os.path.join(d, "two"))
    res["cluster"] = {"one": one, "two": two, "ratio_one_to_two": round(one["wall_s"] / two["wall_s"], 3),
                      "cores": os.cpu_count(), "load_avg_before": os.getloadavg()[0]}
    return res
