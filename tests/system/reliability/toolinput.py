"""Bad input to the host tool - missing, malformed or inconsistent cart and
scenario files, unknown parameters, out-of-range values, malformed assignments and
backups, wrong ports - through the real command line (gyrocart.cli.main, in this
process).  Each case must give its documented non-zero exit status (docs/usage.md) and
exactly one line `gyrocart: ...` on stderr, no traceback.  The device cases talk to the
real firmware on the simulated cart (`gyrocart sim --pty`), and after all of them every
parameter must still hold the value it had before (nothing half-applied)."""

import contextlib
import io
import os
import pty
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field

from reliability import paths

from gyrocart import cli

CART = os.path.join(paths.ROOT, "host", "gyrocart", "data", "scaled-cart.toml")
BALANCE = os.path.join(paths.SCENARIOS, "balance.toml")
# Known gap (gyrocart.model.cart, not fixed here): inertias no rigid body can have are
# accepted, and the model runs on them.
INCONSISTENT = "cart: impossible inertias (I_B11 > I_B22 + I_B33)"


@dataclass
class Case:
    group: str
    what: str
    argv: list
    status: int
    status_got: int = None
    stderr: str = ""
    ok: bool = False
    why: str = ""


@dataclass
class ToolResult:
    cases: list = field(default_factory=list)
    params_unchanged: bool = None
    params_detail: str = ""
    tmpdir: str = ""                   # where the case files were (the report hides it)
    pty: str = ""                      # the silent port's device name

    @property
    def ok(self):
        return all(c.ok for c in self.cases) and self.params_unchanged is not False


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = cli.main([str(a) for a in argv])
        except SystemExit as exc:          # argparse usage errors
            status = exc.code if isinstance(exc.code, int) else 1
    return status, out.getvalue(), err.getvalue()


def _judge(c):
    c.status_got, _, c.stderr = _run(c.argv)
    lines = [ln for ln in c.stderr.splitlines() if ln.strip()]
    if "Traceback" in c.stderr:
        c.why = "traceback"
    elif c.status_got != c.status:
        c.why = "exit %s, want %s" % (c.status_got, c.status)
    elif c.status == 2 and lines and lines[-1].startswith("gyrocart") and ": error: " in lines[-1]:
        c.ok = True                        # argparse: usage lines, then one error line
                                           # ("gyrocart model analyze: error: ..." for a subcommand)
    elif len(lines) != 1 or not lines[0].startswith("gyrocart: "):
        c.why = "stderr is not one 'gyrocart: ' line: %r" % c.stderr[:200]
    else:
        c.ok = True
    return c


def _edit(src, dst, replace=None, append=""):
    text = open(src).read()
    for a, b in (replace or {}).items():
        if a not in text:
            raise AssertionError("%s not in %s" % (a, src))
        text = text.replace(a, b, 1)
    with open(dst, "w") as f:
        f.write(text + append)
    return dst


