"""The runs of a campaign on a Dask cluster, their rows stored as they arrive.

By default a LocalCluster of one single-threaded worker process per core (`workers`
to choose); `scheduler` is the address of an existing cluster's scheduler instead
(docs/campaign.md: one on SLURM with dask-jobqueue).  Its workers need this package
and the same repository (the firmware ELF, hil/build) at the same path: a shared file
system, as clusters have.  At most WINDOW_PER_WORKER runs per worker are in flight, so a
campaign of any size holds only a window of futures; a finished run's row goes to the
store at once, and the progress line shows the runs done and the success rate so far.
"""

import logging
import os
import sys
import time

from ..errors import UsageError
from .runs import execute
from .samples import sample_docs
from .sampling import draw, run_seed

WINDOW_PER_WORKER = 4


def job(camp, mode, index, root, elf):
    seed = run_seed(camp.seed, index)
    values = draw(camp.params, seed)
    scn_doc, cart_doc = sample_docs(camp, values, seed, index)
    return dict(mode=mode, index=index, seed=seed, values=values, scn_doc=scn_doc, cart_doc=cart_doc,
                root=root, elf=elf)


def lost_row(j, exc):
    """The row of a run whose worker did not return one: an error, with the reason."""
    from .runs import RESULT_COLUMNS
    row = dict(index=j["index"], seed=j["seed"], **j["values"])
    row.update({k: "" for k in RESULT_COLUMNS})
    row.update(outcome="error", note="the worker was lost: %s: %s" % (type(exc).__name__, exc))
    return row


def open_client(workers=None, scheduler=None):
    """(client, cluster or None)."""
    from dask.distributed import Client, LocalCluster
    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise UsageError("--scheduler %s: cannot connect: %s" % (scheduler, exc)) from None
    n = workers or os.cpu_count() or 1
    # dashboard_address ":0": any free port (the default 8787 may be taken by another cluster)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


class Progress:
    """`runs done/total, success so far` on one line (a terminal) or every tenth (a log)."""

    def __init__(self, total, done, stream=None):
        self.total, self.n, self.ok, self.counted = total, done, 0, 0
        self.stream = sys.stderr if stream is None else stream
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.every = max(1, total // 10)
        self.t0 = time.perf_counter()

    def add(self, row):
        self.n += 1
        if row.get("outcome") in ("pass", "fail"):
            self.counted += 1
            self.ok += row["outcome"] == "pass"
        if self.tty or self.n % self.every == 0 or self.n == self.total:
            self.show()

    def line(self):
        rate = "%.1f %% (%d/%d)" % (100.0 * self.ok / self.counted, self.ok, self.counted) if self.counted else "-"
        return "campaign: %d/%d runs, success %s, %.0f s" % (self.n, self.total, rate,
                                                             time.perf_counter() - self.t0)

    def show(self):
        if self.tty:
            self.stream.write("\r" + self.line() + ("\n" if self.n == self.total else ""))
        else:
            self.stream.write(self.line() + "\n")
        self.stream.flush()


def run_campaign(camp, mode, store, root, elf, workers=None, scheduler=None, progress=None, client=None):
    """Run every sample the store does not hold yet; each row to store.add as it arrives."""
    todo = [i for i in range(camp.runs) if i not in store.done]
    if not todo:
        return
    own = client is None
    cluster = None
    if own:
        client, cluster = open_client(workers, scheduler)
    try:
        from dask.distributed import as_completed
        n_workers = max(1, len(client.scheduler_info().get("workers", {})) or (workers or 1))
        window = WINDOW_PER_WORKER * n_workers
        pending = iter(todo)
        index = {}

        def submit(i):
            j = job(camp, mode, i, root, elf)
            f = client.submit(execute, j, pure=False)
            index[f.key] = j
            return f

        ac = as_completed([submit(i) for _, i in zip(range(window), pending)])
        for fut in ac:
            j = index.pop(fut.key)
            try:
                row = fut.result()
            except Exception as exc:      # the worker itself died (KilledWorker, ...)
                row = lost_row(j, exc)
            store.add(row)
            if progress is not None:
                progress.add(row)
            fut.release()
            nxt = next(pending, None)
            if nxt is not None:
                ac.add(submit(nxt))
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
