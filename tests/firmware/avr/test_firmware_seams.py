"""The firmware's seams, read from the built objects with `avr-nm -u` (the symbols each
object needs from elsewhere): the logic (firmware/logic) and the drivers (firmware/drv)
call down (hal.h, each other) or through what they are handed (tick_init's step), never
up into the application (app.c's app_* functions), so no link cycle runs through app.o."""

import subprocess

import pytest

from repo_paths import ROOT

OBJ = ROOT / "firmware" / "build" / "obj"

def undefined(obj):
    """The symbols obj references but does not define."""
    out = subprocess.run(["avr-nm", "-u", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line.strip()}


def app_refs(obj):
    return sorted(s for s in undefined(obj) if s.startswith("app_"))


def objects(part):
    """The built objects of firmware/<part>, one per source (all of them, or a failure)."""
    sources = sorted((ROOT / "firmware" / part).glob("*.c"))
    objs = [OBJ / part / (src.stem + ".o") for src in sources]
    missing = [str(o.relative_to(ROOT)) for o in objs if not o.exists()]
    if missing:
        pytest.fail("not built: %s (run the tests through `make test`)" % ", ".join(missing))
    return objs


def test_no_logic_object_references_app(fw_elf):
    bad = {o.name: app_refs(o) for o in objects("logic")}
    bad = {name: refs for name, refs in bad.items() if refs}
    assert not bad, "firmware/logic calls up into app.c: %s" % bad


def test_no_driver_object_references_app(fw_elf):
    bad = {o.name: app_refs(o) for o in objects("drv")}
    bad = {name: refs for name, refs in bad.items() if refs}
    assert not bad, "firmware/drv calls up into app.c: %s" % bad


def test_the_check_sees_app_references(fw_elf):
    """The check can fail: main.o, which wires the application, references app_* (and the
    step it hands to tick_init is one of them)."""
    refs = app_refs(OBJ / "main.o")
    assert {"app_init", "app_poll", "app_tick"} <= set(refs), refs
