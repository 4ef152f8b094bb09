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

from .phaselock import F_CPU

STOP_DONE, STOP_EVENT, STOP_GROUND, STOP_MONITOR, STOP_FULL, STOP_UART = range(6)
STOP_NAMES = ("done", "event", "ground", "monitor", "full", "uart")


class PlantView(C.Structure):
    _fields_ = [(n, C.c_double) for n in ("phi", "alpha", "phidot", "alphadot", "Omega", "theta", "tilt")] + [
        ("p0", C.c_double * 4), ("v0", C.c_double * 4), ("p1", C.c_double * 4), ("v1", C.c_double * 4),
        ("dt", C.c_double), ("i_gimbal", C.c_double), ("i_wheel", C.c_double)]


STEP_FN = C.CFUNCTYPE(None, C.c_void_p, C.c_double, C.c_int, C.c_double, C.c_int, C.c_double, C.c_double)
VIEW_FN = C.CFUNCTYPE(None, C.c_void_p, C.POINTER(PlantView))
CURRENT_FN = C.CFUNCTYPE(C.c_double, C.c_void_p, C.c_int, C.c_double, C.c_int)
CTX_FN = C.CFUNCTYPE(None, C.c_void_p)
HOLD_FN = C.CFUNCTYPE(None, C.c_void_p, C.c_double, C.c_double, C.c_double, C.c_double, C.c_double)


class PlantIf(C.Structure):
    _fields_ = [("ctx", C.c_void_p), ("step", STEP_FN), ("view", VIEW_FN), ("current", CURRENT_FN),
                ("save", CTX_FN), ("restore", CTX_FN), ("hold", HOLD_FN)]


class LoopConfig(C.Structure):
    _fields_ = [("cycles", C.c_uint32), ("n_sub", C.c_uint32), ("origin", C.c_uint64)] + [
        (n, C.c_double) for n in ("k_tilt", "s_tilt", "off_tilt", "k_gimbal", "s_gimbal", "off_gimbal",
                                  "k_tach", "theta_base", "noise_tilt", "noise_gimbal")] + [
        ("rev_gimbal_motor", C.c_int32), ("rev_wheel_motor", C.c_int32), ("ground", C.c_double),
        ("move_start", C.c_uint64), ("move_end", C.c_uint64)] + [
        (n, C.c_double) for n in ("tilt_start", "phi0", "alpha0", "sense_mv_per_a", "supply_at", "supply_to", "supply_ramp",
                                  "t_ambient", "t_shutdown", "i_limit", "mon_kp", "mon_a",
                                  "emf_g", "emf_w", "kg", "kw")]


class LoopState(C.Structure):
    _fields_ = [("gimbal_duty", C.c_double), ("wheel_duty", C.c_double),
                ("gimbal_brake", C.c_int32), ("wheel_brake", C.c_int32),
                ("temp", C.c_double * 2), ("quiet", C.c_double * 4),
                ("jump_tilt", C.c_double), ("jump_gimbal", C.c_double), ("F_d", C.c_double),
                ("held", C.c_int32), ("stop_on_uart", C.c_int32), ("levels", C.c_uint8)]


# the recorded columns: (name, numpy dtype), in struct hil_loop_rec's order
REC_COLUMNS = (("cycle", np.uint64),) + tuple((n, np.float64) for n in (
    "phi", "tilt", "alpha", "phidot", "alphadot", "Omega", "gimbal_duty", "wheel_duty")) + (
    ("gimbal_brake", np.uint8), ("wheel_brake", np.uint8), ("tilt_pos", np.float64),
    ("gimbal_pos", np.float64)) + tuple((n, np.uint8) for n in (
    "pins", "flags", "undriven", "floating", "illegal_tilt", "illegal_gimbal")) + tuple(
    (n, np.uint32) for n in ("resets", "hold_left", "gimbal_min_gap", "reset_offset")) + tuple(
    (n, np.uint16) for n in ("pwm_top", "gimbal_high", "wheel_high", "gimbal_edges", "n_uart"))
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
                             CTX_FN(self._save), CTX_FN(self._restore), HOLD_FN(self._hold))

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

    def _hold(self, ctx, phi, tilt, alpha, phidot, alphadot):
        p = self.plant
        p.phi, p.tilt, p.alpha, p.phidot, p.alphadot = phi, tilt, alpha, phidot, alphadot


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


