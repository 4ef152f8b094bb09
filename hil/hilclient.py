"""Python side of the HIL harness's lockstep protocol (hil/hil_proto.h, docs/hil.md).

    with Hil(elf, eeprom="ee.bin", watch=[(addr, n)]) as h:
        r = h.step(16000, tilt=[(16000, 3.0)], uart=[(0, 0x41)])
        r.pins, r.gimbal_high, r.uart, r.watch ...

Also: symbol addresses of the firmware ELF (`symbols(elf)`), for --watch/pokes.
"""

import collections
import os
import subprocess
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HIL_BIN = os.path.join(ROOT, "hil", "build", "gyrocart-hil")

# The wire format (hil/hil_proto.h) is written down once on the Python side, in
# the package's harness client; this test-and-bench client shares it.
from gyrocart.hil.harness import (  # noqa: E402,F401
    HELLO, LVL_GIMBAL_THERMAL, LVL_WHEEL_THERMAL, OUT_RESET, OUT_STOPPED, PIN_GIMBAL_BRAKE,
    PIN_GIMBAL_DIR, PIN_STATUS_LED, PIN_WHEEL_BRAKE, PIN_WHEEL_DIR, POKE, SAMPLE, STEP_HDR,
    STEP_OUT, PROTO_VERSION)
from gyrocart.hil.harness import UART_BYTE as UBYTE  # noqa: E402
# The ELF's RAM symbols, {name: (data_address, size)}: read once, by the package.
from gyrocart.hil.symbols import data_symbols as symbols  # noqa: E402,F401

StepResult = collections.namedtuple(
    "StepResult",
    "alive cycle resets flags pins pwm_top gimbal_high wheel_high "
    "gimbal_high_sum wheel_high_sum n_duty_samples uart watch")


class HilError(RuntimeError):
    pass


def m128_header(_found=[]):
    """avr-libc's ATmega128 register header (avr/iom128.h), where the AVR compiler finds it
    on this machine: the header <avr/io.h> includes for -mmcu=atmega128."""
    import re
    if not _found:
        dep = subprocess.run(["avr-gcc", "-mmcu=atmega128", "-M", "-x", "c", "-"],
                             input="#include <avr/io.h>\n", capture_output=True, text=True)
        paths = [p for p in re.split(r"[\s\\]+", dep.stdout) if p.endswith("/avr/iom128.h")]
        if dep.returncode or not paths:
            raise HilError("avr-gcc finds no avr/iom128.h (avr-libc; make deps): %s" % dep.stderr.strip())
        _found.append(paths[0])
    return _found[0]


def io_register(elf, name):
    """Data-space address of an ATmega128 I/O register, as the ELF's debug information
    gives it (avr-libc's device start-up file describes the registers)."""
    from gyrocart.hil.layouts import load
    return load(elf).address(name)


class Hil:
    def __init__(self, elf, eeprom=None, watch=(), extra_args=(), binary=HIL_BIN):
        args = [binary]
        if eeprom is not None:
            args += ["--eeprom", str(eeprom)]
        for addr, n in watch:
            args += ["--watch", "%d:%d" % (addr, n)]
        args += list(extra_args) + [str(elf)]
        self.elf = str(elf)
        self.watch = list(watch)
        # stderr to a file, not a pipe: a chatty simavr must not fill a pipe nobody reads
        # while the lockstep waits on stdout.
        self._err = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self._err)
        magic, version, self.f_cpu, self.watch_len, _ = HELLO.unpack(self._read(HELLO.size))
        if magic != b"GCH1" or version != PROTO_VERSION:
            raise HilError("bad hello %r version %d" % (magic, version))

    def _read(self, n):
        data = self.proc.stdout.read(n)
        if len(data) != n:
            self.proc.wait(timeout=30)
            raise HilError("harness ended early (exit %s): %s" % (self.proc.returncode, self.stderr().strip()))
        return data

    def stderr(self):
        """Everything the harness wrote to stderr so far."""
        self._err.seek(0)
        return self._err.read().decode(errors="replace")

    def step(self, cycles, tilt=(), gimbal=(), wheel=(), uart=(), pokes=(),
             adc_mv=(0, 0), levels=LVL_GIMBAL_THERMAL | LVL_WHEEL_THERMAL):
        """One lockstep step.  tilt/gimbal/wheel: [(offset, position)], uart: [(offset, byte)],
        pokes: [(data_address, value)]."""
        msg = [STEP_HDR.pack(b"STEP", cycles, adc_mv[0], adc_mv[1], levels,
                             len(tilt), len(gimbal), len(wheel), len(uart), len(pokes))]
        for seq in (tilt, gimbal, wheel):
            msg += [SAMPLE.pack(int(o), float(p)) for o, p in seq]
        msg += [UBYTE.pack(int(o), int(b)) for o, b in uart]
        msg += [POKE.pack(int(a), int(v)) for a, v in pokes]
        self.proc.stdin.write(b"".join(msg))
        self.proc.stdin.flush()
        f = STEP_OUT.unpack(self._read(STEP_OUT.size))
        n_uart = f[11]
        raw = self._read(UBYTE.size * n_uart)
        out_uart = [UBYTE.unpack_from(raw, i * UBYTE.size) for i in range(n_uart)]
        watch_raw = self._read(self.watch_len)
        watch, pos = [], 0
        for _, n in self.watch:
            watch.append(watch_raw[pos:pos + n])
            pos += n
        return StepResult(f[0] == b"DONE", f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8],
                          f[9], f[10], out_uart, watch)

    def close(self):
        """QUIT (the harness saves the EEPROM) and wait for it."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write(STEP_HDR.pack(b"QUIT", 0, 0, 0, 0, 0, 0, 0, 0, 0))
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
        rc = self.proc.wait(timeout=30)
        err = self.stderr()
        self.proc.stdout.close()
        self._err.close()
        if rc != 0:
            raise HilError("harness exit %d: %s" % (rc, err.strip()))
        return err

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if exc[0] is None:
            self.close()
        else:
            self.proc.kill()
            self.proc.wait()
            self._err.close()
