"""The package's docstring names every subpackage it has."""

import pathlib

import gyrocart


def test_every_subpackage_is_listed():
    here = pathlib.Path(gyrocart.__file__).parent
    subs = sorted(p.name for p in here.iterdir() if (p / "__init__.py").is_file())
    assert len(subs) >= 5
    missing = [s for s in subs if "gyrocart.%s " % s not in gyrocart.__doc__]
    assert not missing, "gyrocart/__init__.py does not list %s" % missing
