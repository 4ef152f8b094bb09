"""The C harness (hil/build/gyrocart-hil) as a Python object: one process, two pipes.

    with Harness(elf, eeprom="sim.eeprom", watch=[(0x151, 4)]) as h:
        out = h.step(16000, tilt=[(0, 40.0), (16000, 41.5)], gimbal=..., wheel=...)
        out.cycle, out.pins, out.gimbal_high, out.uart, out.watch

The wire format is hil/hil_proto.h (protocol version 2): packed little-endian
structs, a request on the harness's stdin and a reply on its stdout per step.
This module only moves bytes; what they mean for the cart is coupling.py.

Why a separate process and pipes (not simavr in-process): the harness already
is one, and measured on this 2-core VM the exchange costs ~10 us when both
processes share one CPU (docs/sim.md, "Speed"); waking the other vCPU costs
~90 us.  So by default both are pinned to the same CPU (`pin`).
"""

import os
import struct
import subprocess
import tempfile
from collections import namedtuple

from ..errors import GyrocartError, InputFileError

PROTO_VERSION = 2
HELLO = struct.Struct("<4sIIHH")
STEP_HDR = struct.Struct("<4sIHHBBBBHH")
SAMPLE = struct.Struct("<Id")
UART_BYTE = struct.Struct("<IB")
POKE = struct.Struct("<HB")
STEP_OUT = struct.Struct("<4sQIBBHHHIIHHBBIIIHBB")

LVL_GIMBAL_THERMAL = 0x01
LVL_WHEEL_THERMAL = 0x02
LVL_INDEX_GLITCH = 0x04
LVL_BROWNOUT = 0x08
OUT_RESET = 0x01
OUT_STOPPED = 0x02
PIN_GIMBAL_DIR = 0x01
PIN_GIMBAL_BRAKE = 0x02
PIN_WHEEL_DIR = 0x04
PIN_WHEEL_BRAKE = 0x08
PIN_STATUS_LED = 0x10
PIN_GIMBAL_PWM = 0x20        # in StepOut.undriven / floating only
PIN_WHEEL_PWM = 0x40
MAX_SAMPLES = 255        # per channel per step (u8 counts in the header)

_StepOut = namedtuple("StepOut", "dead cycle resets flags pins pwm_top gimbal_high wheel_high "
                                 "gimbal_high_sum wheel_high_sum n_duty_samples uart watch "
                                 "undriven floating reset_offset hold_left gimbal_min_gap gimbal_edges "
                                 "illegal_tilt illegal_gimbal", defaults=(0, 0, 0, 0, 0xFFFFFFFF, 0, 0, 0))


class StepOut(_StepOut):
    """One step's reply.  watch: the watched bytes, in the order asked (split_watch)."""
    __slots__ = ()

    @property
    def alive(self):
        """The MCU still runs (the reply's magic is DONE, not DEAD)."""
        return not self.dead


def split_watch(watch_bytes, watch):
    """The watched bytes of a reply, one bytes object per (address, length) of `watch`."""
    out, pos = [], 0
    for _, n in watch:
        out.append(watch_bytes[pos:pos + n])
        pos += n
    return out



def harness_argv(program, elf, eeprom=None, watch=(), log=None, extra=()):
    """gyrocart-hil's command line (docs/hil.md), for the program and the in-process
    library alike."""
    argv = [str(program)]
    if eeprom:
        argv += ["--eeprom", str(eeprom)]
    for addr, length in watch:
        argv += ["--watch", "0x%x:%d" % (addr, length)]
    if log:
        argv += ["--log", str(log)]
    return argv + list(extra) + [str(elf)]

class HarnessError(GyrocartError):
    """The harness process failed or broke the protocol."""


def default_harness_path(root=None):
    """hil/build/gyrocart-hil in the source tree (or $GYROCART_HIL)."""
    if os.environ.get("GYROCART_HIL"):
        return os.environ["GYROCART_HIL"]
    return os.path.join(root or repo_root(), "hil", "build", "gyrocart-hil")


def repo_root():
    # host/gyrocart/hil/harness.py -> the repository
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


