"""Paths of the repository and its build outputs, for every test module.

(Imported by name from the tests; not a conftest, because several conftest.py
files share that module name and shadow each other.)
"""

import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent
FW_ELF = ROOT / "firmware" / "build" / "gyrocart.elf"
HOST_BUILD = ROOT / "build" / "host"
