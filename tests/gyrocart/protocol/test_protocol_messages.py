"""Request builders and reply parsers against the byte layouts of docs/protocol.md,
built here by hand from the document, and the EEPROM record parser."""

import struct

import pytest
from hypothesis import given, settings, strategies as st

from gyrocart.protocol import FrameDecoder, ProtocolError, crc16
from gyrocart.protocol import eeprom
from gyrocart.protocol import messages as m
from gyrocart.protocol.frame import Frame, encode_frame


def payload_of(frame_bytes):
    (f,) = FrameDecoder().feed(frame_bytes)
    return f


def test_request_layouts():
    assert payload_of(m.hello(5)) == Frame(0x01, 5, b"")
    assert payload_of(m.status(6)) == Frame(0x02, 6, b"")
    assert payload_of(m.param_desc(7, 3)) == Frame(0x10, 7, b"\x03")
    assert payload_of(m.param_get(8, [0, 1, 30])) == Frame(0x11, 8, b"\x00\x01\x1e")
    # (id, value LE) entries; -1 is 0xFFFF on the wire
    assert payload_of(m.param_set(9, [(2, -1), (4, 300)])) == Frame(0x12, 9, b"\x02\xff\xff\x04\x2c\x01")
    assert payload_of(m.param_save(1)).type == 0x13
    assert payload_of(m.param_load(1)).type == 0x14
    assert payload_of(m.param_defaults(1)).type == 0x15
    assert payload_of(m.arm(1)).type == 0x20
    assert payload_of(m.disarm(1)).type == 0x21
    assert payload_of(m.clear_fault(1)).type == 0x22
    assert payload_of(m.telem_rate(2, 200)) == Frame(0x30, 2, b"\xc8\x00")


def test_request_argument_errors():
    with pytest.raises(ValueError):
        m.param_get(0, [])
    with pytest.raises(ValueError):
        m.param_get(0, list(range(32)))
    with pytest.raises(ValueError):
        m.param_set(0, [(1, 70000)])
    with pytest.raises(ValueError):
        m.param_set(0, [(300, 1)])
    with pytest.raises(ValueError):
        m.param_set(0, [])
    with pytest.raises(ValueError):
        m.request(0x40, 0)
    assert len(payload_of(m.param_set(0, [(k, k) for k in range(31)])).payload) == 93


def reply(req, payload):
    return Frame(req | 0x80, 0, bytes(payload))


def test_identity():
    p = bytes([0, 1]) + struct.pack("<IIHBHBB", 0xDEADBEEF, 16000000, 1000, 25, 0xBEEF, 96, 200) + b"v1-dirty\0atmega128\0"
    r = m.parse_frame(reply(0x01, p))
    assert r == m.Identity(0, 1, 0xDEADBEEF, 16000000, 1000, 25, 0xBEEF, 96, 200, "v1-dirty", "atmega128")
    with pytest.raises(ProtocolError):
        m.parse_frame(reply(0x01, p[:-1]))      # strings not terminated


def test_status():
    p = bytes([0, 3, 7, 0x08, 0x03]) + struct.pack("<I", 123456) + struct.pack("<7H", 1, 2, 3, 4, 5, 6, 7) + \
        struct.pack("<5H", 10, 11, 12, 13, 14) + struct.pack("<HHB", 1500, 9, 1) + struct.pack("<HB", 0x0140, 1)
    assert len(p) == 41
    r = m.parse_frame(reply(0x02, p))
    assert (r.state, r.fault, r.reset_cause, r.boot_flags, r.uptime) == (3, 7, 8, 3, 123456)
    assert (r.crc_errors, r.frame_errors, r.uart_frame_errors, r.uart_overruns, r.encoder_errors,
            r.deadline_misses, r.telem_dropped) == (1, 2, 3, 4, 5, 6, 7)
    assert r.resets == {"por": 10, "ext": 11, "bor": 12, "wdt": 13, "jtag": 14}
    assert (r.stack_free, r.ee_seq, r.ee_slot) == (1500, 9, 1) and r.booted_with_defaults
    assert (r.faults, r.tilt_ref) == (0x0140, 1)
    with pytest.raises(ProtocolError):
        m.parse_frame(reply(0x02, p + b"\0"))


