"""The compiled plant step (hil/plant, libgyrocart-plant.so) through ctypes, with Plant's
interface: the parameters filled from a cart, the state read back.

    p = CPlant(cart, phi=..., alpha=..., substeps=1)     # as Plant(cart, ...)
    p.step(1e-3, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0)
    p.phi, p.alpha, ..., p.counts(), p.edges("gimbal"), p.state

`params_of(cart, ...)` is the plant_params struct for a cart (what a C caller of
plant_step needs, e.g. the harness's per-millisecond loop); `library()` the loaded
library, whose functions are declared here with the header's (hil/plant/plant_c.h) types.
The Python Plant (plant.py) stays the reference: tests/gyrocart/model/test_plant_c.py compares the
two.
"""

import ctypes
import os

from .sensors import TWO_PI
from .symbolic import PARAM_NAMES, param_values

LIB_NAME = "libgyrocart-plant.so"
CHANNELS = ("tilt", "gimbal", "tach")
_d, _i, _i32, _i64 = ctypes.c_double, ctypes.c_int, ctypes.c_int32, ctypes.c_int64


class Motor(ctypes.Structure):
    _fields_ = [(n, _d) for n in ("R", "K_t", "K_e", "b_m", "tau_c", "omega_c", "J_m", "N")]


class Bridge(ctypes.Structure):
    _fields_ = [(n, _d) for n in ("V_s", "R_ds_on", "V_diode", "I_peak")]


class Params(ctypes.Structure):
    _fields_ = ([(n, _d) for n in PARAM_NAMES]
                + [("double_gyro", _i), ("n_wheel_motors", _d), ("gimbal", Motor), ("wheel", Motor),
                   ("bridge", Bridge), ("tilt_wc", _d), ("tilt_cpr", _i32), ("gimbal_cpr", _i32),
                   ("tach_cpr", _i32), ("tilt_offset", _d), ("gimbal_offset", _d), ("substeps", _i)])


_V4 = _d * 4


class State(ctypes.Structure):
    _fields_ = [(n, _d) for n in ("t", "phi", "alpha", "phidot", "alphadot", "Omega", "theta", "tilt")] + [
        ("p0", _V4), ("v0", _V4), ("p1", _V4), ("v1", _V4), ("dt", _d),
        ("i_gimbal", _d), ("i_wheel", _d), ("M_u", _d), ("M_w", _d), ("overcurrent", _i)]


def library_path():
    """hil/build/libgyrocart-plant.so in the source tree (built by `make plant`)."""
    from ..hil.harness import repo_root
    return os.path.join(repo_root(), "hil", "build", LIB_NAME)


_LIB = None


def library(path=None):
    """The loaded library (once per process), its functions typed."""
    global _LIB
    if _LIB is not None and path is None:
        return _LIB
    path = path or library_path()
    if not os.path.isfile(path):
        raise FileNotFoundError("%s: no compiled plant (build it with `make plant`)" % path)
    lib = ctypes.CDLL(path)
    P, S, M, B = (ctypes.POINTER(t) for t in (Params, State, Motor, Bridge))
    pd = ctypes.POINTER(_d)
    lib.plant_init.argtypes = [S, P, _d, _d, _d, _d, _d]
    lib.plant_init.restype = None
    lib.plant_step.argtypes = [S, P, _d, _i, _d, _i, _d, _d]
    lib.plant_step.restype = None
    lib.plant_counts.argtypes = [S, P, ctypes.POINTER(_i64)]
    lib.plant_counts.restype = None
    lib.plant_interpolate.argtypes = [S, _d, pd]
    lib.plant_interpolate.restype = None
    lib.plant_edges.argtypes = [S, P, _i, pd, ctypes.POINTER(_i64), _i]
    lib.plant_edges.restype = _i
    lib.plant_accel.argtypes = [P, _d, _d, _d, _d, _d, _d, _d, _d, pd]
    lib.plant_accel.restype = None
    lib.plant_winding_current.argtypes = [_d, _i, _d, M, B]
    lib.plant_winding_current.restype = _d
    lib.plant_output_torque.argtypes = [_d, _i, _d, M, B, pd]
    lib.plant_output_torque.restype = _d
    lib.plant_step_torque.argtypes = [_d, _i, _d, M, _d, _d, B]
    lib.plant_step_torque.restype = _d
    lib.plant_count.argtypes = [_d, _i32, _d]
    lib.plant_count.restype = _i64
    if path == library_path():
        _LIB = lib
    return lib


