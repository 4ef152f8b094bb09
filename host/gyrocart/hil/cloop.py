"""The per-millisecond loop in C (hil/hil_lib.h, hil_lib_loop) from Python: its structs,
a plant handed to it, and one chunk of steps run and read back as numpy arrays.

    loop = CLoop(harness, cfg)              # an inproc.InProcessHarness, a LoopConfig
    rec, n, why = loop.run(plant, state, max_steps, z)

The loop takes its plant through a table of C functions (struct hil_plant): the
generated C plant's, or, through ctypes callbacks, any Python object with the runner's
plant interface (PythonPlant: slow, for the tests that hold the loop to the runner's
own steps bit for bit).
"""

import ctypes as C

import numpy as np

F_CPU = 16_000_000

STOP_DONE, STOP_EVENT, STOP_GROUND, STOP_MONITOR, STOP_FULL = range(5)
STOP_NAMES = ("done", "event", "ground", "monitor", "full")


class PlantView(C.Structure):
    _fields_ = [(n, C.c_double) for n in ("phi", "alpha", "phidot", "alphadot", "Omega", "theta", "tilt")] + [
        ("p0", C.c_double * 4), ("v0", C.c_double * 4), ("p1", C.c_double * 4), ("v1", C.c_double * 4),
        ("dt", C.c_double), ("i_gimbal", C.c_double), ("i_wheel", C.c_double)]


STEP_FN = C.CFUNCTYPE(None, C.c_void_p, C.c_double, C.c_int, C.c_double, C.c_int, C.c_double, C.c_double)
VIEW_FN = C.CFUNCTYPE(None, C.c_void_p, C.POINTER(PlantView))
CURRENT_FN = C.CFUNCTYPE(C.c_double, C.c_void_p, C.c_int, C.c_double, C.c_int)
CTX_FN = C.CFUNCTYPE(None, C.c_void_p)


class PlantIf(C.Structure):
    _fields_ = [("ctx", C.c_void_p), ("step", STEP_FN), ("view", VIEW_FN), ("current", CURRENT_FN),
                ("save", CTX_FN), ("restore", CTX_FN)]


class LoopConfig(C.Structure):
    _fields_ = [("cycles", C.c_uint32), ("n_sub", C.c_uint32), ("origin", C.c_uint64)] + [
        (n, C.c_double) for n in ("k_tilt", "s_tilt", "off_tilt", "k_gimbal", "s_gimbal", "off_gimbal",
                                  "k_tach", "theta_base", "noise_tilt", "noise_gimbal")] + [
        ("rev_gimbal_motor", C.c_int32), ("rev_wheel_motor", C.c_int32)] + [
        (n, C.c_double) for n in ("ground", "sense_mv_per_a", "supply_at", "supply_to", "supply_ramp",
                                  "t_ambient", "t_shutdown", "i_limit", "mon_kp", "mon_a",
                                  "emf_g", "emf_w", "kg", "kw")]


class LoopState(C.Structure):
    _fields_ = [("gimbal_duty", C.c_double), ("wheel_duty", C.c_double),
                ("gimbal_brake", C.c_int32), ("wheel_brake", C.c_int32),
                ("temp", C.c_double * 2), ("quiet", C.c_double * 4),
                ("jump_tilt", C.c_double), ("jump_gimbal", C.c_double), ("F_d", C.c_double),
                ("levels", C.c_uint8)]


# the recorded columns: (name, numpy dtype), in struct hil_loop_rec's order
REC_COLUMNS = (("cycle", np.uint64),) + tuple((n, np.float64) for n in (
    "phi", "tilt", "alpha", "phidot", "alphadot", "Omega", "gimbal_duty", "wheel_duty")) + (
    ("gimbal_brake", np.uint8), ("wheel_brake", np.uint8), ("tilt_pos", np.float64),
    ("gimbal_pos", np.float64), ("pins", np.uint8), ("flags", np.uint8), ("floating", np.uint8),
    ("illegal_gimbal", np.uint8), ("resets", np.uint32), ("hold_left", np.uint32),
    ("gimbal_min_gap", np.uint32), ("reset_offset", np.uint32), ("gimbal_edges", np.uint16),
    ("n_uart", np.uint16))
_CT = {np.uint64: C.c_uint64, np.float64: C.c_double, np.uint8: C.c_uint8, np.uint32: C.c_uint32,
       np.uint16: C.c_uint16}


class LoopRec(C.Structure):
    _fields_ = [(n, C.POINTER(_CT[t])) for n, t in REC_COLUMNS] + [
        ("watch", C.POINTER(C.c_uint8)), ("uart", C.POINTER(C.c_uint8)), ("uart_cap", C.c_size_t)]


