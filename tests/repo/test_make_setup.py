"""The Makefile works on a machine that has nothing installed yet.

- Reading the makefiles asks no tool anything: on a fresh machine the tools `make deps`
  installs are not there when make starts, and a `:= $(shell pkg-config ...)` would
  silently give empty flags (the build then fails once, and works the second time).
- `make firmware` / `make flash` need only the AVR toolchain: no .venv, no pip.
- `make clean` removes every build output.
(`make fresh-check` runs the whole set-up on a pristine Debian; this is the cheap part.)
"""

import os
import subprocess

from repo_paths import ROOT

# Everything `make deps` installs or a recipe might ask, as shims that log their call.
TOOLS = ["pkg-config", "avr-gcc", "avr-objcopy", "avr-size", "gcc", "cc", "clang", "python3",
         "git", "dpkg-query", "apt-get", "sudo", "simavr", "avrdude", "ar"]


def shimmed_make(tmp_path, *args):
    shims = tmp_path / "bin"
    shims.mkdir()
    log = tmp_path / "calls.log"
    for tool in TOOLS:
        p = shims / tool
        p.write_text('#!/bin/sh\necho "%s $*" >> "%s"\nexit 1\n' % (tool, log))
        p.chmod(0o755)
    env = dict(os.environ, PATH="%s:%s" % (shims, os.environ["PATH"]))
    env.pop("MAKEFLAGS", None)
    r = subprocess.run(["make", "--no-print-directory"] + list(args), cwd=ROOT, env=env,
                       capture_output=True, text=True)
    return r, (log.read_text() if log.exists() else "")


def test_reading_the_makefiles_runs_no_tool(tmp_path):
    """`make help` and `make fw-vars` only read the makefiles and print: any tool called
    on the way was called while parsing."""
    for target in ("help", "fw-vars"):
        (tmp_path / target).mkdir()
        r, calls = shimmed_make(tmp_path / target, "-s", target)
        assert r.returncode == 0, r.stderr
        assert calls == "", "make %s ran tools while reading the makefiles:\n%s" % (target, calls)


def test_firmware_and_flash_need_no_python_environment(tmp_path):
    for target in ("firmware", "flash"):
        r = subprocess.run(["make", "-n", "-B", "--no-print-directory", target], cwd=ROOT,
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        bad = [l for l in r.stdout.splitlines() if ".venv" in l or "pip" in l or "apt-host" in l]
        assert not bad, "make %s would set up the host side:\n%s" % (target, "\n".join(bad))
        assert "tools/apt-fw.txt" in r.stdout and "avr-gcc" in r.stdout


def test_clean_removes_every_build_output():
    out = subprocess.run(["make", "-n", "--no-print-directory", "clean"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    removed = set(out.split())
    for d in ("firmware/build", "build", "hil/build", "bench/build"):
        assert d in removed, "make clean leaves %s" % d
