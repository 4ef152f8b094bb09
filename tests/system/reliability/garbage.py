"""Serial garbage: corrupted and random frames on the serial line while the firmware balances
the simulated cart (the `balance` scenario, plant in the loop).

From 1 s after the release, N garbage items go onto USART0 back to back at about the
line rate (20 bytes per 1 ms step; 250 kBd carries 22.7): valid requests of every kind
(PARAM_SET with random entries, SAVE, LOAD, DEFAULTS, ARM, DISARM, CLEAR_FAULT,
TELEM_RATE, ...) with 1-3 bit flips, with a random CRC, with a wrong LEN, cut short, and
random bytes (often with sync pairs).  The whole stream is checked with the host's
decoder (gyrocart.protocol, the same rules as the firmware's): an item that would form a
valid frame is regenerated, so nothing in it is a valid request.  Right after the last
item (no idle gap) come STATUS and PARAM_GET of every parameter (pipelined no deeper than
the receive ring allows, docs/protocol.md), sent as docs/protocol.md tells a host to: a
request without a reply after 100 ms goes again, the same frame with the same SEQ.  The
last garbage bytes may still fill the receive ring when the first requests arrive at the
line rate, and what finds it full is lost (uart_overruns) - on some seeds the first
PARAM_GET, with any firmware: the retry is the protocol's answer to that, and at most
MAX_RETRIES are allowed.

Expected: no reply to anything in the garbage; the parameters exactly as the scenario
set them; no missed control deadline (STATUS deadline_misses, no late tick); the cart
balancing and upright (the scenario's criteria, |phi| bounded, no reset); STATUS and
PARAM_GET answered, each within MAX_RETRIES resends."""

import random
from dataclasses import dataclass, field

from reliability import hilrun, paths  # noqa: F401

from gyrocart.hil import frames
from gyrocart.hil.fwparams import load_table
from gyrocart.protocol import FrameDecoder, MsgType, encode_frame

BYTES_PER_STEP = 20
START_S = 1.0               # after the release
KINDS = ("bitflip", "bad_crc", "bad_len", "truncated", "random")
REQ_TYPES = [int(t) for t in MsgType if int(t) <= 0x3F]


GET_MAX_IDS = 31         # ids in one PARAM_GET (docs/protocol.md)
GET_GAP_STEPS = 10       # ms between pipelined PARAM_GETs: a 31-id reply takes ~4 ms
RETRY_STEPS = 100        # ms without a reply before a resend (docs/protocol.md's timeout)
MAX_RETRIES = 2          # resends allowed per request after the garbage

def _valid_request(rng, n_params):
    t = rng.choice(REQ_TYPES + [MsgType.PARAM_SET] * 4)
    if t == MsgType.PARAM_SET:
        payload = b"".join(bytes((rng.randrange(n_params + 2),)) + rng.randbytes(2)
                           for _ in range(rng.randrange(1, 6)))
    elif t in (MsgType.PARAM_GET, MsgType.PARAM_DESC, MsgType.TELEM_RATE):
        payload = rng.randbytes(rng.randrange(0, 4))
    else:
        payload = b""
    return bytearray(encode_frame(int(t), rng.randrange(256), payload))


def _item(rng, kind, n_params):
    if kind == "random":
        b = bytearray(rng.randbytes(rng.randrange(1, 30)))
        if rng.random() < 0.5:
            i = rng.randrange(len(b))
            b[i:i] = b"\xa5\x5a"
        return bytes(b)
    f = _valid_request(rng, n_params)
    if kind == "bitflip":
        for _ in range(rng.randrange(1, 4)):
            i = rng.randrange(len(f))
            f[i] ^= 1 << rng.randrange(8)
    elif kind == "bad_crc":
        f[-2:] = rng.randbytes(2)
    elif kind == "bad_len":
        f[2] = rng.randrange(256)
    elif kind == "truncated":
        f = f[:rng.randrange(1, len(f))]
    return bytes(f)


def _frames_in(stream):
    d = FrameDecoder()
    return d.feed(stream) + d.flush()


