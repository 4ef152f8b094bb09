"""Which subpackage may import which: the HIL (simulation) does not import the tuner's
commands (gyrocart.tool); the tool and the HIL share the lower layers (protocol, device,
model) instead."""

import ast
import pathlib

import gyrocart

PKG = pathlib.Path(gyrocart.__file__).parent


def imported(path):
    """Absolute module names a file imports (relative imports resolved)."""
    here = ["gyrocart"] + list(path.relative_to(PKG).with_suffix("").parts)[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = here[:len(here) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            out.add(mod)
            out.update("%s.%s" % (mod, a.name) for a in node.names)
    return out


def test_imported_resolves_relative_imports():
    f = PKG / "hil" / "gains.py"
    got = imported(f)
    assert "gyrocart.device.units" in got and "gyrocart.hil.board" in got


def test_hil_does_not_import_the_tool():
    bad = {str(f.relative_to(PKG)): sorted(m for m in imported(f) if m.startswith("gyrocart.tool"))
           for f in sorted((PKG / "hil").glob("*.py"))}
    assert not {k: v for k, v in bad.items() if v}