def test_param_desc_and_table():
    def desc(pid, ptype, q, mn, mx, df, name, unit, count=2, cls=0):
        return reply(0x10, struct.pack("<BBBBBHHHB", 0, pid, count, ptype, q, mn & 0xFFFF, mx & 0xFFFF,
                                       df & 0xFFFF, cls) + name.encode() + b"\0" + unit.encode() + b"\0")
    a = m.parse_frame(desc(0, 3, 10, -32768, 32767, -256, "k_alpha", "duty/count"))
    b = m.parse_frame(desc(1, 2, 0, 1, 400, 40, "rate_cutoff", "Hz", cls=1))
    assert (a.type, a.q, a.min, a.max, a.default, a.name, a.unit, a.cls) == (
        m.ParamType.I16, 10, -32768, 32767, -256, "k_alpha", "duty/count", m.ParamClass.LIVE)
    assert b.cls == m.ParamClass.IDLE
    with pytest.raises(ProtocolError, match="unknown class 7"):
        m.parse_frame(desc(1, 2, 0, 1, 400, 40, "rate_cutoff", "Hz", cls=7))
    assert a.to_physical(-256) == -0.25 and a.from_physical(-0.25) == -256
    assert b.min == 1 and b.max == 400
    t = m.ParamTable.from_descs([b, a])
    assert t["rate_cutoff"] is b and t[0] is a
    assert t.set_entries({"k_alpha": 1.5, "rate_cutoff": 100}) == [(0, 1536), (1, 100)]
    with pytest.raises(ValueError):
        t.set_entries({"rate_cutoff": 401})
    with pytest.raises(KeyError):
        t.set_entries({"nope": 1})
    with pytest.raises(ProtocolError):
        m.ParamTable.from_descs([a])            # id 1 missing
    unknown = m.parse_frame(reply(0x10, struct.pack("<BBBBBHHHB", 3, 9, 2, 0, 0, 0, 0, 0, 0) + b"\0\0"))
    assert unknown.status == m.Status.E_UNKNOWN_ID and unknown.name == ""
    with pytest.raises(ProtocolError):
        m.ParamTable.from_descs([a, unknown])


def test_values_replies():
    p = bytes([4, 1]) + b"\x00\xff\xff" + b"\x01\x2c\x01"
    r = m.parse_frame(reply(0x12, p))
    assert (r.request, r.status, r.bad_index, r.values) == (0x12, m.Status.E_RANGE, 1, [(0, 0xFFFF), (1, 300)])
    descs = [m.ParamDesc(0, 0, 2, m.ParamType.I16, 0, -5, 5, 0, "a", ""),
             m.ParamDesc(0, 1, 2, m.ParamType.U16, 0, 0, 999, 0, "b", "")]
    assert r.raw(descs) == {0: -1, 1: 300}
    assert m.ParamTable(descs).values(r) == {"a": -1, "b": 300}
    ok = m.parse_frame(reply(0x11, bytes([0, 0xFF])))
    assert ok.bad_index is None and ok.values == []
    with pytest.raises(ProtocolError):
        m.parse_frame(reply(0x11, bytes([0, 0xFF, 1])))


def test_other_replies():
    assert m.parse_frame(reply(0x13, b"\x00\x01\x05\x00")) == m.StorageResult(0x13, 0, 1, 5)
    assert m.parse_frame(reply(0x14, b"\x07\xff\x00\x00")) == m.StorageResult(0x14, 7, None, 0)
    assert m.parse_frame(reply(0x15, b"\x00")) == m.Ack(0x15, 0)
    assert m.parse_frame(reply(0x20, b"\x09\x05\x03")) == m.ArmResult(0x20, 9, 5, 3)
    assert m.parse_frame(reply(0x30, b"\x00\x05\x00")) == m.TelemRate(0, 5)
    assert m.parse_frame(reply(0x3E, b"\x01")) == m.ErrorReply(0x3E, 1)
    assert m.parse_frame(reply(0x20, b"\x02")) == m.ErrorReply(0x20, 2)
    for bad in (reply(0x20, b""), reply(0x20, b"\x00\x00"), Frame(0x20, 0, b"\x00\x00\x00"),
                reply(0x3E, b"\x00"), Frame(0xC1, 0, b"\x00")):
        with pytest.raises(ProtocolError):
            m.parse_frame(bad)


def test_telemetry():
    p = struct.pack("<HIhhhhhhBHH", 7, 99999, -5, 300, 256, -128, -799, 5000, 4, 0x8001, 1234)
    assert len(p) == 23
    t = m.parse_frame(Frame(0xC0, 7, p))
    assert (t.seq, t.tick, t.phi, t.alpha, t.command, t.wheel_rpm, t.state, t.faults, t.cycles) == \
        (7, 99999, -5, 300, -799, 5000, 4, 0x8001, 1234)
    assert t.phi_rate == 1.0 and t.alpha_rate == -0.5
    with pytest.raises(ProtocolError):
        m.parse_frame(Frame(0xC0, 7, p[:-1]))


def test_boot():
    b = m.parse_frame(Frame(0xC1, 0, bytes([1, 3, 0x08, 0xFF, 0, 0])))
    assert b == m.Boot(1, 3, 8, None, 0) and b.booted_with_defaults
    with pytest.raises(ProtocolError):
        m.parse_frame(Frame(0xC1, 0, bytes(5)))
    with pytest.raises(ProtocolError):
        m.parse_frame(Frame(0xC7, 0, b""))


