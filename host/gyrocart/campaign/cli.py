"""`gyrocart campaign`: a robustness campaign, many runs over the cart's uncertainty.

    gyrocart campaign FILE [--workers N] [--scheduler ADDRESS] [--model-only] [--resume]
                      [--out DIR] [--only N] [--elf F]

The robust design over a campaign's distribution is `gyrocart model design --robust FILE`
(robust_design() here: the same cluster, the same runs).

Outputs in DIR (default campaign-output/NAME): results.csv (a row per run, written as
it finishes), campaign.json, summary.txt and summary.json, success_vs_params.png,
failures_plane.png, and replay/run-N/ (scenario.toml, cart.toml) for every failed run,
which `gyrocart sim` replays alone.
"""

import json
import os
import shlex
import sys

from .. import exits
from ..errors import UsageError
from ..helptext import command
from ..outpaths import output_dir

REPLAY_DIR = "replay"
SHOW_REPLAYS = 10


def _count(s):
    try:
        v = int(s)
    except ValueError:
        raise UsageError("%r is not a whole number" % s) from None
    return v


def _workers(s):
    import argparse
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError("%r is not a whole number" % s) from None
    if v < 1:
        raise argparse.ArgumentTypeError("at least 1 worker, got %d" % v)
    return v


def register(sub):
    p = command(sub, "campaign", "a robustness campaign: many HIL or model runs over the cart's uncertainty",
                "Samples the cart's parameters, sensor offsets, friction, supply, pushes and initial state "
                "from the distributions of a campaign file (docs/campaign.md), runs the unmodified firmware "
                "on each sample (HIL; --model-only: the nonlinear plant with the firmware's fixed-point law) "
                "on a Dask cluster, and writes the table of every run, the success rate with its confidence "
                "interval, the distributions, the worst cases, a sensitivity ranking and the plots. "
                "Each run is deterministic from its recorded seed; the summary prints the `gyrocart sim` "
                "command that replays each failed run.",
                ["gyrocart campaign friction.toml --workers 2",
                 "gyrocart campaign friction.toml --model-only --out screen",
                 "gyrocart campaign friction.toml --resume",
                 "gyrocart campaign friction.toml --scheduler tcp://10.0.0.5:8786"])
    p.add_argument("file", help="the campaign file (TOML)")
    p.add_argument("--workers", type=_workers, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask cluster's scheduler (tcp://HOST:PORT) instead of a local one")
    p.add_argument("--model-only", action="store_true",
                   help="the nonlinear plant with the firmware's fixed-point law instead of the HIL (fast screening)")
    p.add_argument("--resume", action="store_true",
                   help="continue the campaign in --out: its finished runs are kept, not run again")
    p.add_argument("--out", metavar="DIR", help="output directory (default: campaign-output/NAME)")
    p.add_argument("--only", metavar="N", help="run only run N, here, and print its outcome (a replay)")
    p.add_argument("--elf", help="firmware ELF (default: firmware/build/gyrocart.elf)")
    p.set_defaults(func=run_campaign_cmd)


def replay_command(out_dir, index):
    return "gyrocart sim %s" % shlex.quote(os.path.join(out_dir, REPLAY_DIR, "run-%d" % index,
                                                        "scenario.toml"))


def write_replays(camp, out_dir, rows):
    """replay/run-N/ of every failed run; [(index, command)]."""
    from .samples import sample_docs, write_sample
    from .sampling import draw
    out = []
    for r in rows:
        if r["outcome"] != "fail":
            continue
        i, seed = int(r["index"]), int(r["seed"])
        values = draw(camp.params, seed)
        d = os.path.join(out_dir, REPLAY_DIR, "run-%d" % i)
        write_sample(d, *sample_docs(camp, values, seed, i), values=values)
        out.append((i, replay_command(out_dir, i)))
    return out


def _report(camp, out_dir, mode, rows, stream):
    from . import plots, stats
    names = [p.name for p in camp.varied]
    s = stats.summarize(rows, names)
    s.update(campaign=camp.name, mode=mode, file=camp.path)
    replays = write_replays(camp, out_dir, rows)
    title = "campaign %s (%s, %s): %d runs" % (camp.name, os.path.basename(camp.path),
                                               "model only" if mode == "model" else "HIL", len(rows))
    text = stats.format_summary(s, title)
    lines = [text]
    if replays:
        lines.append("  replay a failed run alone (%d in %s/):" % (len(replays), os.path.join(out_dir, REPLAY_DIR)))
        for i, cmd in replays[:SHOW_REPLAYS]:
            lines.append("    run %d: %s%s" % (i, cmd, "  (on the HIL)" if mode == "model" else ""))
        if len(replays) > SHOW_REPLAYS:
            lines.append("    ... and %d more, listed in %s" % (len(replays) - SHOW_REPLAYS,
                                                               os.path.join(out_dir, "replays.txt")))
        if mode == "model":
            lines.append("    (the model run alone: gyrocart campaign %s --model-only --only N)"
                         % shlex.quote(camp.path))
    s["replays"] = [dict(index=i, command=c) for i, c in replays]
    if names and any(r["outcome"] in ("pass", "fail") for r in rows):
        p1 = os.path.join(out_dir, "success_vs_params.png")
        plots.success_vs_params(rows, names, p1)
        figs = [p1]
        ranked = [d["param"] for d in (s["sensitivity"] or [])] or names
        if len(ranked) >= 2:
            p2 = os.path.join(out_dir, "failures_plane.png")
            plots.failures_plane(rows, ranked[0], ranked[1], p2)
            figs.append(p2)
        lines.append("  wrote " + ", ".join(figs))
    text = "\n".join(lines)
    with open(os.path.join(out_dir, "summary.txt"), "w") as f:
        f.write(text + "\n")
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(s, f, indent=1, default=str)
    with open(os.path.join(out_dir, "replays.txt"), "w") as f:
        f.writelines("%d %s\n" % rc for rc in replays)
    print(text, file=stream)
    return s


def _load(path, elf_arg, workers, scheduler):
    """(campaign, root, elf, table), the command line's checks first."""
    from ..hil.fwparams import default_elf, load_table
    from ..hil.harness import repo_root
    from .spec import load_campaign
    root = repo_root()
    elf = os.path.abspath(elf_arg or default_elf(root))
    if not os.path.isfile(elf):
        raise UsageError("%s: no firmware ELF (build it with `make firmware`)" % elf)
    if scheduler and workers:
        raise UsageError("--workers is for the local cluster: not with --scheduler")
    table = load_table(elf)
    return load_campaign(path, root, table), root, elf, table


def run_campaign_cmd(args):
    camp, root, elf, table = _load(args.file, args.elf, args.workers, args.scheduler)
    mode = "model" if args.model_only else "hil"
    if args.only is not None:
        return _only(camp, mode, _count(args.only), root, elf)
    from .runs import RESULT_COLUMNS
    from .store import Store
    from . import cluster
    out_dir = args.out or os.path.join("campaign-output", camp.name)
    output_dir(out_dir, "--out")
    columns = ["index", "seed"] + [p.name for p in camp.params] + list(RESULT_COLUMNS)
    meta = dict(hash=camp.text_hash, mode=mode, columns=columns, file=os.path.abspath(camp.path),
                runs=camp.runs, seed=camp.seed)
    # the table's checks, then the cluster: a scheduler that cannot be reached leaves no table
    from .store import check
    check(out_dir, meta, args.resume)
    client, lc = cluster.open_client(args.workers, args.scheduler)
    try:
        store = Store(out_dir, columns, meta, args.resume)
        try:
            if store.done:
                print("campaign: %d of %d runs already done in %s" % (len(store.done), camp.runs, store.path),
                      file=sys.stderr)
            prog = cluster.Progress(camp.runs, len(store.done))
            cluster.run_campaign(camp, mode, store, root, elf, progress=prog, client=client)
        finally:
            store.close()
    finally:
        client.close()
        if lc is not None:
            lc.close()
    rows = [store.done[i] for i in sorted(store.done)]
    _report(camp, out_dir, mode, rows, sys.stdout)
    print("  wrote %s" % store.path)
    return exits.OK


def robust_design(path, runs=None, workers=None, scheduler=None, out=None, elf=None, stream=None):
    """`gyrocart model design --robust FILE`: the gains and dither that maximize the
    campaign's success rate (robust.py), model-only runs on the campaign's cluster; writes
    DIR/robust.txt and DIR/robust-campaign.toml (the campaign with the answer, to check it
    on the HIL).  Returns dict(text, result, gains, compensation, campaign_file, cart_path)."""
    from ..model.cart import parse_cart
    from . import cluster, robust, tomlwrite
    camp, root, elf, table = _load(path, elf, workers, scheduler)
    out_dir = out or os.path.join("campaign-output", camp.name)
    output_dir(out_dir, "--out")
    n = runs or camp.runs
    cart = parse_cart(camp.cart_doc, camp.cart_path)
    robust.candidates(camp, cart, table)     # a campaign without SI gains: refused before the cluster starts
    client, lc = cluster.open_client(workers, scheduler)
    try:
        res = robust.design(camp, cart, table, n, robust.cluster_mapper(client), root, elf)
    finally:
        client.close()
        if lc is not None:
            lc.close()
    text = robust.format_result(res, n)
    _, gains, comp, _ = res["candidates"][res["best"]]
    cpath = os.path.join(out_dir, "robust-campaign.toml")
    with open(cpath, "w") as f:
        f.write(tomlwrite.dumps(robust.robust_campaign_doc(camp, gains, comp),
                                "%s with the robust design of `gyrocart model design --robust`" % camp.path))
    text += "\n  check it on the HIL: gyrocart campaign %s\n  wrote %s" % (shlex.quote(cpath), cpath)
    with open(os.path.join(out_dir, "robust.txt"), "w") as f:
        f.write(text + "\n")
    return dict(text=text, result=res, gains=gains, compensation=comp, campaign_file=cpath,
                cart_path=camp.cart_path)


def _only(camp, mode, index, root, elf):
    from .cluster import job
    from .runs import execute
    if not 0 <= index < camp.runs:
        raise UsageError("--only %d: the campaign's runs are 0 .. %d" % (index, camp.runs - 1))
    row = execute(job(camp, mode, index, root, elf))
    for k, v in row.items():
        print("%-28s %s" % (k, v))
    return exits.OK if row["outcome"] == "pass" else exits.CHECK_FAILED