class LoopCPlant:
    """The generated C plant (model.cplant.CPlant's state and parameters) as the runner's
    plant (plantapi.PlantModel) and, through hil_plant_c(), as the C loop's: the runner's
    own steps and the loop's chunks step one and the same plant_state."""

    _WRITABLE = frozenset(("phi", "tilt", "alpha", "phidot", "alphadot"))

    def __init__(self, cart, phi=0.0, alpha=0.0, phidot=0.0, alphadot=0.0, Omega=None, substeps=1, **kw):
        from ..model.cplant import CPlant
        object.__setattr__(self, "_p", CPlant(cart, phi=phi, alpha=alpha, phidot=phidot, alphadot=alphadot,
                                             Omega=Omega, substeps=substeps, **kw))
        object.__setattr__(self, "cart", cart)

    def __getattr__(self, name):
        return getattr(self._p, name)

    def __setattr__(self, name, value):
        if name in self._WRITABLE:
            setattr(self._p.s, name, float(value))
        else:
            raise AttributeError("%s: not a state the runner may set" % name)

    def step(self, dt, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0):
        self._p.step(dt, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d)

    def interpolate(self, s):
        return self._p.interpolate(s)

    def _current(self, duty, brake, motor, emf):
        from ..model.motor import winding_current
        return winding_current(max(-1.0, min(1.0, duty)), brake, emf, motor, self.cart.bridge)

    def loop_table(self, lib):
        """struct hil_plant for the loop in `lib` (an in-process harness's library)."""
        t = PlantIf()
        lib.hil_plant_c.argtypes = [C.POINTER(PlantIf), C.c_void_p, C.c_void_p]
        lib.hil_plant_c.restype = None
        lib.hil_plant_c(C.byref(t), C.addressof(self._p.s), C.addressof(self._p.params))
        return t


class _Sent:
    """A step's UART bytes, as Runner._uart_out reads them from a reply."""
    __slots__ = ("uart",)

    def __init__(self, data):
        self.uart = [(0, b) for b in data]


class _StateView:
    """A recorded step's plant state, for Runner._record."""
    __slots__ = ("phi", "tilt", "alpha", "phidot", "alphadot", "Omega")

    def __init__(self, phi, tilt, alpha, phidot, alphadot, Omega):
        self.phi, self.tilt, self.alpha, self.phidot, self.alphadot, self.Omega = (
            phi, tilt, alpha, phidot, alphadot, Omega)


