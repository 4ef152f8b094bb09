"""The Python API of the cart: `Cart(port, baud)` and its methods.

    with Cart("/dev/ttyUSB0") as cart:
        print(cart.identity().fw_version)
        table = cart.params()                     # descriptions, from the firmware
        cart.set({"k_alpha": -0.08, "k_phi": 0.58})   # atomic, checked, verified
        cart.save()
        with cart.stream(100) as s:
            for sample in s.samples(duration=2.0):
                ...

Every request is sent with a fresh SEQ and resent *unchanged* (same SEQ) up
to `retries` times when no reply comes within its timeout; the firmware
recognises a resent ARM/DISARM/CLEAR_FAULT/PARAM_SAVE and does not execute it
twice (docs/protocol.md).  Requests that change the cart are followed by a
STATUS: an uptime that went back, or a reset counter that went up, means the
cart restarted in between, and DeviceReset is raised rather than reporting
success.  The BOOT frame a firmware sends after each start-up says the same
at once, when it gets through.

Errors are the classes of gyrocart.device.errors; nothing here prints.
"""

import collections
import time

from ..protocol import messages as msg
from ..protocol.frame import FRAME_MAX, FrameDecoder
from ..protocol.messages import MsgType, ProtocolError, Status
from .names import reason_text, state_name
from .errors import (DeviceError, DeviceRefused, DeviceReset, DeviceTimeout, HandshakeFailed,
                     ParameterError, VerifyFailed)
from .params import ParamInfo, ParamTable
from .records import RESET_CAUSE_BITS, bit_names
from .serial_link import DEFAULT_BAUD, SerialLink
from .stream import TelemetryStream

MAX_IDS = msg.MAX_IDS        # entries in one PARAM_GET / PARAM_SET (PROTO_MAX_IDS)

# The gain schedule's parameters (docs/control.md): the firmware checks the table as a
# whole at every PARAM_SET, so a set of more than MAX_IDS parameters that moves points
# must carry them in its first frame - in id order, point 0's speed and sched_n could
# land in one frame and the other points' speeds in the next, refused in between.
SCHEDULE_PARAMS = ("wheel_arm", "k_alpha", "c_alpha", "k_phi", "k_phidot", "wheel_sag")


def is_schedule_param(name):
    return name in SCHEDULE_PARAMS or name.startswith("sched")


def schedule_first(assigns):
    """[(ParamInfo, raw)] with the gain schedule's entries first, order otherwise kept
    (at most 22 of them: they fit the first frame)."""
    return ([a for a in assigns if is_schedule_param(a[0].name)] +
            [a for a in assigns if not is_schedule_param(a[0].name)])
def refusal(chunk, reply):
    """The message for a refused PARAM_SET of [(ParamInfo, raw)]: which value.  With
    bad_index the firmware names the entry; without it (E_BAD_VALUE: the gain schedule
    as it would be is unusable, no single entry to blame) the schedule's values asked
    are named, with the rule they break."""
    status = msg.status_name(reply.status)
    if reply.bad_index is not None and reply.bad_index < len(chunk):
        p, raw = chunk[reply.bad_index]
        if reply.status == Status.E_LOCKED:
            status = ("%s may not change while the cart is BALANCING (class idle: it changes what "
                      "a measurement or an output means, the flywheel's speed or a limit, and could "
                      "drop the cart) - disarm first" % p.name)
        return "the cart refused %s = %s: %s; nothing was changed" % (p.name, p.scaled(raw), status)
    named = [a for a in chunk if is_schedule_param(a[0].name)] or chunk
    values = ", ".join("%s = %s" % (p.name, p.scaled(raw)) for p, raw in named[:8])
    if len(named) > 8:
        values += " and %d more" % (len(named) - 8)
    why = ""
    if reply.status == Status.E_BAD_VALUE:
        why = (" (the gain schedule would be unusable: the used points' speeds, wheel_arm "
               "first, must rise by at least %d rpm and no gain step by more than %d raw "
               "between neighbours - docs/control.md)" % (msg.SCHED_MIN_SPAN_RPM,
                                                          msg.SCHED_MAX_GAIN_STEP))
    return "the cart refused the values %s: %s%s; nothing was changed" % (values, status, why)