def _idle_ticks():
    """{cpu: idle + iowait jiffies} from /proc/stat."""
    out = {}
    with open("/proc/stat") as f:
        for line in f:
            if line.startswith("cpu") and line[3].isdigit():
                parts = line.split()
                out[int(parts[0][3:])] = int(parts[4]) + int(parts[5])
    return out


def pick_cpu(sample_s=0.05):
    """The CPU both processes share: the idlest allowed one over a short sample (other
    work on the machine would otherwise halve the speed of a run pinned beside it)."""
    import time
    cpus = sorted(os.sched_getaffinity(0))
    try:
        a = _idle_ticks()
        time.sleep(sample_s)
        b = _idle_ticks()
        return max(cpus, key=lambda c: (b.get(c, 0) - a.get(c, 0), -c))
    except (OSError, ValueError, IndexError):
        return cpus[os.getpid() % len(cpus)]


class Harness:
    """A running gyrocart-hil in lockstep mode.

    elf       firmware ELF; eeprom: image file (loaded if present, saved at exit) or None
    watch     [(data_address, length), ...] returned with every reply, in order
    pin       True: run this process and the harness on one CPU (see module doc); an int: that CPU
    binary    path of gyrocart-hil (default: hil/build/gyrocart-hil or $GYROCART_HIL)
    extra     further command-line options for the harness (e.g. ["--duty-sample", "0"])

    The harness's stderr goes to a temporary file, not a pipe: a chatty harness (simavr's
    messages, --log) never blocks on a pipe nobody reads while this side waits for its
    reply; stderr() reads it.
    """

    def __init__(self, elf, eeprom=None, watch=(), pin=True, binary=None, extra=(), log=None):
        binary = binary or default_harness_path()
        if not os.path.isfile(binary):
            raise InputFileError("%s: no HIL harness (build it with `make hil`)" % binary)
        if not os.path.isfile(elf):
            raise InputFileError("%s: no firmware ELF (build it with `make firmware`)" % elf)
        argv = harness_argv(binary, elf, eeprom, watch, log, extra)
        self.elf = str(elf)       # the firmware it runs (its registers' addresses: layouts.py)
        self.watch = list(watch)
        self.watch_len = sum(length for _, length in watch)
        self.cpu = None
        if pin is not False and pin is not None:
            self.cpu = pick_cpu() if pin is True else int(pin)
            self._saved_affinity = os.sched_getaffinity(0)
            os.sched_setaffinity(0, {self.cpu})
        # The harness inherits the affinity at fork; stdin/stdout carry the protocol.  Its
        # own session keeps a terminal's Ctrl-C away from it: this process ends it with QUIT
        # (saving the EEPROM), and if this process dies the harness reads EOF and ends too.
        self._err = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self._err, bufsize=0, start_new_session=True)
        self._in = self.proc.stdin
        self._out = self.proc.stdout
        self._closed = False
        self._err_text = ""
        hello = self._read(HELLO.size, "hello")
        magic, version, self.f_cpu, wlen, _ = HELLO.unpack(hello)
        if magic != b"GCH1" or version != PROTO_VERSION:
            self.close()
            raise HarnessError("%s speaks %r version %d, expected GCH1 version %d"
                               % (binary, magic, version, PROTO_VERSION))
        if wlen != self.watch_len:
            self.close()
            raise HarnessError("harness watches %d bytes, asked for %d" % (wlen, self.watch_len))
        self._shapes = {}
        self.cycle = 0
        self.ideal = 0      # the ideal timeline: sum of requested lengths (docs/hil.md)

    # ---- plumbing ----
    def _read(self, n, what):
        buf = self._out.read(n)
        if buf is None or len(buf) < n:
            # read() on an unbuffered pipe may return short: loop until EOF
            parts = [buf or b""]
            got = len(parts[0])
            while got < n:
                more = self._out.read(n - got)
                if not more:
                    raise HarnessError("harness ended while sending the %s: %s" % (what, self._stderr()))
                parts.append(more)
                got += len(more)
            buf = b"".join(parts)
        return buf

    def _stderr(self):
        """The last line the harness wrote to stderr (it has ended or is killed)."""
        try:
            self.proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        err = self.stderr().strip()
        return err.splitlines()[-1] if err else "exit status %s" % self.proc.returncode

    def stderr(self):
        """Everything the harness wrote to stderr so far."""
        self._err.seek(0)
        return self._err.read().decode(errors="replace")

    # ---- one step ----
    def step(self, cycles, tilt=(), gimbal=(), wheel=(), uart=(), pokes=(), levels=0x03, adc_mv=(0, 0)):
        """Run the MCU for `cycles` cycles.

        tilt, gimbal: [(offset, position in x4 counts)], wheel: [(offset, position in pulses)];
        the harness moves each encoder linearly between the points and times every edge.
        uart: [(offset, byte)] injected at the earliest free slot from offset on.
        pokes: [(data_address, value)] written before the step (fault injection).
        levels: LVL_* thermal-flag pin levels (1 = no warning), LVL_INDEX_GLITCH (a glitch on the
        index line in the middle of the step); adc_mv: (gimbal, wheel) sense mV.
        """
        if len(tilt) > MAX_SAMPLES or len(gimbal) > MAX_SAMPLES or len(wheel) > MAX_SAMPLES:
            raise ValueError("at most %d samples per channel per step" % MAX_SAMPLES)
        nt, ng, nw, nu, npk = len(tilt), len(gimbal), len(wheel), len(uart), len(pokes)
        # One struct per request shape (they repeat every step): a single pack call.
        key = (nt, ng, nw, nu, npk)
        st = self._shapes.get(key)
        if st is None:
            st = struct.Struct("<4sIHHBBBBHH" + "Id" * (nt + ng + nw) + "IB" * nu + "HB" * npk)
            self._shapes[key] = st
        flat = [b"STEP", cycles, adc_mv[0], adc_mv[1], levels, nt, ng, nw, nu, npk]
        for chan in (tilt, gimbal, wheel, uart, pokes):
            for a, b in chan:
                flat.append(a)
                flat.append(b)
        data = st.pack(*flat)
        try:
            self._in.write(data)
        except BrokenPipeError:
            raise HarnessError("harness ended: %s" % self._stderr()) from None
        head = self._read(STEP_OUT.size, "reply")
        (magic, cycle, resets, flags, pins, top, gh, wh, ghs, whs, nds, nu, und, flo, roff,
         hold, gap, gedges, ill_t, ill_g) = STEP_OUT.unpack(head)
        if magic not in (b"DONE", b"DEAD"):
            raise HarnessError("bad reply magic %r" % magic)
        rx = ()
        if nu:
            raw = self._read(nu * UART_BYTE.size, "UART bytes")
            rx = [UART_BYTE.unpack_from(raw, i * UART_BYTE.size) for i in range(nu)]
        watch = self._read(self.watch_len, "watched memory") if self.watch_len else b""
        self.cycle = cycle
        self.ideal += cycles
        return StepOut(magic == b"DEAD", cycle, resets, flags, pins, top, gh, wh, ghs, whs, nds, rx, watch,
                       und, flo, roff, hold, gap, gedges, ill_t, ill_g)

    # ---- ending ----
    def close(self, check=False):
        """Ask the harness to save its EEPROM and end; wait for it (never leaves it behind).
        Returns what it wrote to stderr; check: HarnessError if its exit status is not 0."""
        if self._closed:
            return self._err_text
        self._closed = True
        try:
            self._in.write(STEP_HDR.pack(b"QUIT", 1, 0, 0, 0, 0, 0, 0, 0, 0))
            self._in.close()
        except (BrokenPipeError, ValueError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.proc.stdout.close()
        self._err_text = self.stderr()
        self._err.close()
        if self.cpu is not None:
            try:
                os.sched_setaffinity(0, self._saved_affinity)
            except OSError:
                pass
        if check and self.proc.returncode != 0:
            raise HarnessError("harness exit status %d: %s" % (self.proc.returncode, self._err_text.strip()))
        return self._err_text

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
