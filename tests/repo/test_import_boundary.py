"""Nothing outside tests/ depends on the tests: no module of the package, the harness,
the benchmark or the tools imports a module that lives under tests/, or puts a directory
under tests/ on sys.path (a module that changes sys.path names no path under tests/).
The tests use the code; a tool that needs a test helper lives in tests/ itself.  Checked
on the source, by parsing each tracked Python file."""

import ast
import pathlib
import subprocess

import pytest

from repo_paths import ROOT


def tracked_python(root=ROOT):
    out = subprocess.run(["git", "-C", str(root), "ls-files", "-z", "*.py"], capture_output=True,
                         check=True).stdout
    return sorted(pathlib.PurePosixPath(p) for p in out.decode().split("\0") if p)


def names_of_test_modules(files):
    """The top-level names a module under tests/ is imported by: its file's name (pytest and
    the tests import each by it), and for a package directory its name; and `tests`."""
    names = {"tests"}
    for p in files:
        if p.parts[0] == "tests":
            names.add(p.parent.name if p.name == "__init__.py" else p.stem)
    return names


def _mentions_tests_dir(node):
    """Whether an expression names a path with a `tests` component: "tests", "../tests/x"."""
    for sub in ast.walk(node):
        if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
            if "tests" in sub.value.replace("\\", "/").split("/"):
                return True
    return False


def _is_sys_path(node):
    while isinstance(node, ast.Subscript):
        node = node.value
    return (isinstance(node, ast.Attribute) and node.attr == "path"
            and isinstance(node.value, ast.Name) and node.value.id == "sys")


def _path_strings_naming_tests(tree):
    """The string constants of TREE, docstrings left out, that name a path under tests/."""
    docs = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)}
    return [n for n in ast.walk(tree) if isinstance(n, ast.Constant) and id(n) not in docs
            and _mentions_tests_dir(n)]


def violations(source, forbidden, name="<source>"):
    """Lines of SOURCE that import a module of the tests or put tests/... on sys.path."""
    found = []
    tree = ast.parse(source, name)
    changes_path = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            mods = [node.module]
        else:
            mods = []
        for m in mods:
            if m.split(".")[0] in forbidden:
                found.append("%s:%d: imports %s (a module of the tests)" % (name, node.lineno, m))
        # sys.path.insert/append/extend(...), sys.path[:0] = ..., sys.path = ...,
        # site.addsitedir(...), importlib.import_module("tests...")
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            f = node.func
            if f.attr in ("insert", "append", "extend") and _is_sys_path(f.value) or f.attr == "addsitedir":
                changes_path.append(node)
            if f.attr == "import_module" and node.args and isinstance(node.args[0], ast.Constant) \
                    and str(node.args[0].value).split(".")[0] in forbidden:
                found.append("%s:%d: imports %s (a module of the tests)" % (name, node.lineno, node.args[0].value))
        if isinstance(node, (ast.Assign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(_is_sys_path(t) for t in targets):
                changes_path.append(node)
    # a module that changes sys.path must not name a directory of tests/ anywhere (the path
    # may reach sys.path through a variable or a loop)
    if changes_path:
        for s in _path_strings_naming_tests(tree):
            found.append("%s:%d: puts a directory of tests/ on sys.path (%r, sys.path changed at line %d)"
                         % (name, s.lineno, s.value, changes_path[0].lineno))
    return found


@pytest.fixture(scope="module")
def files():
    return tracked_python()


def test_no_module_outside_tests_depends_on_the_tests(files):
    forbidden = names_of_test_modules(files)
    outside = [p for p in files if p.parts[0] != "tests"]
    assert len(outside) > 50, "found too few modules outside tests/: %s" % outside
    found = []
    for p in outside:
        found += violations((ROOT / p).read_text(), forbidden, str(p))
    assert not found, "\n".join(found)


@pytest.mark.parametrize("source", [
    "import link\n",
    "from fwstate import TICK\n",
    "from tests.support import repo_paths\n",
    "import os, sys\nsys.path.insert(0, os.path.join(ROOT, 'tests', 'harness'))\n",
    "import sys\nsys.path[:0] = [HERE + '/../tests/harness']\n",
    "import sys\nsys.path.append('tests')\n",
    "import os, sys\nfor p in (os.path.join(ROOT, 'hil'), os.path.join(ROOT, 'tests', 'harness')):\n"
    "    sys.path.insert(0, p)\n",
    "import importlib\nimportlib.import_module('repo_paths')\n",
])
def test_the_check_sees_each_kind_of_dependency(files, source):
    assert violations(source, names_of_test_modules(files))


def test_the_check_leaves_ordinary_imports_alone(files):
    ok = ('"""Used by tests/harness/link.py."""\nimport os, sys\nfrom gyrocart.hil import harness\n'
          "from . import build\nsys.path.insert(0, os.path.join(ROOT, 'hil'))\nprint('the tests')\n")
    assert violations(ok, names_of_test_modules(files)) == []
