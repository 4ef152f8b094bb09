"""`gyrocart sim`: run the firmware on the simulated cart (HIL).

    gyrocart sim [SCENARIO] [--duration S] [--pty] [--speed X] [--csv F] [--png F.png]
                 [--vcd F] [--json] [--eeprom F] [--out DIR]

SCENARIO is a name in hil/scenarios (default: balance) or a path to a .toml file.
Without --pty the run is as fast as the machine allows and deterministic; with
--pty USART0 is on a pseudo-terminal (its path is printed), the run is paced to
the wall clock (--speed) and lasts until Ctrl-C / SIGTERM or --duration.
"""

import argparse
import os
import sys

from .. import exits
from ..errors import InputFileError, UsageError
from ..helptext import command
from ..optvalues import positive
from ..outpaths import output_dir, output_file


def register(sub):
    p = command(sub, "sim", "run the firmware on the simulated cart (HIL)",
                "The firmware ELF on simavr against the Python plant, in lockstep. Without "
                "--pty the run is as fast as the machine allows, deterministic, and checked "
                "against the scenario's criteria (exit status 5 if one fails); with --pty "
                "USART0 is on a pseudo-terminal (its path on the first line of stdout) for "
                "the tool, paced to the wall clock at --speed, until Ctrl-C or --duration.",
                ["gyrocart sim balance --png run.png", "gyrocart sim --list",
                 "gyrocart sim --pty --speed 4"])
    p.add_argument("scenario", nargs="?", default="balance",
                   help="scenario name in hil/scenarios or a .toml path (default: balance)")
    p.add_argument("--duration", type=positive, metavar="S",
                   help="S seconds of the cart's own (simulated) time after release (default: the "
                        "scenario's; with --pty until Ctrl-C); at --speed X that is S/X wall seconds")
    p.add_argument("--pty", action="store_true", help="expose USART0 on a pseudo-terminal, paced to the wall clock")
    p.add_argument("--hand", action="store_true",
                   help="with --pty: a second pseudo-terminal (its path on the second line of stdout) "
                   "on which a person's hand holds, tilts and lets go of the cart (gyrocart.hil.hand)")
    p.add_argument("--speed", type=positive, default=1.0, help="with --pty: simulated seconds per wall second (1)")
    p.add_argument("--csv", metavar="F", help="write every control tick as CSV")
    p.add_argument("--png", metavar="F.png", help="plot phi, alpha, command and flywheel speed")
    p.add_argument("--plot", dest="png", help=argparse.SUPPRESS)    # the old name of --png
    p.add_argument("--vcd", metavar="F", help="value change dump of the exchanged signals")
    p.add_argument("--json", action="store_true", default=argparse.SUPPRESS,
                   help="print the summary as JSON")
    p.add_argument("--eeprom", metavar="F", help="EEPROM image kept between runs, written "
                   "through like the chip (default: none, or OUT/eeprom.bin with --pty)")
    p.add_argument("--out", metavar="DIR", help="write DIR/run.csv and DIR/run.png (make sim)")
    p.add_argument("--elf", help="firmware ELF (default: firmware/build/gyrocart.elf)")
    p.add_argument("--seed", type=int, help="override the scenario's noise seed")
    p.add_argument("--list", action="store_true", help="list the scenarios and exit")
    p.add_argument("--no-pin", action="store_true", help="with --pipes: do not pin both processes to one CPU")
    p.add_argument("--pipes", action="store_true",
                   help="run the harness as its own process over pipes (default: in this process, "
                        "hil/build/libgyrocart-hil.so, where it is built; the same run either way)")
    p.set_defaults(func=run_sim)


def _progress_bar(stream):
    width = 30

    def show(frac):
        n = int(frac * width)
        stream.write("\r[%s%s] %3d%%" % ("#" * n, "." * (width - n), int(frac * 100)))
        if frac >= 1.0:
            stream.write("\n")
        stream.flush()
    return show


EEPROM_BYTES = 4096          # the ATmega128's EEPROM: the image file is exactly this