REPLY_TIMEOUT = 0.1          # s, the protocol's suggested reply timeout
SAVE_TIMEOUT = 1.5           # s, for PARAM_SAVE (one EEPROM write per changed byte)
RETRIES = 3                  # resends after the first attempt
BACKLOG = 4000               # telemetry frames kept while not streaming to a reader (20 s at 200 Hz)


def _name(mtype):
    try:
        return MsgType(mtype).name
    except ValueError:
        return "request 0x%02x" % mtype


class Cart:
    """A connected cart.  Opening it performs the handshake (HELLO, STATUS).

    Cart(port, baud=250000, timeout=0.1, retries=3, link=None, progress=None)
      port, baud   the serial port; `link` may be given instead (a SerialLink)
      timeout      seconds to wait for each reply before resending
      retries      resends after the first attempt (bounded: 1 + retries tries)
      progress     callable(str) for waits worth telling a person about, or None

    Replies are the dataclasses of gyrocart.protocol.messages (Identity,
    StatusReport, Telemetry...); parameters are gyrocart.device.params.ParamInfo.
    """

    def __init__(self, port=None, baud=DEFAULT_BAUD, timeout=REPLY_TIMEOUT, retries=RETRIES,
                 link=None, progress=None):
        self.timeout = timeout
        self.retries = retries
        self.progress = progress or (lambda text: None)
        self._seq = 0
        self._rx = FrameDecoder()
        self._bytes_in = 0
        self._backlog = collections.deque(maxlen=BACKLOG)   # telemetry while waiting for replies
        self._unread = []           # decoded frames not yet looked at (after a reply)
        self.telemetry_tick_before_reply = None   # tick of the last sample before the last reply
        self._identity = None
        self._table = None
        self._uptime = None         # last uptime seen in a STATUS reply (ticks)
        self._resets = None         # sum of the reset counters in that reply
        self._connected = False     # handshake done: a BOOT frame now means a restart
        self.link = link if link is not None else SerialLink(port, baud)
        try:
            self._handshake()
        except BaseException:
            self.link.close()
            raise

    # ---- context manager -------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        """Close the port (the cart keeps running as it is)."""
        self.link.close()

    # ---- the exchange of one request -------------------------------------
    def _next_seq(self):
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    def _frames(self, wait):
        """Frames not yet looked at, else those decoded from what arrives within
        `wait` seconds (maybe none)."""
        if self._unread:
            frames, self._unread = self._unread, []
            return frames
        data = self.link.read(wait)
        self._bytes_in += len(data)
        return self._rx.feed(data) if data else []

    def _check_boot(self, frame, what):
        """A BOOT frame after the handshake: the cart restarted (DeviceReset).
        One before it is the cart having just started: not an error."""
        if frame.type == MsgType.BOOT and self._connected:
            boot = msg.parse_frame(frame)
            causes = bit_names(boot.reset_cause, RESET_CAUSE_BITS)
            raise DeviceReset("the cart restarted during %s (boot frame, reset cause: %s); values "
                              "not saved to EEPROM were lost - check with `gyrocart params`"
                              % (what, ", ".join(causes) or "none recorded"))

    def request(self, mtype, build, timeout=None, retries=None, what=None):
        """Send the request `build(seq)` (a gyrocart.protocol builder) of type
        `mtype` and return its parsed reply.

        Resends the identical frame (same SEQ) after each `timeout` without a
        matching reply, at most `retries` times; then DeviceTimeout.  Telemetry
        arriving meanwhile is kept for the stream; a status-only error reply
        (unknown type, bad length) is DeviceRefused; a BOOT frame, DeviceReset.
        Before each resend the cart's receiver is resynchronized
        (_flush_partial_frame): a busy line can swallow any request, not only the
        handshake's.
        """
        timeout = self.timeout if timeout is None else timeout
        retries = self.retries if retries is None else retries
        what = what or _name(mtype)
        seq = self._next_seq()
        frame = build(seq)
        want = mtype | msg.REPLY
        for attempt in range(1 + retries):
            if attempt:
                self._flush_partial_frame()
            self.link.write(frame)
            deadline = time.monotonic() + timeout
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                frames = self._frames(left)
                for k, f in enumerate(frames):
                    if f.type == want and f.seq == seq:
                        self._unread = frames[k + 1:] + self._unread
                        reply = msg.parse_reply(f)
                        if isinstance(reply, msg.ErrorReply):
                            raise DeviceRefused("the cart does not understand %s: %s" % (
                                what, msg.status_name(reply.status)))
                        return reply
                    if f.type == MsgType.TELEMETRY:
                        self._backlog.append(f)
                        self.telemetry_tick_before_reply = msg.parse_frame(f).tick
                    else:
                        self._check_boot(f, what)
                    # anything else is a stale reply to an earlier attempt: ignore it
            if attempt < retries:
                self.progress("no reply to %s, retrying (%d/%d)" % (what, attempt + 1, retries))
        raise DeviceTimeout("no reply to %s after %d attempts of %.0f ms (a cart that answers "
                            "late, e.g. a simulation paced below real time, needs a longer "
                            "--timeout; or a busy line: another program writing to it?)"
                            % (what, 1 + retries, timeout * 1000))

    @staticmethod
    def _ok(reply, what):
        """Raise DeviceRefused unless the reply's status is OK."""
        if reply.status != Status.OK:
            raise DeviceRefused("the cart refused %s: %s" % (what, msg.status_name(reply.status)))
        return reply

    # ---- handshake and identity -----------------------------------------
    def _handshake(self):
        self.link.discard_input()
        port, baud = self.link.port, getattr(self.link, "baud", "?")
        try:
            ident = self.request(MsgType.HELLO, msg.hello)
        except DeviceTimeout:
            if self._bytes_in:
                raise HandshakeFailed(
                    "%s: %d bytes received but no valid gyrocart frame - wrong baud rate "
                    "(tried %s) or not a gyrocart" % (port, self._bytes_in, baud)) from None
            raise HandshakeFailed("%s: no answer to HELLO - not a gyrocart, not powered, wrong "
                                  "port, or a busy line (another program writing to it?)"
                                  % port) from None
        except (ProtocolError, DeviceRefused) as exc:
            raise HandshakeFailed("%s: bad answer to HELLO (%s)" % (port, exc)) from None
        if ident.proto_version != msg.PROTO_VERSION:
            raise HandshakeFailed("%s speaks protocol version %d; this tool speaks %d" % (
                port, ident.proto_version, msg.PROTO_VERSION))
        self._identity = ident
        self.status()
        self._connected = True

    def _flush_partial_frame(self):
        """Complete whatever partial frame the cart's receiver holds.  Bytes from
        someone else on the line (a false start, kept alive by a trickle that never
        lets the receiver's idle timeout drop it) can swallow every request - the
        handshake's HELLO or any later one - as the rest of that frame; request()
        calls this before each resend.  FRAME_MAX zeros - never a sync byte - fill any partial frame up
        to its end; it fails its CRC, the receiver searches the bytes after its start
        again (finding a request among them, if one is whole) and drops the zeros."""
        self.link.write(bytes(FRAME_MAX))

    def identity(self):
        """gyrocart.protocol.messages.Identity from the handshake: fw_version,
        build_id, f_cpu, control_hz, param_count, table_hash, mcu..."""
        return self._identity

    def status(self):
        """StatusReport: state, fault, reset cause, uptime, error counters, stack free."""
        st = self._ok(self.request(MsgType.STATUS, msg.status), "STATUS")
        self._uptime = st.uptime
        self._resets = sum(st.resets.values())
        return st

    def restarted_since(self, before):
        """Whether STATUS now shows a restart since `before` = (uptime, resets):
        the uptime went back, or a reset counter went up."""
        up0, resets0 = before
        st = self.status()
        return (up0 is not None and st.uptime < up0) or (
            resets0 is not None and sum(st.resets.values()) > resets0)

    def _after_change(self, what, before):
        """Raise DeviceReset if the cart restarted since `before`."""
        if self.restarted_since(before):
            raise DeviceReset("the cart restarted during %s (uptime now %d ticks): values not "
                              "saved to EEPROM were lost; check with `gyrocart params`"
                              % (what, self._uptime))

    def _changing(self, what, func):
        """Run a request that changes the cart, then confirm it did not restart."""
        before = (self._uptime, self._resets)
        try:
            result = func()
        except DeviceTimeout:
            # Silent: either gone, or restarted and did not hear us.  Ask once more.
            try:
                self._after_change(what, before)
            except DeviceTimeout:
                raise DeviceTimeout("no reply to %s after %d attempts: the cart may or may not "
                                    "have applied it; check with `gyrocart params`"
                                    % (what, 1 + self.retries)) from None
            raise
        try:
            self._after_change(what, before)
        except DeviceTimeout:
            raise DeviceTimeout("the cart stopped answering after %s: its state is unknown"
                                % what) from None
        return result

    # ---- parameters --------------------------------------------------------
    def params(self):
        """ParamTable of the firmware's own descriptions (PARAM_DESC for ids
        0..param_count-1), fetched once per connection."""
        if self._table is None:
            infos = []
            for pid in range(self._identity.param_count):
                what = "PARAM_DESC %d" % pid
                d = self._ok(self.request(MsgType.PARAM_DESC,
                                          lambda seq, pid=pid: msg.param_desc(seq, pid),
                                          what=what), what)
                if d.id != pid:
                    raise VerifyFailed("asked for the description of %d, got %d" % (pid, d.id))
                infos.append(ParamInfo.from_desc(d))
            self._table = ParamTable(infos)
        return self._table

    def get_raw(self, infos):
        """Raw values in force for a list of ParamInfo, in that order."""
        out = []
        for i in range(0, len(infos), MAX_IDS):
            chunk = infos[i:i + MAX_IDS]
            ids = [p.id for p in chunk]
            reply = self._ok(self.request(MsgType.PARAM_GET,
                                          lambda seq: msg.param_get(seq, ids)), "PARAM_GET")
            out.extend(self._values_for(chunk, reply, "PARAM_GET"))
        return out

    @staticmethod
    def _values_for(chunk, reply, what):
        """Raw values of a ParamValues reply, checked to answer exactly `chunk`."""
        ids = [pid for pid, _ in reply.values]
        if ids != [p.id for p in chunk]:
            raise VerifyFailed("%s reply is for ids %s, asked %s" % (what, ids, [p.id for p in chunk]))
        return [msg.wire_to_raw(w, p.type) for p, (_, w) in zip(chunk, reply.values)]

    def get(self, names=None):
        """{name: scaled value} for the given names (all when None)."""
        table = self.params()
        infos = list(table) if names is None else [table.lookup(n) for n in names]
        return {p.name: p.scaled(raw) for p, raw in zip(infos, self.get_raw(infos))}

    def set(self, values):
        """Apply {name: scaled value or text} atomically; returns {name: value in force}.

        Every name and value is checked against the firmware's description
        first (ParameterError, nothing sent).  Up to 31 parameters go in one
        PARAM_SET, which the firmware applies as a whole or not at all; more
        are sent in several frames and, if a later one fails, the earlier ones
        are put back.  The reply is compared with what was asked (VerifyFailed).
        """
        assigns = self.params().raw_assignments(values)
        if not assigns:
            return {}
        return self._changing("set", lambda: self._set_raw(assigns))

    def set_raw(self, assigns):
        """Like set() for [(ParamInfo, raw)] already validated by the table."""
        return self._changing("set", lambda: self._set_raw(assigns))

    def _set_raw(self, assigns):
        if len(assigns) > MAX_IDS:
            assigns = schedule_first(assigns)
        done = []                     # (info, old raw) of chunks already applied
        old = self.get_raw([p for p, _ in assigns]) if len(assigns) > MAX_IDS else None
        try:
            for i in range(0, len(assigns), MAX_IDS):
                chunk = assigns[i:i + MAX_IDS]
                self._set_chunk(chunk)
                if old is not None:
                    done.extend(zip([p for p, _ in chunk], old[i:i + MAX_IDS]))
        except DeviceError:
            if done:
                self._set_chunk(done)   # put back what was applied
            raise
        return {p.name: p.scaled(raw) for p, raw in assigns}

    def _set_chunk(self, chunk):
        entries = [(p.id, raw) for p, raw in chunk]
        reply = self.request(MsgType.PARAM_SET, lambda seq: msg.param_set(seq, entries))
        if reply.status != Status.OK:
            raise DeviceRefused(refusal(chunk, reply))
        got = self._values_for([p for p, _ in chunk], reply, "PARAM_SET")
        wrong = [(p, raw, g) for (p, raw), g in zip(chunk, got) if raw != g]
        if wrong:
            raise VerifyFailed("the cart acknowledged other values than asked: " + ", ".join(
                "%s asked %s got %s" % (p.name, p.scaled(r), p.scaled(g)) for p, r, g in wrong))

    def save(self):
        """Write the parameters in force to the EEPROM; returns the StorageResult
        (slot 0 = A, 1 = B; seq of the new record)."""
        self.progress("saving parameters to EEPROM...")
        return self._changing("save", lambda: self._ok(self.request(
            MsgType.PARAM_SAVE, msg.param_save, timeout=max(SAVE_TIMEOUT, self.timeout)),
            "PARAM_SAVE"))

    @staticmethod
    def _whole_set_ok(reply, what, values):
        """_ok for a request applying a whole parameter set (LOAD, DEFAULTS): the
        firmware refuses one that would change a parameter of class idle while
        BALANCING (E_LOCKED) - said so, as for PARAM_SET."""
        if reply.status == Status.E_LOCKED:
            raise DeviceRefused(
                "the cart refused %s: %s would change parameters of class idle (signs, geometry, "
                "the flywheel's speed, limits) while the cart is BALANCING, which could drop the "
                "cart - disarm first; nothing was changed" % (what, values))
        return Cart._ok(reply, what)

    def load(self):
        """Apply the newest valid EEPROM record; returns the StorageResult."""
        return self._changing("load", lambda: self._whole_set_ok(self.request(
            MsgType.PARAM_LOAD, msg.param_load), "PARAM_LOAD", "the EEPROM record's values"))

    def defaults(self):
        """Apply every parameter's default (the EEPROM is not touched)."""
        return self._changing("defaults", lambda: self._whole_set_ok(self.request(
            MsgType.PARAM_DEFAULTS, msg.param_defaults), "PARAM_DEFAULTS", "the defaults"))

    # ---- state machine -----------------------------------------------------
    def _arm_request(self, mtype, build, what):
        def run():
            r = self.request(mtype, build, what=what)
            if r.status != Status.OK:
                raise DeviceRefused("the cart refused %s in state %s: %s" % (
                    what, state_name(r.state), reason_text(r.reason)))
            return r.state
        return self._changing(what.lower(), run)

    def arm(self):
        """Ask the controller to arm; returns the state after it."""
        return self._arm_request(MsgType.ARM, msg.arm, "ARM")

    def disarm(self):
        """Ask the controller to disarm; returns the state after it."""
        return self._arm_request(MsgType.DISARM, msg.disarm, "DISARM")

    def clear_fault(self):
        """Clear a latched fault; returns the state after it."""
        return self._arm_request(MsgType.CLEAR_FAULT, msg.clear_fault, "CLEAR_FAULT")

    def motor_test(self, duty, ms):
        """Bring-up: pulse the gimbal motor at `duty` (signed, in the control law's
        sense: the firmware applies gmotor_sign) for `ms` ms, ended by the firmware
        itself; duty 0 stops a running pulse.  Only outside BALANCING/FALLEN/FAULT
        (DeviceRefused with the firmware's reason otherwise); |duty| <=
        MOTOR_TEST_DUTY_MAX, 1 <= ms <= MOTOR_TEST_MS_MAX.  Returns the state."""
        if duty and not (abs(duty) <= msg.MOTOR_TEST_DUTY_MAX and 1 <= ms <= msg.MOTOR_TEST_MS_MAX):
            raise ParameterError("motor test: |duty| must be <= %d and ms 1..%d (got %d, %d)" % (
                msg.MOTOR_TEST_DUTY_MAX, msg.MOTOR_TEST_MS_MAX, duty, ms))
        return self._arm_request(MsgType.MOTOR_TEST, lambda seq: msg.motor_test(seq, duty, ms),
                                 "MOTOR_TEST")

    # ---- capture (docs/protocol.md, "Capture") ---------------------------------
    def capture_start(self, mask, decimate, records):
        """Start recording `records` records of the channels in `mask` (bit k:
        messages.CAPTURE_CHANNELS[k]), one every `decimate` ticks, from the next tick
        on; returns the CaptureStatus.  DeviceRefused (one line: what and why) if the
        firmware refuses it: a capture already running (E_BUSY), or a mask, decimation
        or length it cannot take (E_BAD_VALUE: more records than capacity / channels)."""
        r = self.request(MsgType.CAPTURE, lambda seq: msg.capture(seq, mask, decimate, records))
        if r.status == Status.E_BUSY:
            raise DeviceRefused("the cart refused CAPTURE: a capture is already recording "
                                "(stop it first)")
        if r.status != Status.OK:
            raise DeviceRefused(
                "the cart refused CAPTURE of %d records of mask 0x%02x every %d ticks: %s "
                "(the buffer holds %d values: records x channels must fit; decimate 1..255)"
                % (records, mask, decimate, msg.status_name(r.status), r.capacity))
        return r

    def capture_stop(self):
        """End a running capture now (what it took stays readable); CaptureStatus."""
        return self._ok(self.request(MsgType.CAPTURE, lambda seq: msg.capture(seq, 0, 0, 0)),
                        "CAPTURE (stop)")

    def capture_status(self):
        """CaptureStatus: state (messages.CAPTURE_IDLE/RUNNING/DONE), mask, decimate,
        records asked, count taken, first_tick, capacity (i16 values)."""
        return self._ok(self.request(MsgType.CAPTURE_STATUS, msg.capture_status), "CAPTURE_STATUS")

    def capture_values(self, n):
        """The first `n` captured i16 values of a capture that is not recording, read
        in chunks (CAPTURE_READ)."""
        out = []
        while len(out) < n:
            first = len(out)
            r = self.request(MsgType.CAPTURE_READ, lambda seq: msg.capture_read(seq, first),
                             what="CAPTURE_READ %d" % first)
            if r.status != Status.OK or r.first != first or not r.values:
                raise DeviceRefused("the cart refused CAPTURE_READ at value %d of %d: %s" % (
                    first, n, "no values" if r.status == Status.OK else msg.status_name(r.status)))
            out.extend(r.values)
        return out[:n]

    # ---- telemetry ------------------------------------------------------------
    def telemetry_rate(self, hz):
        """Start (1..telem_max_hz) or stop (0) the telemetry stream; returns the
        period in ticks now in force."""
        r = self.request(MsgType.TELEM_RATE, lambda seq: msg.telem_rate(seq, hz))
        return self._ok(r, "TELEM_RATE %d" % hz).period

    def stream(self, rate_hz=100):
        """A TelemetryStream context: starts the stream, stops it on exit."""
        top = self._identity.telem_max_hz
        if not 1 <= rate_hz <= top:
            raise ParameterError("telemetry rate must be 1..%d Hz" % top)
        return TelemetryStream(self, rate_hz)

    def drop_stale_telemetry(self):
        """Forget the telemetry kept while requests waited for their replies: called
        right after a new stream's TELEM_RATE reply, it drops every frame sent before
        that reply.  That covers the frames held from before the request too: a
        request reads the frames not yet looked at (_unread) first, so their
        telemetry is in the backlog by the time its reply is found.  What came after
        the reply (in _unread again) is the new stream's and stays."""
        self._backlog.clear()

    def _telemetry_frames(self, wait):
        """Telemetry samples from the backlog and what arrives within `wait` s."""
        frames = list(self._backlog) + self._frames(wait)
        self._backlog.clear()
        out = []
        for f in frames:
            if f.type == MsgType.TELEMETRY:
                out.append(msg.parse_frame(f))
            else:
                self._check_boot(f, "the stream")
        return out