def motor_of(m):
    return Motor(*(float(getattr(m, n)) for n, _ in Motor._fields_))


def bridge_of(b):
    return Bridge(*(float(getattr(b, n)) for n, _ in Bridge._fields_))


def params_of(cart, psidot=None, sigma=None, substeps=1):
    """The plant_params of a cart: what Plant(cart, psidot=, sigma=, substeps=) uses."""
    p = Params(**param_values(cart, psidot, sigma))
    p.double_gyro = 1 if cart.double else 0
    p.n_wheel_motors = 2.0 if cart.double else 1.0
    p.gimbal, p.wheel, p.bridge = motor_of(cart.gimbal_motor), motor_of(cart.wheel_motor), bridge_of(cart.bridge)
    p.tilt_wc = TWO_PI * cart.tilt_bandwidth_hz
    p.tilt_cpr, p.gimbal_cpr, p.tach_cpr = int(cart.tilt_cpr), int(cart.gimbal_cpr), int(cart.tach_cpr)
    p.tilt_offset, p.gimbal_offset = float(cart.tilt_offset), float(cart.gimbal_offset)
    if int(substeps) < 1:
        raise ValueError("substeps must be at least 1, got %r" % (substeps,))
    p.substeps = int(substeps)
    return p


class CPlant:
    """Plant (plant.py) computed by the C step: same constructor, step, state and sensors."""

    def __init__(self, cart, phi=0.0, alpha=0.0, phidot=0.0, alphadot=0.0, Omega=None,
                 psidot=None, sigma=None, substeps=1):
        self.cart = cart
        self.substeps = int(substeps)
        self._lib = library()
        self.params = params_of(cart, psidot, sigma, substeps)
        self.s = State()
        self._sp, self._pp = ctypes.byref(self.s), ctypes.byref(self.params)
        self._lib.plant_init(self._sp, self._pp, float(phi), float(alpha), float(phidot), float(alphadot),
                             float(cart.Omega if Omega is None else Omega))
        self._step = self._lib.plant_step
        self._n = (_i64 * 3)()
        self._edge_s = (_d * 64)()
        self._edge_n = (_i64 * 64)()

    def step(self, dt, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0):
        self._step(self._sp, self._pp, gimbal_duty, 1 if gimbal_brake else 0, wheel_duty,
                   1 if wheel_brake else 0, F_d, dt)

    def __getattr__(self, name):
        # t, phi, alpha, phidot, alphadot, Omega, theta, tilt, i_gimbal, i_wheel, M_u, M_w
        s = self.__dict__.get("s")
        if s is not None and name in _SCALARS:
            return getattr(s, name)
        raise AttributeError(name)

    @property
    def overcurrent(self):
        return bool(self.s.overcurrent)

    @property
    def state(self):
        d = {n: getattr(self.s, n) for n in ("t", "phi", "alpha", "phidot", "alphadot", "Omega", "theta",
                                              "tilt", "i_gimbal", "i_wheel", "M_u", "M_w")}
        d["overcurrent"] = self.overcurrent
        return d

    def counts(self):
        self._lib.plant_counts(self._sp, self._pp, self._n)
        return tuple(self._n)

    def interpolate(self, s):
        out = (_d * 4)()
        self._lib.plant_interpolate(self._sp, float(s), out)
        return tuple(out)

    def edges(self, channel):
        ch = CHANNELS.index(channel)
        k = self._lib.plant_edges(self._sp, self._pp, ch, self._edge_s, self._edge_n, len(self._edge_s))
        fs, fn = self._edge_s, self._edge_n
        while k < 0:                  # more edges than the buffer holds: a larger one
            n = 4 * len(fs)
            fs, fn = (_d * n)(), (_i64 * n)()
            k = self._lib.plant_edges(self._sp, self._pp, ch, fs, fn, n)
        return [(fs[i], fn[i]) for i in range(k)]


_SCALARS = frozenset(("t", "phi", "alpha", "phidot", "alphadot", "Omega", "theta", "tilt",
                      "i_gimbal", "i_wheel", "M_u", "M_w"))