def check_eeprom_path(path):
    """Refuse, before the run, an EEPROM image the harness could not keep: the
    firmware would acknowledge saves that no file receives.  (The harness also
    writes the image at start and after every step that changed it.)  An image that
    exists must be one (InputFileError); where it goes must be writable, as for every
    output (outpaths: OutputFileError)."""
    if os.path.isfile(path):
        size = os.path.getsize(path)
        if size != EEPROM_BYTES:
            raise InputFileError("--eeprom %s: %d bytes; an EEPROM image is exactly %d bytes"
                                 % (path, size, EEPROM_BYTES))
        if not os.access(path, os.R_OK):
            raise InputFileError("--eeprom %s: cannot read it" % path)
    output_file(path, "--eeprom")


def run_sim(args):
    from .harness import repo_root
    from .scenario import list_scenarios, load_scenario, seed_problem
    from .fwparams import default_elf, load_table
    root = repo_root()
    elf = args.elf or default_elf(root)
    if args.list:
        for name in list_scenarios(root):
            s = load_scenario(name, root, elf=elf)
            print("%-16s %s" % (name, s.description))
        return 0
    if args.hand and not args.pty:
        raise UsageError("--hand needs --pty (the hand acts while a person runs the tool)")
    # outputs before the run: a long run must not end in a failed write
    for path, flag in ((args.csv, "--csv"), (args.png, "--png"), (args.vcd, "--vcd")):
        output_file(path, flag)
    # the scenario's firmware parameters are checked against the firmware that runs it
    table = load_table(elf)
    # and its variables' layouts read (the runner watches them): now, before a pty session
    # starts, not while a tool on the line waits for its first reply
    from . import layouts
    layouts.load(elf)
    scn = load_scenario(args.scenario, root, table)
    if args.seed is not None:
        if seed_problem(args.seed):
            raise UsageError("--seed %s" % seed_problem(args.seed))
        scn = scn.with_(seed=args.seed)
    out_dir = args.out
    output_dir(out_dir, "--out")
    eeprom = args.eeprom
    if eeprom is None and args.pty:
        d = out_dir or "sim-output"
        os.makedirs(d, exist_ok=True)
        eeprom = os.path.join(d, "eeprom.bin")
    if eeprom is not None:
        check_eeprom_path(eeprom)

    from .runner import Runner, open_pty
    from . import outputs, results
    pty = None
    keep = None
    hand = None
    if args.pty:
        master, path, keep = open_pty()
        pty = (master, path)
        # the path alone on the first line of stdout (scripts read it), the rest on stderr
        print(path, flush=True)
        if args.hand:
            from .hand import Hand
            h_master, h_path, h_keep = open_pty()
            hand = Hand(h_master)
            print(h_path, flush=True)
            print("gyrocart sim: the hand channel is %s: the cart is held until it says `release`"
                  % h_path, file=sys.stderr, flush=True)
        print("gyrocart sim: USART0 of the simulated firmware on %s (250000 baud, paced at %gx); "
              "the cart is held until the firmware drives the gimbal (ARM it); Ctrl-C ends the run"
              % (path, args.speed), file=sys.stderr, flush=True)
    duration = args.duration if args.duration is not None else (None if args.pty else scn.duration)
    progress = None
    if not args.pty and sys.stderr.isatty() and (duration or 0) >= 2.0:
        progress = _progress_bar(sys.stderr)
    try:
        run = Runner(scn, elf, eeprom=eeprom, pty=pty, speed=args.speed, duration=duration,
                     pin=not args.no_pin, progress=progress, hand=hand,
                     inprocess=False if args.pipes else None).run()
    finally:
        if pty is not None:
            os.close(pty[0])
            os.close(keep)
        if hand is not None:
            os.close(h_master)
            os.close(h_keep)
    cart = scn.make_cart()
    lim = results.phi_limit_rad(scn, table, cart)
    summary = results.summarize(run, lim)
    crit = results.check_criteria(run, summary, lim) if not args.pty else []
    csv_path = args.csv or (os.path.join(out_dir, "run.csv") if out_dir else None)
    png_path = args.png or (os.path.join(out_dir, "run.png") if out_dir else None)
    if csv_path:
        outputs.write_csv(run, csv_path)
    if png_path:
        outputs.write_plot(run, png_path)
    if args.vcd:
        outputs.write_vcd(run, args.vcd)
    if getattr(args, "json", False):
        print(outputs.to_json(summary, crit))
    else:
        print(outputs.format_summary(summary, crit))
        for p in (csv_path, png_path, args.vcd):
            if p:
                print("  wrote %s" % p)
    if run.stopped:
        return 0
    return 0 if all(ok for _, ok, _ in crit) else exits.CHECK_FAILED
