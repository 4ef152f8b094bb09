"""The host's names of states, fault flags and reasons are those of
firmware/logic/supervisor.h (the wire carries numbers only)."""

import os
import re

from gyrocart.device import names

from repo_paths import ROOT
HEADER = open(os.path.join(ROOT, "firmware", "logic", "supervisor.h")).read()


def _enum(body_of):
    body = re.search(r"enum %s \{(.*?)\}" % body_of, HEADER, re.S).group(1)
    return {int(v): n for n, v in re.findall(r"SUP_(?:R_)?(\w+)\s*=\s*(\d+)", body)}


def test_states_match_the_firmware():
    fw = {k: v for k, v in _enum("sup_state").items() if v != "NSTATES"}
    assert fw == names.STATES


def test_reasons_match_the_firmware():
    assert _enum("sup_result") == {k: v[0] for k, v in names.REASONS.items()}


def test_fault_flags_match_the_firmware():
    fw = {int(v, 16): n for n, v in re.findall(r"#define SUP_F_(\w+)\s+0x([0-9A-Fa-f]+)u", HEADER)}
    assert fw == {k: v[0] for k, v in names.FAULT_FLAGS.items()}


def test_fault_names():
    assert names.fault_names(0) == "none"
    assert names.fault_names(0x0081) == "FALLEN|WHEEL_STALL"
    assert names.fault_names(0x8000) == "0x8000"
    assert names.state_name(3) == "BALANCING" and names.state_name(9) == "state 9"