def make_record(words, seq, thash, commit=0x5A, fmt=1):
    body = struct.pack("<BBHH", fmt, len(words), thash, seq) + struct.pack("<%dH" % len(words), *words)
    c = crc16(body)
    return bytes([commit]) + body + struct.pack("<H", c)


def test_eeprom_record():
    image = bytearray(b"\xff" * 4096)
    assert eeprom.newest(image, 3, 0x1234) is None
    assert eeprom.read_slot(image, 0, 3, 0x1234).state == eeprom.SlotState.BLANK
    a = make_record([1, 2, 3], 0xFFFF, 0x1234)
    b = make_record([4, 5, 6], 0x0000, 0x1234)
    image[0x10:0x10 + len(a)] = a
    assert eeprom.newest(image, 3, 0x1234).words == [1, 2, 3]
    image[0x90:0x90 + len(b)] = b
    s = eeprom.newest(image, 3, 0x1234)
    assert (s.slot, s.seq, s.words) == (1, 0, [4, 5, 6])       # seq wraps
    image[0x90 + 8] ^= 1
    assert eeprom.read_slot(image, 1, 3, 0x1234).state == eeprom.SlotState.CORRUPT
    assert eeprom.newest(image, 3, 0x1234).slot == 0
    assert eeprom.read_slot(image, 0, 3, 0x9999).state == eeprom.SlotState.OTHER
    image[0x10] = 0xFF                                            # no commit byte
    assert eeprom.read_slot(image, 0, 3, 0x1234).state == eeprom.SlotState.CORRUPT


@settings(max_examples=400, deadline=None)
@given(st.integers(0x80, 0xFF), st.binary(max_size=96))
def test_parsers_never_crash(type_, payload):
    """Any frame a device could send parses or raises ProtocolError, nothing else."""
    try:
        m.parse_frame(Frame(type_, 0, payload))
    except ProtocolError:
        pass


def test_device_side_requests():
    from gyrocart.protocol import device
    dec = lambda b: device.parse_request(payload_of(b))
    r = dec(m.param_set(4, [(1, -1), (2, 7)]))
    assert (r.type, r.seq, r.status, r.entries) == (0x12, 4, 0, [(1, 0xFFFF), (2, 7)])
    assert dec(m.param_get(1, [3, 4])).ids == [3, 4]
    assert dec(m.telem_rate(1, 50)).rate_hz == 50
    assert dec(m.request(0x01, 0, b"x")).status == m.Status.E_BAD_LENGTH
    assert dec(m.request(0x12, 0, b"\0\0")).status == m.Status.E_BAD_LENGTH
    assert dec(m.request(0x3E, 0)).status == m.Status.E_UNKNOWN_TYPE
    assert device.parse_request(Frame(0x81, 0, b"")) is None


@settings(max_examples=300, deadline=None)
@given(st.integers(0x80, 0xFF), st.one_of(
    st.binary(max_size=96),
    # payloads shaped like the replies with strings, so that those get tried too
    st.tuples(st.binary(min_size=17, max_size=17), st.text("abc-", max_size=5), st.text("xyz", max_size=5))
      .map(lambda t: t[0] + t[1].encode() + b"\0" + t[2].encode() + b"\0"),
    st.tuples(st.binary(min_size=11, max_size=11), st.text("abc", max_size=5))
      .map(lambda t: t[0] + t[1].encode() + b"\0\0")))
def test_device_encoders_round_trip(type_, payload):
    """Whatever parses re-encodes to the same frame."""
    from gyrocart.protocol import device
    try:
        msg = m.parse_frame(Frame(type_, 9, payload))
    except ProtocolError:
        return
    frame_seq = msg.seq & 0xFF if type_ == m.MsgType.TELEMETRY else 9   # telemetry: its own counter
    assert device.encode_reply(msg, 9) == encode_frame(type_, frame_seq, payload)


def test_the_gain_schedules_rule_is_the_firmwares():
    """The host states the schedule's rule once (messages.SCHED_*: the refusal's message,
    the model's schedule design); it is the one firmware/logic/schedule.h checks."""
    import re

    from repo_paths import ROOT
    from gyrocart.model import schedule
    from gyrocart.protocol import messages as m
    text = (ROOT / "firmware" / "logic" / "schedule.h").read_text()
    assert int(re.search(r"#define SCHED_MIN_SPAN\s+(\d+)", text).group(1)) == m.SCHED_MIN_SPAN_RPM
    assert "d > INT16_MAX || d < -INT16_MAX" in text and m.SCHED_MAX_GAIN_STEP == 2 ** 15 - 1
    assert schedule.MIN_SPAN_RPM == m.SCHED_MIN_SPAN_RPM