def make_stream(n, seed, n_params, kinds=KINDS):
    """n garbage items of the given kinds, at random (the bytes, kind counts, items
    regenerated); no valid frame anywhere in them."""
    rng = random.Random(seed)
    allowed = kinds
    kinds = [rng.choice(allowed) for _ in range(n)]
    items = [_item(rng, k, n_params) for k in kinds]
    regenerated = 0
    while True:
        stream = b"".join(items)
        found = _frames_in(stream)
        if not found:
            break
        # replace every item that holds the start of a found frame (and its neighbours)
        bad = set()
        for fr in found:
            raw = encode_frame(fr.type, fr.seq, fr.payload)
            pos = stream.find(raw)
            acc = 0
            for i, it in enumerate(items):
                if acc <= pos < acc + len(it):
                    bad.update((i, i - 1))
                    break
                acc += len(it)
        for i in bad:
            if 0 <= i < n:
                items[i] = _item(rng, kinds[i], n_params)
                regenerated += 1
    counts = {k: kinds.count(k) for k in allowed}
    return stream, counts, regenerated


@dataclass
class GarbageResult:
    items: int = 0
    bytes: int = 0
    kinds: dict = field(default_factory=dict)
    regenerated: int = 0
    checks: list = field(default_factory=list)     # (what, ok, detail)
    status: object = None
    sim_s: float = 0.0
    resets: int = 0
    reset_causes: list = field(default_factory=list)   # MCUCSR in the BOOT frames after a reset
    first_reset_s: object = None
    retries: int = 0            # resends of the requests after the garbage (docs/protocol.md)

    @property
    def ok(self):
        return all(ok for _, ok, _ in self.checks)


