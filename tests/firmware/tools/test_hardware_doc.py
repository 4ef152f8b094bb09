"""docs/hardware.md's generated blocks (wiring from firmware/board.h, fuses from
firmware/fuses.mk) are current, and the generator notices when they are not."""

import os
import subprocess
import sys

from repo_paths import ROOT
TOOL = os.path.join(ROOT, "firmware", "tools", "hardware_doc.py")
DOC = os.path.join(ROOT, "docs", "hardware.md")
sys.path.insert(0, os.path.dirname(TOOL))
import hardware_doc  # noqa: E402


def test_committed_doc_is_current():
    r = subprocess.run([sys.executable, TOOL, "--check", DOC], capture_output=True, text=True)
    assert r.returncode == 0, "docs/hardware.md is stale: run `make docs` (%s)" % r.stderr


def test_every_signal_and_channel_is_in_the_wiring_table():
    rows, _ = hardware_doc.board_table.signals()
    block = hardware_doc.wiring_block()
    for name, pin, *_ in rows:
        assert "| %s | %s |" % (name, pin) in block
    assert "| GIMBAL_CURRENT | PF0 |" in block and "| WHEEL_CURRENT | PF1 |" in block
    for dev in ("gimbal LMD18201", "flywheel LMD18201"):
        for pin in ("5 PWM", "3 DIRECTION", "4 BRAKE", "9 THERMAL FLAG", "7 POWER GROUND/SENSE"):
            assert "| %s | %s" % (dev, pin) in block, (dev, pin)
    # the LMD18201 has no current-sense output (SNVS092): pin 8 is SIGNAL GROUND
    assert "8 CURRENT SENSE" not in block and "377 uA" not in block


def test_bridge_inputs_coast_while_the_mcu_is_in_reset():
    """While RESET is low every AVR pin floats: each bridge's PWM is pulled low and its
    BRAKE high (all switches off, LMD18201 truth table), DIRECTION to a defined level."""
    where = hardware_doc.wiring_map()
    for b in ("GIMBAL", "WHEEL"):
        assert "to GND" in where[b + "_PWM"][2]
        assert "to 5 V" in where[b + "_BRAKE"][2]
        assert "to GND" in where[b + "_DIR"][2]
        assert "to 5 V" in where[b + "_THERMAL"][2]         # open drain: external pull-up
    assert "series" in where["HOST_RXD"][2]                 # ISP shares PE0 with RXD0


def test_a_stale_block_is_noticed(tmp_path):
    text = open(DOC).read()
    stale = text.replace("| TILT_INDEX | PD0 |", "| TILT_INDEX | PD1 |")
    assert stale != text
    p = tmp_path / "hardware.md"
    p.write_text(stale)
    r = subprocess.run([sys.executable, TOOL, "--check", str(p)], capture_output=True, text=True)
    assert r.returncode == 1 and "stale" in r.stderr
    subprocess.run([sys.executable, TOOL, str(p)], check=True)
    assert p.read_text() == text
