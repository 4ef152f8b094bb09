"""platformio.ini builds the same firmware as the Makefile.

PlatformIO cannot build here (its registry is unreachable), so this test
compares the two descriptions: MCU, clock, source list, flags and defines,
programmer and fuses.
"""

import configparser
import fnmatch
import re
import subprocess

from repo_paths import ROOT


def make_vars():
    out = subprocess.run(["make", "-s", "--no-print-directory", "fw-vars"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    return dict(line.split("=", 1) for line in out.splitlines() if "=" in line)


def pio_env():
    cp = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cp.read(ROOT / "platformio.ini")
    return cp["platformio"], cp["env:robostix"]


def words(value):
    return value.split()


def expand_src_filter(src_dir, filt):
    """Apply PlatformIO's +<glob>/-<glob> filter to the files under src_dir."""
    files = sorted(str(p.relative_to(src_dir)) for p in src_dir.rglob("*.c"))
    chosen = []
    for sign, pattern in re.findall(r"([+-])<([^>]*)>", filt):
        matched = [f for f in files if fnmatch.fnmatchcase(f, pattern)]
        if sign == "+":
            chosen += [f for f in matched if f not in chosen]
        else:
            chosen = [f for f in chosen if f not in matched]
    return sorted(chosen)


def test_mcu_and_clock():
    mv = make_vars()
    _, env = pio_env()
    assert env["board_build.mcu"] == mv["MCU"] == "atmega128"
    assert env["board_build.f_cpu"] == mv["F_CPU"] == "16000000UL"


def test_same_sources():
    mv = make_vars()
    top, env = pio_env()
    src_dir = ROOT / top["src_dir"]
    make_srcs = sorted(str((ROOT / s).relative_to(src_dir)) for s in words(mv["FW_SRCS"]))
    assert make_srcs, "the Makefile lists no firmware sources"
    assert expand_src_filter(src_dir, env["build_src_filter"]) == make_srcs


def test_same_flags_and_defines():
    mv = make_vars()
    _, env = pio_env()
    pio_flags = words(env["build_flags"])
    for flag in words(mv["FW_CFLAGS"]) + words(mv["FW_LDFLAGS"]):
        if flag.startswith("-DF_CPU="):
            continue  # PlatformIO defines F_CPU from board_build.f_cpu
        assert flag in pio_flags, "Makefile flag %s missing from platformio.ini" % flag
    # and nothing in platformio.ini that the Makefile does not use (include paths aside)
    extra = [f for f in pio_flags if not f.startswith("-I")
             and f not in words(mv["FW_CFLAGS"]) + words(mv["FW_LDFLAGS"])]
    assert extra == []
    defines = [f for f in words(mv["FW_CFLAGS"]) if f.startswith("-D")]
    assert defines == ["-DF_CPU=" + mv["F_CPU"]], "new defines must be mirrored in platformio.ini"
    for flag in ("-Werror", "-Wall", "-Wextra"):
        assert flag in pio_flags
    # PlatformIO's own defaults that would change the build are removed
    assert "-std=gnu11" in words(env["build_unflags"]) and "-flto" in words(env["build_unflags"])


def test_same_programmer_and_fuses():
    _, env = pio_env()
    mk = (ROOT / "Makefile").read_text()
    fuses = dict(re.findall(r"^(LFUSE|HFUSE|EFUSE)\s*:=\s*(0x[0-9A-Fa-f]+)", (ROOT / "firmware" / "fuses.mk").read_text(), re.M))
    assert re.search(r"^PROGRAMMER\s*\?=\s*%s$" % env["upload_protocol"], mk, re.M)
    assert re.search(r"^PORT\s*\?=\s*%s$" % env["upload_port"], mk, re.M)
    for name in ("lfuse", "hfuse", "efuse"):
        assert int(env["board_fuses." + name], 16) == int(fuses[name.upper()], 16)
