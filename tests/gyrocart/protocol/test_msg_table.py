"""The message table (firmware/logic/msg_table.h) as the firmware describes it.

- The package's copy of the description (gyrocart/data/messages.desc) and the
  generated tables of docs/protocol.md are what the built ELF says (`make docs`).
- The C dispatcher's length rules are the description's: for every request type and
  every payload length, the dispatcher (build/host/unit/test_proto --device) answers
  E_BAD_LENGTH exactly when the host's Message.length_ok refuses the length, and an
  unknown type gets E_UNKNOWN_TYPE.
- A bad ELF gives a one-line error.
"""

import subprocess
import sys

import pytest

from repo_paths import FW_ELF, HOST_UNIT, ROOT
from gyrocart.errors import InputFileError
from gyrocart.protocol import FrameDecoder, msgdesc
from gyrocart.protocol import messages as m

TOOL = ROOT / "firmware" / "tools" / "protocol_doc.py"


def elf():
    if not FW_ELF.exists():
        pytest.fail("%s was not built: run the tests through `make test`" % FW_ELF)
    return FW_ELF


def test_packaged_description_and_docs_are_current():
    r = subprocess.run([sys.executable, str(TOOL), "--elf", str(elf()), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert msgdesc.text_from_elf(elf()) == msgdesc.PACKAGED.read_text()


def test_the_check_notices_a_stale_doc_and_description(tmp_path):
    doc, desc = tmp_path / "protocol.md", tmp_path / "messages.desc"
    text = (ROOT / "docs" / "protocol.md").read_text()
    doc.write_text(text.replace("| 40 | 1 | tilt_ref |", "| 40 | 2 | tilt_ref |"))
    desc.write_text(msgdesc.PACKAGED.read_text())
    args = [sys.executable, str(TOOL), "--elf", str(elf()), "--doc", str(doc), "--desc", str(desc), "--check"]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 1 and str(doc) in r.stderr and str(desc) not in r.stderr
    doc.write_text(text)
    desc.write_text(msgdesc.PACKAGED.read_text().replace("F tilt_ref U8 1", "F tilt_ref U16 1"))
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 1 and str(desc) in r.stderr and str(doc) not in r.stderr
    # without --check it rewrites both: then they pass
    assert subprocess.run(args[:-1], capture_output=True).returncode == 0
    assert subprocess.run(args, capture_output=True).returncode == 0


def device_replies(frames, tmp_path):
    exe = HOST_UNIT / "test_proto"
    if not exe.exists():
        pytest.fail("%s was not built: run the tests through `make test`" % exe)
    ticks = 100 + sum(len(f) for f in frames) // 8    # it takes at most 32 bytes a tick
    out = subprocess.run([str(exe), "--device", str(ticks), str(tmp_path / "ee.bin")], input=b"".join(frames),
                         capture_output=True, check=True, timeout=60).stdout
    return [f for f in FrameDecoder().feed(out) if f.type & 0x80 and f.type < 0xC0]


def test_the_dispatchers_length_rules_are_the_descriptions(tmp_path):
    """Every request type of the description with every payload length 0..96, and
    two types it does not have: the C dispatcher refuses exactly what the host's
    length rule refuses (the payload is zeros: id 0, value 0 - harmless requests, a
    PARAM_SET of zeros is refused by range or applied, never a length error)."""
    desc = m.DESC
    cases = [(msg.type, n) for msg in desc.messages.values() if msg.request is not None for n in range(97)]
    cases += [(0x03, 0), (0x3F, 2)]
    # the save is left out: a second one would be refused E_BUSY, not by length
    cases = [(t, n) for t, n in cases if t != m.MsgType.PARAM_SAVE or n != 0]
    frames = [m.request(t, k & 0xFF, bytes(n)) for k, (t, n) in enumerate(cases)]
    replies = []
    for start in range(0, len(frames), 250):
        replies += device_replies([m.hello(0)] + frames[start:start + 250], tmp_path)[1:]
    assert len(replies) == len(cases)
    for (t, n), r in zip(cases, replies):
        msg = desc.by_type.get(t)
        want = m.Status.E_UNKNOWN_TYPE if msg is None else None if msg.length_ok(n) else m.Status.E_BAD_LENGTH
        got = r.payload[0] if r.payload and r.payload[0] in (1, 2) and len(r.payload) == 1 else None
        assert (r.type, got) == (t | 0x80, want), (hex(t), n)


def test_an_elf_without_the_note_is_a_one_line_error(tmp_path):
    bad = tmp_path / "x.elf"
    bad.write_bytes(b"not an elf")
    with pytest.raises(InputFileError, match="not an ELF"):
        msgdesc.text_from_elf(bad)
    r = subprocess.run([sys.executable, str(TOOL), "--elf", str(bad), "--check"], capture_output=True, text=True)
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "not an ELF" in r.stderr
    with pytest.raises(InputFileError, match="cannot read"):
        msgdesc.text_from_elf(tmp_path / "missing.elf")