class LoopEngine:
    """The runner's steps in chunks in C, where the cart runs free or the scenario holds it: the
    runner hands a chunk of them to hil_lib_loop, up to its next event (a request, a
    fault, a change of the push, the end; at most `chunk` steps, fewer on a paced
    pseudo-terminal), and gives each recorded step to its own bookkeeping (_after_reply,
    _uart_out, _record) as if it had made it.  Every other step stays the runner's.
    callbacks=True: a Python plant through ctypes callbacks (the tests' proof that the loop
    makes the runner's steps bit for bit); else the plant must have loop_table()."""

    CHUNK = 500
    PTY_CHUNK = 20            # 20 ms: the pacing and the pseudo-terminal's latency

    def __init__(self, runner, callbacks=False):
        from .coupling import SENSE_MV_PER_A, T_AMBIENT, T_SHUTDOWN, I_LIMIT, THERMAL_TAU_S
        from .phaselock import TICK
        import math
        r = self.r = runner
        self.tick = TICK
        self.chunk = self.PTY_CHUNK if r.pty is not None else self.CHUNK
        self.loop = CLoop(r.h, self.chunk)
        self.callbacks = callbacks
        self._tables = {}
        enc, mon, scn = r.enc, r.mon, r.scn
        dt = TICK / F_CPU
        self.dt = dt
        c = self.cfg = LoopConfig()
        c.cycles, c.n_sub, c.origin = TICK, r.n_sub, r.origin
        c.k_tilt, c.s_tilt, c.off_tilt = enc.k_tilt, enc.s_tilt, enc.tilt_offset
        c.k_gimbal, c.s_gimbal, c.off_gimbal = enc.k_gimbal, enc.s_gimbal, enc.gimbal_offset
        c.k_tach = enc.k_tach
        c.noise_tilt, c.noise_gimbal = r.noise.n_tilt, r.noise.n_gim
        c.rev_gimbal_motor, c.rev_wheel_motor = r.wiring.gimbal_motor, r.wiring.flywheel_motor
        c.ground, c.sense_mv_per_a = r.ground, SENSE_MV_PER_A
        c.move_start, c.move_end, c.tilt_start = r.move_start, r.move_end, r.tilt_start
        p = scn.plant
        c.supply_at, c.supply_to, c.supply_ramp = p["wheel_supply_at_s"], p["wheel_supply_to"], p["wheel_supply_ramp_s"]
        c.t_ambient, c.t_shutdown, c.i_limit = T_AMBIENT, T_SHUTDOWN, I_LIMIT
        c.mon_kp = mon._kp
        a = mon._a.get(dt)
        c.mon_a = a if a is not None else 1.0 - math.exp(-dt / THERMAL_TAU_S)
        c.emf_g, c.emf_w, c.kg, c.kw = mon._emf_g, mon._emf_w, mon._kg, mon._kw
        self.noise_on = (1 if r.noise.n_tilt else 0) + (1 if r.noise.n_gim else 0)
        self.st = LoopState()
        # the watched bytes of a step as numpy fields f0, f1, ... (the runner's unpack's struct:
        # phaselock.watch_layout, from the ELF's layouts; little-endian standard sizes)
        fmt = r.unpack_watch.__self__.format
        self.watch_dtype = np.dtype([("f%d" % i, "<" + c) for i, c in enumerate(fmt.lstrip("<"))])
        self._j = np.arange(1, self.chunk + 1, dtype=np.int64)
        self.steps = 0            # steps the loop made (for the tests and the bench)
        self.chunks = 0
        # after an MCU reset the firmware's BOOT frame makes the runner ask for telemetry
        # again (Runner._uart_out): until it has come, chunks end with any byte the MCU sends
        self.answers_boot = r.pty is None and bool(scn.firmware["telemetry_hz"])
        self._resets = 0
        self.await_boot = False

    # ---- which steps the loop may make ----
    def _eligible(self, out):
        r = self.r
        lock = r.lock
        # held: by the scenario until its release (a hand, or the release on drive, is the runner's)
        held = r.held and (r.hand is not None or r.release_on_drive or r.release is None)
        # the sensors' edge jitter (pushes.EdgeJitter) is the runner's alone: with it on,
        # every step is the runner's
        return not (held or r.noise.edges_on or r.grounded or lock.relock or lock.boundary is not None
                    or out.hold_left or r.resume is not None or r._tx or r.stopping or r.final_seq is not None
                    or r.pause_hook or r.reply_hook or (r.pacer is not None and r.pacer.pending))

    def _max_steps(self, c0):
        """Steps from c0 up to the next event: the end, a request, an active fault, a change
        of the push (each step's time as the runner computes it)."""
        r = self.r
        starts = c0 + self.tick * (self._j - 1)
        t0 = (starts - r.origin) / F_CPU
        tm = t0 + 0.5 * self.dt
        ok = np.ones(len(tm), dtype=bool)
        if r.end_t is not None:
            ok &= ~(t0 >= r.end_t - 1e-12)
        if r.si < len(r.serial):
            ok &= ~(r.serial[r.si]["t"] <= tm)
        inj = r.faults.injectors
        if inj and inj[0].t <= tm[-1]:
            for i in inj:
                if not _inert(i):
                    ok &= ~((i.t <= tm) & ((i.duration == 0) | (tm < i.t + i.duration)))
        if r.held:
            ok &= starts < r.release
        dist = r.dist.dist
        if dist:
            for a, b, _ in dist:
                on = (a <= tm) & (tm < b)
                ok &= on == on[0]
        bad = np.flatnonzero(~ok)
        n = int(bad[0]) if len(bad) else len(tm)
        return n, (float(tm[0]) if len(tm) else 0.0)

    def _table(self, plant):
        t = self._tables.get(id(plant))
        if t is None or t[0] is not plant:
            if self.callbacks:
                wrap = PythonPlant(plant, self.r.mon._kg, self.r.mon._kw)
                t = (plant, wrap.table, wrap)
            else:
                t = (plant, plant.loop_table(self.r.h._lib), None)
            self._tables = {id(plant): t}
        return t[1]

    def run(self, out):
        """Steps in C from the reply `out`: (the last reply, True) after k >= 1 steps (the
        last reply None when the run ended in them), or (out, False) when the next step is
        the runner's."""
        r = self.r
        if not self._eligible(out):
            return out, False
        h = r.h
        c0 = h.ideal
        n, tm0 = self._max_steps(c0)
        if n == 0:
            return out, False
        cfg, st = self.cfg, self.st
        cfg.theta_base = r.theta_base
        cfg.phi0, cfg.alpha0 = r.phi0, r.alpha0
        st.held = bool(r.held)
        if self.answers_boot and r.res.resets != self._resets:
            self._resets = r.res.resets
            self.await_boot = True
        st.stop_on_uart = self.await_boot
        per_step = self.noise_on * (1 if r.held else r.n_sub)
        br, mon = r.bridge, r.mon
        st.gimbal_duty, st.wheel_duty = br.gimbal_duty, br.wheel_duty
        st.gimbal_brake, st.wheel_brake = bool(br.gimbal_brake), bool(br.wheel_brake)
        st.temp[0], st.temp[1] = mon.temp
        st.quiet[:] = mon._quiet
        st.jump_tilt, st.jump_gimbal = r.enc.jump_tilt, r.enc.jump_gimbal
        st.F_d = r.dist.force(tm0)
        st.levels = r.levels_hw
        mon._tripped = [False, False]      # as BridgeMonitor.limit does at a step's start
        z = None
        if per_step:
            rng = r.noise.rng
            saved = rng.bit_generator.state
            z = rng.standard_normal(n * per_step)
        table = self._table(r.plant)
        k, why, uart = self.loop.run(cfg, st, table, n, z)
        if z is not None and k < n:
            rng.bit_generator.state = saved
            rng.standard_normal(k * per_step)
        mon.temp[0], mon.temp[1] = st.temp[0], st.temp[1]
        r.levels_hw = st.levels
        self.chunks += 1
        if k == 0:
            return out, False
        self.steps += k
        rec = self.loop.recording
        # the steps that ended in nothing the runner must look at: their bookkeeping at once;
        # a last step that did (an MCU reset, the MCU stopped, ...): the runner's own
        m = k - 1 if why == STOP_EVENT else k
        if m:
            self._book(rec, c0, m, uart, st.F_d)
        if m < k:
            upos = int(rec.cols["n_uart"][:m].sum())
            out = self._book_one(rec, m, c0 + m * self.tick, uart[upos:], st.F_d)
            if out is None:
                return None, True
        else:
            out = self._out(rec, k - 1, b"")
        if r.pacer is not None:
            r.pacer.wait(h.ideal, r.stopping)
        if r.progress and r.end_t:
            import time
            now = time.perf_counter()
            if now - r.last_progress > 0.25:
                r.last_progress = now
                r.progress(max(0.0, min(1.0, (h.ideal - r.origin) / F_CPU / r.end_t)))
        return out, True

    def _out(self, rec, i, ub):
        """Step i's reply as a harness StepOut (its UART bytes ub)."""
        from . import harness as H
        c = {n: int(col[i]) for n, col in rec.cols.items() if col.dtype != np.float64}
        wl = rec.watch_len
        return H.StepOut(bool(c["flags"] & H.OUT_STOPPED), c["cycle"], c["resets"], c["flags"], c["pins"],
                         c["pwm_top"], c["gimbal_high"], c["wheel_high"], 0, 0, 0, [(0, b) for b in ub],
                         bytes(rec.watch[i * wl:(i + 1) * wl]), c["undriven"], c["floating"],
                         c["reset_offset"], c["hold_left"], c["gimbal_min_gap"], c["gimbal_edges"],
                         c["illegal_tilt"], c["illegal_gimbal"])

    def _book_one(self, rec, i, ci, ub, F_d):
        """The runner's own bookkeeping of step i (starting at ideal cycle ci); the reply,
        None when the run ends with it."""
        r, h, tick = self.r, self.r.h, self.tick
        h.ideal = ci + tick
        out = self._out(rec, i, ub)
        t0 = (ci - r.origin) / F_CPU
        t1 = (h.ideal - r.origin) / F_CPU
        r.step_i += 1
        r._after_reply(out, ci, t0, self.dt, t1)
        r._uart_out(out, t1)
        cols = rec.cols
        view = _StateView(*(float(cols[n][i]) for n in ("phi", "tilt", "alpha", "phidot", "alphadot", "Omega")))
        r._record(out, tick, t1, F_d, [(tick, float(cols["tilt_pos"][i]))],
                  [(tick, float(cols["gimbal_pos"][i]))], plant=view)
        if out.dead:
            r.res.dead = True
            r.res.events.append((t1, "MCU stopped"))
            return None
        return out

    def _book(self, rec, c0, m, uart, F_d):
        """Steps 0 .. m-1 of the recording, none with a reset, the MCU stopped or held in
        reset, floating inputs: the runner's bookkeeping of each (_after_reply, _uart_out,
        _record) in columns.  What it does to such a step: the replies and telemetry in the
        UART bytes, the new bridge; the row, the encoder checks, the late ticks."""
        from . import frames
        from . import harness as H
        from .coupling import Bridge
        from .runner import RPM
        r, h, tick = self.r, self.r.h, self.tick
        cols = {n: col[:m] for n, col in rec.cols.items()}
        ideal = c0 + tick * self._j[:m]
        t1 = (ideal - r.origin) / F_CPU
        # the firmware's state, from the replies and telemetry in the bytes, step by step
        state = np.empty(m, dtype=np.int64)
        nu = cols["n_uart"]
        sent = np.flatnonzero(nu)
        upos = np.concatenate(([0], np.cumsum(nu, dtype=np.int64)))
        prev = 0
        t1l = t1.tolist()
        n_replies = len(r.res.replies) if self.await_boot else 0
        for i in sent.tolist():
            state[prev:i] = r.state
            h.ideal = int(ideal[i])
            r._uart_out(_Sent(uart[upos[i]:upos[i + 1]]), t1l[i])
            if r._tx and i < m - 1:
                # a reply that makes the runner send a request (BOOT: only after a reset,
                # which ends a chunk): the loop must not have run past it
                raise RuntimeError("the loop in C ran past a request at t = %.6f s" % t1l[i])
            prev = i
        if self.await_boot and any(fr.type == frames.BOOT for _, fr in list(r.res.replies)[n_replies:]):
            self.await_boot = False
        state[prev:] = r.state
        h.ideal = int(ideal[-1])
        r.step_i += m
        last = m - 1
        r.res.resets = int(cols["resets"][last])
        r.bridge = Bridge(float(cols["gimbal_duty"][last]), bool(cols["gimbal_brake"][last]),
                          float(cols["wheel_duty"][last]), bool(cols["wheel_brake"][last]))
        # _record: the watched variables, the illegal transitions, the edge rate, late ticks
        w = np.frombuffer(rec.watch, dtype=self.watch_dtype, count=m)
        # the fields of Runner.unpack_watch: ticks, timing, tick, enc_tilt, enc_gimbal, state, errors
        tk, ft, fg, err = w["f2"].astype(np.int64), w["f3"], w["f4"], w["f6"]
        ill = cols["illegal_gimbal"]
        if r.last_err is None:
            r.last_err, r.last_ill = int(err[0]), int(ill[0])
        r.enc_counts[0] += int(np.sum((np.diff(err, prepend=np.uint16(r.last_err)).astype(np.int64)) & 0xFFFF))
        r.enc_counts[1] += int(np.sum((np.diff(ill.astype(np.int64), prepend=r.last_ill)) & 0xFF))
        r.last_err, r.last_ill = int(err[last]), int(ill[last])
        gap = int(cols["gimbal_min_gap"].min())
        if gap < r.min_gap[0]:
            r.min_gap[0] = gap
        edges = int(cols["gimbal_edges"].max())
        if edges > r.min_gap[1]:
            r.min_gap[1] = edges
        prev_tk = np.concatenate(([-2 if r.last_tk is None else r.last_tk], tk[:-1]))
        r.res.late_ticks += int(np.count_nonzero((tk >= 0) & (tk == prev_tk)))
        r.last_tk = int(tk[last])
        tc = np.floor(cols["tilt_pos"]).astype(np.int64)
        r.last_tc = int(tc[last])
        r.recorder.add_columns((
            t1l, cols["phi"].tolist(), cols["tilt"].tolist(), cols["alpha"].tolist(), cols["phidot"].tolist(),
            cols["alphadot"].tolist(), (cols["Omega"] * RPM).tolist(), cols["gimbal_duty"].tolist(),
            cols["gimbal_brake"].astype(bool).tolist(), cols["wheel_duty"].tolist(),
            cols["wheel_brake"].astype(bool).tolist(), [F_d] * m, state.tolist(), tc.tolist(),
            np.floor(cols["gimbal_pos"]).astype(np.int64).tolist(), ft.tolist(), fg.tolist(), tk.tolist(),
            (cols["pins"] & H.PIN_STATUS_LED).astype(bool).tolist()))


def _inert(inj):
    """A fault that does nothing more (a one-shot done, a single glitch given)."""
    from . import faults as F
    if isinstance(inj, (F.EncoderJump, F.StopTick, F.Brownout)):
        return inj.done
    if isinstance(inj, F.Glitch):
        return inj.n is not None and inj.f["period_s"] <= 0
    return False
