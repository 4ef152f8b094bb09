"""The test suite (tests/README.md describes its layout).

This file makes tests/ a package so that pytest does not put tests/ itself on sys.path
(it does so for a conftest.py in a directory without __init__.py): there,
tests/gyrocart/ would be found as a namespace package `gyrocart` and hide the real one.
The helpers every directory imports are in tests/support, which pytest.ini puts on
sys.path.
"""