def file_cases(d):
    j = lambda n: os.path.join(d, n)  # noqa: E731
    with open(j("garbage.toml"), "w") as f:
        f.write("this is = = not toml [\n")
    cart_bad = {
        "missing cart file": j("nope.toml"),
        "cart file not TOML": j("garbage.toml"),
        "cart: unknown key": _edit(CART, j("c1.toml"), append="\nwheel_colour = 3\n"),
        "cart: wrong type": _edit(CART, j("c2.toml"), {"m_B = 3.75": 'm_B = "heavy"'}),
        "cart: negative mass": _edit(CART, j("c3.toml"), {"m_B = 3.75": "m_B = -3.75"}),
        "cart: missing key": _edit(CART, j("c4.toml"), {"m_B = 3.75": ""}),
        "cart: bad configuration": _edit(CART, j("c5.toml"), {'configuration = "single"': 'configuration = "triple"'}),
        # principal moments of a real body obey I11 <= I22 + I33 (0.2 > 0.045 + 0.048)
        INCONSISTENT: _edit(CART, j("c6.toml"), {"I_B11 = 0.012 ": "I_B11 = 0.2 "}),
        # values no cart has: the model would overflow or answer nonsense
        "cart: a mass beyond any cart (1e308 kg)": _edit(CART, j("c7.toml"), {"m_B = 3.75 ": "m_B = 1e308 "}),
        "cart: a flywheel at rest (Omega_rpm = 0)": _edit(CART, j("c8.toml"), {"Omega_rpm = 5000.0 ": "Omega_rpm = 0.0 "}),
        "cart: an incline past vertical (3 rad)": _edit(CART, j("c9.toml"), {"gamma = 0.0 ": "gamma = 3.0 "}),
    }
    gains = ["--K-alpha", "-0.1434", "--C-alpha", "0.0558", "--K-phi", "3.176"]
    cases = [Case("cart file", w, ["model", "analyze", "--cart", p] + gains, 3) for w, p in cart_bad.items()]
    scn_bad = {
        "missing scenario file": j("nope-scn.toml"),
        "scenario not TOML": j("garbage.toml"),
        "scenario: unknown key": _edit(BALANCE, j("s1.toml"), append="\nspeedup = 3\n"),
        "scenario: unknown fault kind": _edit(BALANCE, j("s2.toml"), append='\n[[fault]]\nt = 1.0\nkind = "gremlins"\n'),
        "scenario: unknown firmware parameter": _edit(BALANCE, j("s3.toml"), {"wheel_ki = 800 }": "wheel_ki = 800, k_magic = 1 }"}),
        "scenario: parameter out of range": _edit(BALANCE, j("s4.toml"), {"wheel_duty = 799": "wheel_duty = 800"}),
        "scenario: hold too short for the spin request": _edit(BALANCE, j("s5.toml"), {"hold_s = 1.0": "hold_s = 0.1"}),
        "scenario: negative duration": _edit(BALANCE, j("s6.toml"), {"duration = 10.0": "duration = -1.0"}),
        "scenario: missing cart file": _edit(BALANCE, j("s7.toml"), {'seed = 1': 'seed = 1\ncart = "no-such-cart.toml"'}),
        "scenario: a negative seed": _edit(BALANCE, j("s8.toml"), {"seed = 1": "seed = -1"}),
        "scenario: phi beyond the ground (1000 deg)": _edit(BALANCE, j("s9.toml"), {"phi_deg = 2.0": "phi_deg = 1000.0"}),
        "scenario: fault counts not whole": _edit(BALANCE, j("s10.toml"), append='\n[[fault]]\nt = 1.0\nkind = "tilt_encoder_jump"\ncounts = 2.5\n'),
    }
    cases += [Case("scenario file", w, ["sim", p, "--duration", "0.1"], 3) for w, p in scn_bad.items()]
    with open(j("inf-backup.toml"), "w") as f:
        f.write('[firmware]\nfw_version = "v1"\n[params]\nk_alpha = inf\n')
    cases += [
        Case("usage", "sim --seed -1", ["sim", "--seed", "-1", "--duration", "0.1"], 2),
        Case("usage", "a gain beyond any cart (1e300)", ["model", "analyze", "--K-alpha", "-1e300",
                                                    "--C-alpha", "0.05", "--K-phi", "3"], 2),
        Case("output", "model figures --out under /dev/null", ["model", "figures", "--out", "/dev/null/x"], 6),
        Case("output", "model figures --out naming a file", ["model", "figures", "--out", j("garbage.toml")], 6),
        Case("output", "sim --csv in no directory", ["sim", "--csv", "/nonexistent/x.csv", "--duration", "0.1"], 6),
        Case("output", "sim --png in no directory", ["sim", "--png", "/nonexistent/x.png", "--duration", "0.1"], 6),
        # before the port: a port that does not exist is not reached
        Case("backup", "restore a value that is not finite", ["--port", j("ttyNOPE"), "restore", j("inf-backup.toml")], 3),
        Case("backup", "restore an endless file (/dev/zero)", ["--port", j("ttyNOPE"), "restore", "/dev/zero"], 3),
    ]
    return cases


def port_cases(d):
    plain = os.path.join(d, "plain-file")
    with open(plain, "w") as f:
        f.write("not a tty")
    master, slave = pty.openpty()
    silent = os.ttyname(slave)
    cases = [
        Case("port", "no such port", ["--port", os.path.join(d, "ttyNOPE"), "info"], 10),
        Case("port", "a plain file as the port", ["--port", plain, "info"], 10),
        Case("port", "a silent port (nothing behind it)", ["--port", silent, "info", "--timeout", "0.2"], 13),
        Case("usage", "no port given", ["info"], 2),
    ]
    return cases, (master, slave)


def device_cases(port):
    p = ["--port", port]
    return [
        Case("parameters", "get an unknown parameter", p + ["get", "k_magic"], 18),
        Case("parameters", "set an unknown parameter (with a valid one)", p + ["set", "m2=10", "k_magic=1"], 18),
        Case("parameters", "set out of range", p + ["set", "wheel_duty=1000"], 18),
        Case("parameters", "set out of range (with a valid one)", p + ["set", "m2=10", "tilt_trim=100000"], 18),
        Case("parameters", "set a non-number", p + ["set", "m2=ten"], 18),
        Case("parameters", "set without '='", p + ["set", "m2"], 18),
        Case("backup", "restore a missing backup", p + ["restore", "/nonexistent/backup.txt"], 3),
        Case("backup", "restore a malformed backup", p + ["restore", os.path.join(paths.ROOT, "README.md")], 3),
    ]


def _start_sim(d):
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "sim", "--pty", "--speed", "1",
                             "--eeprom", os.path.join(d, "ee.bin"), "--out", d],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            start_new_session=True)
    port = proc.stdout.readline().strip()
    if not port:
        proc.kill()
        raise RuntimeError("gyrocart sim --pty did not start")
    time.sleep(0.3)                    # the firmware's start-up
    return proc, port


def _all_params(port):
    status, out, err = _run(["--port", port, "--json", "params"])
    if status != 0:
        raise RuntimeError("params failed (%s): %s" % (status, err))
    return out


def run():
    res = ToolResult()
    with tempfile.TemporaryDirectory(prefix="toolinput-") as d:
        res.tmpdir = d
        for c in file_cases(d):
            res.cases.append(_judge(c))
        pc, fds = port_cases(d)
        res.pty = os.ttyname(fds[1])
        try:
            for c in pc:
                res.cases.append(_judge(c))
        finally:
            for fd in fds:
                os.close(fd)
        proc, port = _start_sim(d)
        try:
            before = _all_params(port)
            for c in device_cases(port):
                res.cases.append(_judge(c))
            after = _all_params(port)
            res.params_unchanged = before == after
            res.params_detail = "identical `params --json` before and after" if before == after \
                else "changed:\n%s\n%s" % (before, after)
        finally:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=30)
    return res
