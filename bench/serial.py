"""Serial figures on the shipped ELF in the HIL harness (no plant: the cart at rest, INIT).

- rtt(): round trip of a PARAM_GET of one parameter and of an atomic PARAM_SET of 4, in
  simulated ms at the firmware's baud rate: from the start bit of the request's first byte
  to the stop bit of the reply's last byte.  The harness hands a byte to the USART at the
  cycle it has been received (its start bit is one byte time earlier); the firmware's
  transmitted bytes are timed from their UDR0 write, each taking one byte time on the
  line after the previous one has left (11 bit times per byte in simavr).
- telemetry(): for each rate the firmware accepts, highest first, 1 s of telemetry: a rate
  passes if every frame arrived (consecutive frame counters) at the asked rate.
"""

from gyrocart.hil import frames
from gyrocart.hil.fwparams import load_table, raw_bytes
from gyrocart.hil import board
from gyrocart.hil.harness import Harness

F_CPU = board.clock().f_cpu
BAUD = 250_000              # firmware/board.h BOARD_HOST_BAUD
BYTE = 11 * F_CPU // BAUD   # cycles per byte on simavr's line
TICK = board.clock().tick
PARAM_GET, PARAM_SET_REPLY, PARAM_GET_REPLY = 0x11, 0x92, 0x91
TELEMETRY_MAX_HZ = 200      # firmware/logic/proto.h PROTO_TELEM_MAX_HZ


class Link:
    def __init__(self, elf):
        self.h = Harness(elf)
        self.rx = frames.Receiver()
        self.seq = 0
        self.h.step(1, tilt=[(0, 0.0)], gimbal=[(0, 0.0)], wheel=[(0, 0.0)])
        for _ in range(50):                  # boot: 50 ms
            self.h.step(TICK)

    def close(self):
        self.h.close()

    def request(self, mtype, payload, want, limit_ms=100):
        """Send one request at the start of a step; returns (reply, rtt_cycles)."""
        self.seq = (self.seq + 1) & 0xFF
        data = frames.encode(mtype, self.seq, payload)
        start = self.h.ideal
        uart = [(0, b) for b in data]
        wire_end = 0
        for _ in range(limit_ms):
            step0 = self.h.ideal
            out = self.h.step(TICK, uart=uart)
            uart = []
            for off, b in out.uart:
                t = step0 + off
                wire_end = max(wire_end, t) + BYTE
                for fr in self.rx.feed(bytes((b,))):
                    if fr.type == want and fr.seq == self.seq:
                        return fr, wire_end - (start - BYTE)
        raise RuntimeError("no reply 0x%02x to request 0x%02x within %d ms" % (want, mtype, limit_ms))

    def run_ms(self, ms):
        got = []
        for _ in range(ms):
            out = self.h.step(TICK)
            got += self.rx.feed(bytes(b for _, b in out.uart))
        return got


def rtt(elf):
    table = load_table(elf)
    names = ["k_alpha", "c_alpha", "k_phi", "k_phidot"]
    params = [table[n] for n in names]
    link = Link(elf)
    try:
        rep, c_get = link.request(PARAM_GET, bytes((params[0].id,)), PARAM_GET_REPLY)
        if rep.payload[:1] != b"\x00":
            raise RuntimeError("PARAM_GET failed: status %r" % rep.payload[:1])
        # new values (each default + 1, in range), so the set really changes all four
        values = [p.default + 1 if p.default < p.max else p.default - 1 for p in params]
        payload = b"".join(bytes((p.id,)) + raw_bytes(p, v) for p, v in zip(params, values))
        rep, c_set = link.request(frames.PARAM_SET, payload, PARAM_SET_REPLY)
        if rep.payload[:1] != b"\x00":
            raise RuntimeError("PARAM_SET of 4 failed: status %r" % rep.payload[:1])
        for k, (p, v) in enumerate(zip(params, values)):
            entry = rep.payload[2 + 3 * k:5 + 3 * k]
            if entry != bytes((p.id,)) + raw_bytes(p, v):
                raise RuntimeError("PARAM_SET reply: %s not in force" % p.name)
    finally:
        link.close()
    return {"baud": BAUD, "param_get_ms": c_get / F_CPU * 1e3, "param_set4_ms": c_set / F_CPU * 1e3,
            "params_set": names}


def telemetry(elf, seconds=1.0):
    ms = int(seconds * 1000)
    rates = sorted({1000 // p for p in range(1, 1001) if 1000 // p <= TELEMETRY_MAX_HZ}, reverse=True)
    tried = []
    link = Link(elf)
    try:
        for hz in rates[:4]:
            rep, _ = link.request(frames.TELEM_RATE, frames.telem_rate_payload(hz), 0xB0)
            if rep.payload[:1] != b"\x00":
                raise RuntimeError("TELEM_RATE %d refused: %r" % (hz, rep.payload))
            link.run_ms(20)                       # settle: frames of the old rate drain
            got = [f for f in link.run_ms(ms) if f.type == frames.TELEMETRY]
            seqs = [frames.parse_telemetry(f.payload).seq for f in got]
            gaps = sum(((b - a) & 0xFFFF) - 1 for a, b in zip(seqs, seqs[1:]))
            ok = gaps == 0 and len(got) >= int(hz * seconds) - 1
            tried.append({"hz": hz, "frames": len(got), "lost": gaps, "ok": ok})
            if ok:
                break
        # the firmware refuses more than its maximum: checked, not assumed
        over = TELEMETRY_MAX_HZ + 1
        rep, _ = link.request(frames.TELEM_RATE, frames.telem_rate_payload(over), 0xB0)
        refused = rep.payload[:1] != b"\x00"
    finally:
        link.close()
    best = max((t["hz"] for t in tried if t["ok"]), default=None)
    return {"max_rate_hz": best, "tried": tried, "firmware_cap_hz": TELEMETRY_MAX_HZ,
            "above_cap_refused": refused}
