"""The repository stands on its own: a user who clones it has none of the build
machine's directories and no material next to the clone, and no issue tracker to look
numbers up in.  Every tracked text file is checked (generated documents included:
a report must name paths relative to the repository)."""

import pathlib
import re
import subprocess

import pytest

from repo_paths import ROOT

# Absolute paths of a build machine: its work and temporary directories, a user's
# home, root's home; and material beside the clone.  This file is the one exception
# (its examples below must match).
MACHINE_PATH = re.compile(r"(?<![\w.$-])/(?:work|tmp|var/tmp|root|home/[\w.-]+|Users/[\w.-]+)/"
                          r"|\.\./shared\b")
# "issue 7", "Issue 7.3", "(issue 10)", "issue #4": a tracker number means nothing to a reader.
TRACKER_REF = re.compile(r"\bissues? ?#?\d", re.IGNORECASE)


SELF = pathlib.Path(__file__).resolve().relative_to(ROOT).as_posix()


def tracked_text_files():
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        pytest.fail("cannot list the tracked files with git: %s" % exc)
    for name in out.decode().split("\0"):
        path = ROOT / name
        if not name or name == SELF or not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data:                     # binary (corpus inputs, images)
            continue
        yield name, data.decode("utf-8", errors="replace")


def offending_lines(pattern):
    hits = []
    for name, text in tracked_text_files():
        for n, line in enumerate(text.splitlines(), 1):
            m = pattern.search(line)
            if m:
                hits.append("%s:%d: %r" % (name, n, m.group(0)))
    return hits


def test_no_build_machine_path_in_tracked_files():
    hits = offending_lines(MACHINE_PATH)
    assert not hits, "paths of a build machine, or of material beside the clone:\n" + "\n".join(hits)


def test_no_issue_tracker_numbers_in_tracked_files():
    hits = offending_lines(TRACKER_REF)
    assert not hits, "tracker references (name the concern instead):\n" + "\n".join(hits)


@pytest.mark.parametrize("line", [
    "see /work/shared/paper/x.md", "`gyrocart: /tmp/toolinput-x/nope.toml`",
    "in /home/alice/gyrocart", "cd /root/gyrocart", "the errata in `../shared/paper/`",
    "/var/tmp/gyrocart-fresh.abc/root"])
def test_machine_path_pattern_catches(line):
    assert MACHINE_PATH.search(line)


@pytest.mark.parametrize("line", [
    "firmware/build/gyrocart.elf", "$TMP/nope.toml", "HOME=/root TERM=dumb", "/dev/ttyUSB0",
    "$root/srv/gyrocart", "hil/build/x"])
def test_machine_path_pattern_spares(line):
    assert not MACHINE_PATH.search(line)
