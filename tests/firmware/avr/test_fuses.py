"""The Robostix fuse bytes in firmware/fuses.mk, decoded bit by bit (ATmega128 datasheet).

A fuse bit is programmed when it reads 0.  Every meaning the file's comments
claim is checked here, and so is every bit value they quote.
"""

import re

import pytest

from repo_paths import ROOT

TEXT = (ROOT / "firmware" / "fuses.mk").read_text()
FUSES = {k: int(v, 16) for k, v in re.findall(r"^(LFUSE|HFUSE|EFUSE)\s*:=\s*(0x[0-9A-Fa-f]+)", TEXT, re.M)}

# Bit positions from the ATmega128 datasheet, "Fuse Bits".
LOW = {"BODLEVEL": 7, "BODEN": 6, "SUT1": 5, "SUT0": 4, "CKSEL3": 3, "CKSEL2": 2, "CKSEL1": 1, "CKSEL0": 0}
HIGH = {"OCDEN": 7, "JTAGEN": 6, "SPIEN": 5, "CKOPT": 4, "EESAVE": 3, "BOOTSZ1": 2, "BOOTSZ0": 1, "BOOTRST": 0}
EXT = {"M103C": 1, "WDTON": 0}


def bit(value, n):
    return (value >> n) & 1


def programmed(value, n):
    return bit(value, n) == 0


def test_clock_external_crystal_16mhz():
    lf, hf = FUSES["LFUSE"], FUSES["HFUSE"]
    cksel = lf & 0x0F
    assert cksel == 0b1111, "CKSEL3..0 = 1111: external crystal, 1.0-16 MHz range with CKOPT"
    assert programmed(hf, HIGH["CKOPT"]), "CKOPT programmed: full-swing oscillator, required above 8 MHz"
    sut = (lf >> 4) & 3
    assert sut == 0b01, "SUT = 01 with CKSEL0 = 1: crystal, BOD enabled (16K CK, no added delay)"
    assert programmed(lf, LOW["BODEN"]), "SUT = 01 relies on the brown-out detector"


# ATmega128 (doc 2467), "Start-up Times for the Crystal Oscillator Clock Selection", CKSEL0 = 1:
# start-up time from reset by SUT1..0 - 16K CK plus an added delay (typical, V_CC = 5 V).
DATASHEET_START_UP_MS = {0b01: 16 * 1024 / 16e3 + 0.0,     # BOD enabled
                         0b10: 16 * 1024 / 16e3 + 4.1,     # fast rising power
                         0b11: 16 * 1024 / 16e3 + 65.0}    # slowly rising power


def test_start_up_time_is_stated_as_the_datasheet_gives_it():
    """The start-up time the HIL holds the MCU in reset for (gyrocart.hil.fuses, decoded from
    the low fuse) is the data sheet's for each crystal SUT, and fuses.mk's is 16K CK only."""
    from gyrocart.hil import fuses
    lf = FUSES["LFUSE"]
    for sut, ms in DATASHEET_START_UP_MS.items():
        got = fuses.reset_hold_s((lf & ~0x30) | sut << 4, 16e6) * 1e3
        assert got == pytest.approx(ms, rel=0.01), "SUT %s: %.3f ms" % (format(sut, "02b"), got)
    assert fuses.reset_hold_s(lf, 16e6) * 1e3 == pytest.approx(DATASHEET_START_UP_MS[0b01], rel=0.01)
    assert "16K CK (1 ms at 16 MHz), no added delay" in TEXT


def test_brown_out_on_at_4v():
    lf = FUSES["LFUSE"]
    assert programmed(lf, LOW["BODEN"]), "brown-out detection enabled"
    assert programmed(lf, LOW["BODLEVEL"]), "BODLEVEL programmed = 4.0 V threshold (5 V board)"


def test_m103_compatibility_off():
    assert not programmed(FUSES["EFUSE"], EXT["M103C"]), "ATmega103 compatibility must be off"


def test_jtag_and_ocd_off_isp_on():
    hf = FUSES["HFUSE"]
    assert not programmed(hf, HIGH["JTAGEN"]), "JTAG off frees PF4-PF7"
    assert not programmed(hf, HIGH["OCDEN"]), "on-chip debug off"
    assert programmed(hf, HIGH["SPIEN"]), "ISP must stay enabled or the chip cannot be reflashed by ISP"


def test_eeprom_preserved_no_bootloader():
    hf = FUSES["HFUSE"]
    assert programmed(hf, HIGH["EESAVE"]), "EESAVE: tuned parameters survive a chip erase"
    assert not programmed(hf, HIGH["BOOTRST"]), "reset vector at 0x0000"


def test_watchdog_left_to_firmware():
    ef = FUSES["EFUSE"]
    assert not programmed(ef, EXT["WDTON"])
    assert ef & 0xFC == 0xFC, "unused extended-fuse bits read as 1"


def test_comments_quote_the_real_bit_values():
    """Each `bit N NAME = V` line in the comments matches the fuse value under it."""
    sections = re.split(r"^# (Low|High|Extended) fuse", TEXT, flags=re.M)
    names = {"Low": ("LFUSE", LOW), "High": ("HFUSE", HIGH), "Extended": ("EFUSE", EXT)}
    checked = 0
    for title, body in zip(sections[1::2], sections[2::2]):
        fuse, table = names[title]
        value = FUSES[fuse]
        head = re.match(r"\s*(0x[0-9A-Fa-f]+)", body)
        assert int(head.group(1), 16) == value, "%s header quotes a different value" % fuse
        for n, name, v in re.findall(r"bit (\d) ([A-Z0-9]+)\s+= ([01])\b", body):
            assert table[name] == int(n), "%s is not bit %s" % (name, n)
            assert bit(value, int(n)) == int(v), "%s.%s quoted as %s" % (fuse, name, v)
            checked += 1
        field = re.search(r"bit 3\.\.0 CKSEL = ([01]{4})", body)
        if field:
            assert int(field.group(1), 2) == value & 0x0F
            checked += 1
    assert checked >= 15