def run(n_items, seed=7, elf=paths.FW_ELF, kinds=KINDS, bytes_per_step=BYTES_PER_STEP):
    table = load_table(elf)
    n_params = len(table)
    stream, kinds, regen = make_stream(n_items, seed, n_params, kinds)
    base = hilrun.scenario("balance", elf)
    hold_ms = int(round(base.initial["hold_s"] * 1000))
    start_step = hold_ms + int(START_S * 1000) + 60      # boot steps are few: margin
    n_steps = -(-len(stream) // bytes_per_step)
    # shortened to the garbage: the rest criterion (from 3 s on) is not this run's question
    scn = base.with_(duration=START_S + 0.1 + n_steps / 1000.0 + 0.5,
                     criteria=dict(base.criteria, rest_after_s=-1.0))
    res_out = GarbageResult(items=n_items, bytes=len(stream), kinds=kinds, regenerated=regen)
    state = {"pos": 0, "asked": None, "later": [], "at": 0, "retries": 0, "over": False}
    sent = set()                 # (type, seq) of every valid request the runner queued
    # the requests after the garbage: seq -> [reply type, frame, step sent last, resends]
    waiting = {}

    def ask(runner, step_i, mtype, payload=b""):
        seq = runner.request(mtype, payload)
        waiting[seq] = [mtype | 0x80, frames.encode(mtype, seq, payload), step_i, 0]
        return seq

    def resend_unanswered(runner, step_i):
        answered = {(fr.type, fr.seq) for _, fr in runner.res.replies}
        for seq, w in list(waiting.items()):
            if (w[0], seq) in answered:
                del waiting[seq]
            elif step_i - w[2] >= RETRY_STEPS:
                if w[3] >= MAX_RETRIES:
                    state["over"] = True
                    del waiting[seq]
                    continue
                runner.inject(w[1])         # the same frame, the same SEQ
                w[2], w[3] = step_i, w[3] + 1
                state["retries"] += 1

    def hook(runner):
        runner.on_request = lambda frame_bytes: sent.add((frame_bytes[3], frame_bytes[4]))

        def pause(step_i, h):
            if step_i < start_step:
                return
            p = state["pos"]
            if p < len(stream):
                runner.inject(stream[p:p + bytes_per_step])
                state["pos"] = p + bytes_per_step
            elif state["asked"] is None:
                # straight after the garbage: STATUS, and every parameter
                st_seq = ask(runner, step_i, frames.STATUS)
                get_seqs = []
                # one PARAM_GET holds 31 ids; a host may pipeline only what the receive
                # ring holds (64 bytes, docs/protocol.md), so STATUS and the first
                # PARAM_GET go at once and each further one GET_GAP_STEPS later, when the
                # previous reply has left (46 parameters: 67 bytes at once overran it)
                chunks = [bytes(range(lo, min(n_params, lo + GET_MAX_IDS)))
                          for lo in range(0, n_params, GET_MAX_IDS)]
                get_seqs.append(ask(runner, step_i, frames.PARAM_GET, chunks.pop(0)))
                state["asked"] = (st_seq, get_seqs, h.ideal)
                state["later"], state["at"] = chunks, step_i
            else:
                resend_unanswered(runner, step_i)
                if state["later"] and step_i >= state["at"] + GET_GAP_STEPS:
                    state["asked"][1].append(ask(runner, step_i, frames.PARAM_GET, state["later"].pop(0)))
                    state["at"] = step_i
        runner.pause_hook = pause

    res, summary, crit = hilrun.run(scn, elf, runner_hook=hook)
    res_out.sim_s = res.sim_s
    checks = res_out.checks
    checks.append(("all garbage sent", state["pos"] >= len(stream) and state["asked"] is not None,
                   "%d of %d bytes" % (min(state["pos"], len(stream)), len(stream))))
    reps = hilrun.replies(res)
    st_seq, get_seqs, _ = state["asked"] or (None, [], None)
    # a reply must answer a request the runner sent (TELEM_RATE, PARAM_SET, ARMs, ours)
    stray = [(t, fr.type, fr.seq) for t, fr, _ in reps
             if fr.type != frames.BOOT and (fr.type & 0x3F, fr.seq) not in sent]
    checks.append(("no reply to the garbage", not stray, "%d stray replies %s" % (len(stray), stray[:5])))
    # one reply per request (a resend whose original was answered after all gets one more)
    st = list({fr.seq: p for t, fr, p in reps if fr.seq == st_seq and fr.type == 0x82}.values())
    got = list({fr.seq: p for t, fr, p in reps if fr.seq in get_seqs and fr.type == 0x91}.values())
    res_out.retries = state["retries"]
    checks.append(("STATUS after the garbage answered", len(st) == 1, "%d replies" % len(st)))
    checks.append(("PARAM_GET after the garbage answered", len(got) == len(get_seqs) and bool(got),
                   "%d replies to %d requests" % (len(got), len(get_seqs))))
    answered = {(fr.type, fr.seq) for t, fr, p in reps}
    unanswered = [seq for seq, w in waiting.items() if (w[0], seq) not in answered]
    checks.append(("each answered within %d resends" % MAX_RETRIES, not state["over"] and not unanswered,
                   "%d resends in all%s" % (state["retries"], ", some unanswered after the last"
                                            if state["over"] or unanswered else "")))
    if st:
        s = st[0]
        res_out.status = s
        checks.append(("no missed control deadline (firmware)", s.deadline_misses == 0,
                       "deadline_misses %d" % s.deadline_misses))
        checks.append(("firmware rejected the garbage", s.crc_errors + s.frame_errors > 0,
                       "crc_errors %d, frame_errors %d" % (s.crc_errors, s.frame_errors)))
        checks.append(("no EEPROM save", s.ee_seq == 0, "ee_seq %d" % s.ee_seq))
    boots = [p for t, fr, p in reps if fr.type == frames.BOOT][1:]
    res_out.resets = res.resets
    res_out.reset_causes = sorted({getattr(b, "reset_cause", None) for b in boots} - {None})
    res_out.first_reset_s = next((t for t, e in res.events if e == "MCU reset"), None)
    checks.append(("no late tick (harness)", res.late_ticks == 0, "late_ticks %d" % res.late_ticks))
    if got:
        values = dict((i, w) for g in got for i, w in g.values)
        exp = _expected_wire(table, scn.firmware["params"])
        diff = {i: (values.get(i), w) for i, w in exp.items() if values.get(i) != w}
        checks.append(("parameters unchanged", not diff and len(values) == n_params,
                       "%d differ (id: got, want) %s" % (len(diff), dict(list(diff.items())[:5]))))
    for name, ok, detail in crit:
        checks.append(("scenario: " + name, ok, detail))
    checks.append(("cart upright", summary["max_abs_phi_deg"] is not None and summary["max_abs_phi_deg"] < 6.0,
                   "max |phi| %.2f deg after release" % (summary["max_abs_phi_deg"] or -1)))
    return res_out


def _expected_wire(table, params):
    """{id: 16-bit wire value} of the parameters the scenario leaves in force."""
    from gyrocart.hil.fwparams import raw_bytes
    return {p.id: int.from_bytes(raw_bytes(p, params.get(p.name, p.default)), "little")
            for p in table.values()}