class Recording:
    """Preallocated arrays for up to `capacity` steps (reused chunk after chunk)."""

    UART_PER_STEP = 64           # bytes a step may send before the loop stops early

    def __init__(self, capacity, watch_len):
        self.capacity = capacity
        self.cols = {n: np.zeros(capacity, dtype=t) for n, t in REC_COLUMNS}
        self.watch = np.zeros(max(1, capacity * watch_len), dtype=np.uint8)
        self.watch_len = watch_len
        self.uart = np.zeros(0xFFFF + capacity * self.UART_PER_STEP, dtype=np.uint8)
        self.rec = LoopRec(*[self.cols[n].ctypes.data_as(C.POINTER(_CT[t])) for n, t in REC_COLUMNS],
                           self.watch.ctypes.data_as(C.POINTER(C.c_uint8)),
                           self.uart.ctypes.data_as(C.POINTER(C.c_uint8)), len(self.uart))


class PythonPlant:
    """A Python plant (the runner's interface: step, interpolate's p0/v0/p1/v1/_dt,
    i_gimbal, i_wheel, _current) behind struct hil_plant, through ctypes callbacks."""

    def __init__(self, plant, kg, kw):
        self.plant = plant
        self._kg, self._kw = kg, kw
        self._saved = None
        self.table = PlantIf(None, STEP_FN(self._step), VIEW_FN(self._view), CURRENT_FN(self._current),
                             CTX_FN(self._save), CTX_FN(self._restore))

    def _step(self, ctx, gd, gb, wd, wb, F_d, dt):
        self.plant.step(dt, gd, bool(gb), wd, bool(wb), F_d)

    def _view(self, ctx, v):
        p = self.plant
        v = v.contents
        v.phi, v.alpha, v.phidot, v.alphadot, v.Omega, v.theta, v.tilt = (
            p.phi, p.alpha, p.phidot, p.alphadot, p.Omega, p.theta, p.tilt)
        v.p0[:], v.v0[:], v.p1[:], v.v1[:] = p.p0, p.v0, p.p1, p.v1
        v.dt = getattr(p, "_dt", 0.0)
        v.i_gimbal, v.i_wheel = p.i_gimbal, p.i_wheel

    def _current(self, ctx, motor, duty, brake):
        p = self.plant
        if motor == 0:
            return p._current(duty, bool(brake), p.cart.gimbal_motor, self._kg * p.alphadot)
        return p._current(duty, bool(brake), p.cart.wheel_motor, self._kw * p.Omega)

    def _save(self, ctx):
        self._saved = dict(self.plant.__dict__)

    def _restore(self, ctx):
        self.plant.__dict__.clear()
        self.plant.__dict__.update(self._saved)


class CLoop:
    """hil_lib_loop of one in-process harness (its loaded copy of the library)."""

    def __init__(self, harness, capacity=1000):
        lib = harness._lib
        self.h = harness
        self._fn = lib.hil_lib_loop
        self._fn.argtypes = [C.POINTER(LoopConfig), C.POINTER(LoopState), C.POINTER(PlantIf), C.c_uint32,
                             C.POINTER(C.c_double), C.POINTER(LoopRec), C.POINTER(C.c_size_t),
                             C.POINTER(C.c_int)]
        self._fn.restype = C.c_int
        self.recording = Recording(capacity, harness.watch_len)
        self._used = C.c_size_t()
        self._stop = C.c_int()

    def run(self, cfg, state, plant_if, max_steps, z=None):
        """Run up to max_steps (<= capacity) steps: (steps done, stop reason, UART bytes).
        The recording's arrays hold the steps done; the harness's timeline moves on."""
        from .harness import HarnessError
        rec = self.recording
        if max_steps > rec.capacity:
            raise ValueError("a chunk of %d steps, the recording holds %d" % (max_steps, rec.capacity))
        zp = None if z is None else z.ctypes.data_as(C.POINTER(C.c_double))
        n = self._fn(C.byref(cfg), C.byref(state), C.byref(plant_if), max_steps, zp, C.byref(rec.rec),
                     C.byref(self._used), C.byref(self._stop))
        if n < 0:
            msg = self.h._error()
            self.h.close()
            raise HarnessError("harness ended: gyrocart-hil: %s" % msg)
        if n:
            self.h.ideal += n * cfg.cycles
            self.h.cycle = int(rec.cols["cycle"][n - 1])
        return n, self._stop.value, bytes(rec.uart[:self._used.value])
