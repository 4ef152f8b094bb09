"""The harness in this process: hil/build/libgyrocart-hil.so through ctypes.

    h = InProcessHarness(elf, eeprom=..., watch=[...], binary=...)   # as harness.Harness
    out = h.step(16000, tilt=[...], ...)

The library is the same harness code as the gyrocart-hil program (hil/hil_*.c, built a
second time as a shared library, its API in hil/hil_lib.h), speaking the same wire format (docs/hil.md): each
request goes to hil_lib_step() as bytes and its reply comes back as bytes, so the
packing and parsing are harness.Harness's own.  What it saves is the exchange between
two processes: a pipe write and read each way and two process switches per step,
measured at ~30 us per 1 ms step on each side on the 2-core VM (`make bench`), more
than the simulated MCU itself costs.

The harness keeps its state in C globals, so each instance loads a private copy of the
library (copied to a temporary file, dlopen'ed, unlinked) and unloads it on close: any
number of instances, one after the other or at once, each starting from power-up.
A bad request raises HarnessError with the harness's message and ends the instance,
as the program would exit; its EEPROM file is saved as the program saves it.
"""

import ctypes
import os
import shutil
import tempfile

from .harness import Harness, HarnessError, HELLO, PROTO_VERSION, harness_argv

LIB_NAME = "libgyrocart-hil.so"


def library_path(binary=None):
    """The shared library next to the harness program (hil/build)."""
    from .harness import default_harness_path
    return os.path.join(os.path.dirname(binary or default_harness_path()), LIB_NAME)


def available(binary=None):
    return os.path.isfile(library_path(binary))


class _Requests:
    """Harness.step writes the request here; the reply is read back with _read."""

    def __init__(self, owner):
        self.owner = owner

    def write(self, data):
        self.owner._exchange(data)


class InProcessHarness(Harness):
    def __init__(self, elf, eeprom=None, watch=(), pin=None, binary=None, extra=(), log=None):
        path = library_path(binary)
        if not os.path.isfile(path):
            raise HarnessError("%s: no in-process harness (build it with `make hil`)" % path)
        from ..errors import InputFileError
        if not os.path.isfile(elf):
            raise InputFileError("%s: no firmware ELF (build it with `make firmware`)" % elf)
        argv = harness_argv("gyrocart-hil", elf, eeprom, watch, log, extra)
        self.elf = str(elf)
        self.watch = list(watch)
        self.watch_len = sum(length for _, length in watch)
        self.cpu = None              # same process: nothing to pin
        self._closed = True
        fd, tmp = tempfile.mkstemp(prefix="gyrocart-hil-", suffix=".so")
        os.close(fd)
        try:
            shutil.copyfile(path, tmp)
            self._lib = ctypes.CDLL(tmp, mode=os.RTLD_LOCAL)
        finally:
            os.unlink(tmp)           # the mapping stays; nothing is left on disk
        lib = self._lib
        u8pp = ctypes.POINTER(ctypes.POINTER(ctypes.c_uint8))
        lib.hil_lib_open.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_char_p), u8pp,
                                     ctypes.POINTER(ctypes.c_size_t)]
        lib.hil_lib_step.argtypes = [ctypes.c_char_p, ctypes.c_size_t, u8pp, ctypes.POINTER(ctypes.c_size_t)]
        lib.hil_lib_error.restype = ctypes.c_char_p
        self._argv = (ctypes.c_char_p * (len(argv) + 1))(*[a.encode() for a in argv], None)
        self._rp = ctypes.POINTER(ctypes.c_uint8)()
        self._rn = ctypes.c_size_t()
        self._rpp, self._rnp = ctypes.byref(self._rp), ctypes.byref(self._rn)
        self._step = lib.hil_lib_step
        if lib.hil_lib_open(len(argv), self._argv, self._rpp, self._rnp) != 0:
            msg = self._error()
            self._unload()
            raise HarnessError("gyrocart-hil: %s" % msg)
        self._closed = False
        hello = ctypes.string_at(self._rp, self._rn.value)
        magic, version, self.f_cpu, wlen, _ = HELLO.unpack(hello)
        if magic != b"GCH1" or version != PROTO_VERSION or wlen != self.watch_len:
            self.close()
            raise HarnessError("%s: unexpected hello %r" % (path, hello))
        self._in = _Requests(self)
        self._reply = b""
        self._pos = 0
        self._shapes = {}
        self.cycle = 0
        self.ideal = 0

    def _error(self):
        return self._lib.hil_lib_error().decode(errors="replace")

    def _exchange(self, data):
        if self._closed:
            raise HarnessError("the in-process harness is closed")
        rc = self._step(data, len(data), self._rpp, self._rnp)
        if rc < 0:
            msg = self._error()
            self.close()
            raise HarnessError("harness ended: gyrocart-hil: %s" % msg)
        self._reply = ctypes.string_at(self._rp, self._rn.value)
        self._pos = 0

    def _read(self, n, what):
        buf = self._reply[self._pos:self._pos + n]
        if len(buf) < n:
            raise HarnessError("harness ended while sending the %s" % what)
        self._pos += n
        return buf

    def _unload(self):
        import _ctypes
        lib, self._lib = self._lib, None
        if lib is not None:
            _ctypes.dlclose(lib._handle)

    def close(self):
        """Save the EEPROM (as QUIT does) and unload this instance's copy."""
        if self._lib is None:
            return
        if not self._closed:
            self._closed = True
            self._lib.hil_lib_close()
        self._unload()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
