"""One HIL run: the firmware in the harness, the plant in this process, in lockstep.

The simulation owns time.  Each exchange is one control tick (1 ms = 16000 cycles):

  1. the bridge inputs the MCU held at the end of the last step (coupling.bridge_from)
     hold for the whole of the next step (the firmware commits commands once per tick,
     and the step boundaries sit just after that commit: "phase lock" below);
  2. the plant integrates that step (Plant.step: one RK4 step of 1 ms; the fastest mode,
     the nutation, has w_n dt = 0.04, see docs/sim.md);
  3. the encoder path over the step (n_sub points on the plant's Hermite curve) goes to
     the harness, which times every edge to the cycle and runs the MCU for the step;
  4. the reply gives the new bridge state, the UART bytes the MCU sent (with their cycle)
     and the watched firmware variables.

Nothing depends on wall-clock time (except pacing with --pty), so pausing either
process changes nothing and the same scenario and seed give the same run, bit for bit.

Timeline of a run (t = scenario time, 0 at release):
  boot   the MCU starts after the start-up time its fuses select (firmware/fuses.mk,
         fuses.py: the harness holds it in reset that long after power-on and after
         every reset); the cart is held still; short steps until the first control
         tick has ended (phase lock: the ISR's entry = its end - its own duration, from
         the watched `ticks` and `timing.cycles_last`);
  hold   initial.hold_s seconds: the tilt encoder is moved through the index to phi0 and
         the gimbal to alpha0 (a person setting the cart up), parameters and TELEM_RATE are
         sent; the flywheel runs as its motor drives it;
  run    from t = 0 the plant is free: phi0, alpha0 and the given rates; ARM at arm_at.
"""

import math
import os
import select
import signal
import struct
import time

import numpy as np

from ..model.plant import Plant
from ..protocol.messages import MAX_IDS
from . import board
from . import frames
from . import harness as H
from .coupling import Encoders, Wiring, bridge_from, sense_mv, Bridge, BridgeMonitor, wheel_supply_scale
from . import layouts
from .symbols import data_symbols

F_CPU = board.clock().f_cpu   # firmware/board.h
TICK = board.clock().tick     # cycles per control tick (firmware/config.h CONTROL_HZ)
DT = TICK / F_CPU
BOOT_STEP = 100               # cycles per step while looking for the first tick (its resolution)
COMMIT_MARGIN = 400           # cycles after the tick ISR's entry: motors_commit() is done by then
INDEX_LEAD = 5.0              # the tilt starts this many states on the far side of the index
MOVE_S = 0.05                 # setting up the initial pose takes this long
SPIN_DELAY_S = 0.1            # the spin request goes out this long into the hold (after the
                              # firmware's first flywheel speed measurement, a 64-tick window)
PTY_KEEP_S = 600.0            # rows kept of a --pty session (the last 10 minutes)
FINAL_QUERY_TICKS = 200       # the longest wait for the firmware's STATUS at the end of a --pty session
N_SUB = 2                     # encoder points per step (docs/sim.md: error < 0.05 count)

COLUMNS = ("t", "phi", "tilt", "alpha", "phidot", "alphadot", "omega_rpm", "gimbal_cmd", "gimbal_brake",
           "wheel_cmd", "wheel_brake", "F_d", "state", "tilt_count", "gimbal_count", "fw_tilt",
           "fw_gimbal", "fw_tick", "led")
# fw_tick: the control tick whose sensor snapshot fell in this step: the firmware's
# tick_in.tick at the step's end, which the tick interrupt sets just before its snapshot


# glitch fault kinds: the thermal flag pin low for one step (which LVL_* bit), or a 1 us
# pulse on the tilt index line (HIL_LVL_INDEX_GLITCH in the middle of the step)
GLITCHES = {"thermal_gimbal_glitch": H.LVL_GIMBAL_THERMAL, "thermal_wheel_glitch": H.LVL_WHEEL_THERMAL,
            "index_glitch": H.LVL_INDEX_GLITCH}


class Stop(Exception):
    """SIGTERM or SIGINT during a run: end it cleanly."""


class Run:
    """Everything a run produced: rows (numpy arrays by column), events, telemetry, timing."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.rows = {}
        self.events = []          # (t, text): state changes, replies, faults
        self.telemetry = []       # (t, frames.Telemetry)
        self.replies = []         # (t, frames.Frame) replies to requests
        self.uart_out = bytearray()
        self.wall_s = 0.0
        self.cpu_s = 0.0          # CPU time of this process during the run (plant and coupling)
        self.sim_s = 0.0
        self.resets = 0
        self.dead = False
        self.stopped = False
        self.phase_locked = False
        self.late_ticks = 0       # exchanges in which no tick's snapshot fell (delayed entry)
        self.watched = ()
        self.harness_cpu = None
        self.inprocess = False    # the harness ran in this process (inproc)
        self.reset_hold_s = 0.0   # start-up time the MCU is held in reset (fuses)
        self.bridges = {}         # coupling.BridgeMonitor.summary(): currents, flag, floating
        self.resumes = []         # per MCU reset: {"t", "first_tick_s", "driving_s"} (s after it)
        self.gimbal_encoder = {}  # edge rate (harness) and illegal transitions (firmware, harness)


# What the runner watches of each variable: its leading members through this one (None:
# all of it).  enc_gimbal (struct quad) through `errors`, the firmware's illegal-transition
# counter, compared with the harness's truth.  Layouts from the ELF (layouts.py).
PHASE_WATCH = (("ticks", None), ("timing", "cycles_last"), ("tick_in", "tick"), ("enc_tilt", "count"),
               ("enc_gimbal", "errors"))


def _phase_watch(syms, elf):
    """(watch regions, {name: (offset, length)} in the watch bytes, struct.Struct of them all)"""
    watch, where, fmt = [], {}, "<"
    off = 0
    lay = layouts.load(elf)
    for name, through in PHASE_WATCH:
        if name not in syms or name not in lay:
            continue
        f, _ = layouts.struct_format(lay.variable(name), through)
        length = struct.calcsize(f)
        if syms[name][1] >= length:
            watch.append((syms[name][0], length))
            where[name] = (off, length)
            off += length
            fmt += f[1:]
    return watch, where, struct.Struct(fmt)


class Runner:
    """Run a Scenario on a firmware ELF.

    eeprom    EEPROM image file (persists between runs) or None (blank each run)
    pty       None, or a (master_fd, path) pair from open_pty(): USART0 is bridged to it,
              the run is paced to the wall clock by `speed`, and lasts `duration` (None: until stopped)
    pin       CPU pinning of both processes (harness.Harness)
    progress  callable(fraction) or None
    pause_hook  callable(step_index, harness) for tests (e.g. stopping the harness a while)
    harness_extra  options for gyrocart-hil (default: no duty sampling, not needed here)
    reply_hook  callable(step_cycles, StepOut) for tests, after every run step
    hand      None, or a hand.Hand (with pty): a person holding the cart (bring-up)
    reset_hold  cycles the MCU stays in reset after power-on and every reset; None
              (default): the start-up time firmware/fuses.mk selects (fuses.py)
    inprocess  True: the harness as a library in this process (inproc.InProcessHarness: no
              pipe, no process switch per step); False: the gyrocart-hil program over pipes
              (harness.Harness); None (default): in-process when hil/build has the library.
              Both give the same run bit for bit.
    """

    def __init__(self, scenario, elf, eeprom=None, pty=None, speed=1.0, duration=None, pin=True,
                 binary=None, progress=None, pause_hook=None, n_sub=N_SUB, substeps=1,
                 harness_extra=("--duty-sample", "0"), reply_hook=None, hand=None,
                 release_on_drive=None, inprocess=None, reset_hold=None):
        self.scn = scenario
        self.elf = str(elf)
        self.eeprom = eeprom
        self.pty = pty
        self.speed = speed
        self.duration = scenario.duration if duration is None and pty is None else duration
        self.pin = pin
        self.binary = binary
        self.progress = progress
        self.pause_hook = pause_hook
        self.n_sub = n_sub
        self.substeps = substeps
        self.harness_extra = list(harness_extra)
        self.reply_hook = reply_hook
        self.hand = hand
        # --pty semantics: the cart is held until the firmware first drives the gimbal
        # (a person lets go when it balances); tests use it without a pty (lockstep bytes)
        self.release_on_drive = pty is not None if release_on_drive is None else release_on_drive
        self.inprocess = inprocess
        if reset_hold is None:
            from .fuses import default_fuses_path, reset_hold_cycles
            reset_hold = reset_hold_cycles(default_fuses_path(), F_CPU)
        self.reset_hold = int(reset_hold)
        self.on_request = None      # callable(frame_bytes): sees every request frame queued

    # ---- serial requests at simulated times ----
    def _queue(self, frame_bytes):
        if self.on_request is not None:
            self.on_request(frame_bytes)
        self._tx.append(frame_bytes)

    def request(self, mtype, payload=b""):
        """Queue a request frame (next SEQ) for the line at the next step; returns its SEQ.
        For hooks (pause_hook) and tests that talk to the firmware at simulated times."""
        self._seq = (self._seq + 1) & 0xFF
        self._queue(frames.encode(mtype, self._seq, payload))
        return self._seq

    def inject(self, data):
        """Raw bytes (no framing, not seen by on_request) onto the line at the next step:
        noise and garbage for the reliability checks."""
        self._tx.append(bytes(data))

    def _param_table(self):
        """The parameter table of the ELF this runner runs (fwparams: read once per ELF)."""
        from .fwparams import load_table
        return load_table(self.elf)

    def _send_params(self, params):
        table = self._param_table()
        items = [(table[n], v) for n, v in params.items()]
        for i in range(0, len(items), MAX_IDS):     # entries per PARAM_SET
            self.request(frames.PARAM_SET, frames.param_set_payload(items[i:i + MAX_IDS]))


    def _do_serial(self, ev):
        if ev["send"] == "params":
            self._send_params(ev["params"])
        elif ev["send"] == "get":
            table = self._param_table()
            self.request(frames.PARAM_GET, bytes(table[n].id for n in ev["params"]))
        else:
            self.request(frames.SEND_TYPES[ev["send"]])

    # ---- the run ----
    def run(self):
        scn = self.scn
        # the scenario was checked against a table when loaded; check it against the
        # firmware that runs it, before the harness starts
        from .scenario import check_params
        check_params(scn, self._param_table(), self.elf)
        cart = scn.make_cart()
        wiring = Wiring.from_scenario(scn.wiring)
        enc = Encoders(cart, wiring)
        ini = scn.initial
        rng = np.random.default_rng(scn.seed)
        n_tilt, n_gim = scn.noise["tilt_counts"], scn.noise["gimbal_counts"]
        ground = math.radians(scn.plant["ground_deg"])
        res = Run(scn)
        self._tx = []
        self._seq = 0
        rx = frames.Receiver()

        syms = data_symbols(self.elf)
        watch, where, watch_fmt = _phase_watch(syms, self.elf)
        res.watched = tuple(where)

        # all five watched (the drivers' firmware): one unpack per step
        full_watch = len(where) == len(PHASE_WATCH)

        def wval(out, name, signed=False):
            if name not in where:
                return None
            o, n = where[name]
            return int.from_bytes(out.watch[o:o + n], "little", signed=signed)

        omega0 = 0.0 if ini["flywheel"] == "rest" else (
            ini["flywheel_rpm"] * math.pi / 30 if ini["flywheel_rpm"] >= 0 else cart.Omega)
        # Held plant: only the flywheel moves (phi, alpha forced after each step).
        plant = Plant(cart, phi=0.0, alpha=0.0, Omega=omega0, substeps=self.substeps)
        theta_base = 0.0
        held = True
        grounded = False

        phi0, alpha0 = ini["phi"], ini["alpha"]
        tilt_start = -INDEX_LEAD / enc.k_tilt if phi0 >= 0 else INDEX_LEAD / enc.k_tilt
        hold_cycles = int(round(ini["hold_s"] * 1000)) * TICK

        # events in scenario time
        dist = [(d["t"], d["t"] + d["duration"], d["force_n"]) for d in scn.disturbances]
        faults = [dict(f) for f in scn.faults]     # copies: the runner marks one-shot faults done
        serial = list(scn.serial)
        fw = scn.firmware
        # ARM twice (firmware/app.c): in INIT it starts the flywheel, in READY it balances.
        # On a pseudo-terminal the person at the other end does all that (nothing is sent
        # for them), and the cart is held until the firmware drives the gimbal.
        if self.pty is not None:
            serial = []
        else:
            if fw["spin"]:
                serial.append({"t": -ini["hold_s"] + SPIN_DELAY_S, "send": "arm", "params": {}})
            if fw["arm"]:
                serial.append({"t": fw["arm_at"], "send": "arm", "params": {}})
        serial.sort(key=lambda e: e["t"])
        end_t = self.duration   # None: until stopped (pty)

        # A paced (--pty) session may last hours: keep its last PTY_KEEP_S of rows only.
        if self.pty is not None:
            from collections import deque
            rows = deque(maxlen=int(PTY_KEEP_S / DT))
        else:
            rows = []
        last_tc, last_tk = 0, None
        RPM = 30.0 / math.pi
        PIN_LED = H.PIN_STATUS_LED
        state = -1
        stopping = []
        # The end of a paced session: the state seen last may be old (the person's tool
        # streamed nothing since, and the cart changes state by itself: READY once the
        # flywheel is up, FALLEN), so the runner asks the firmware once more (STATUS)
        # and ends when the reply is in, the plant running on meanwhile.
        final_seq, final_got, final_until = None, False, 0

        def on_signal(signum, frame):
            stopping.append(signum)

        old = {}
        if self.pty is not None:
            for s in (signal.SIGTERM, signal.SIGINT):
                old[s] = signal.signal(s, on_signal)
        else:
            old[signal.SIGTERM] = signal.signal(signal.SIGTERM, on_signal)

        # No duty sampling (about 20 % of the harness's time): the phase lock makes the
        # PWM registers at the end of a step the whole next step's duty.
        from . import inproc
        inp = inproc.available(self.binary) if self.inprocess is None else self.inprocess
        make = inproc.InProcessHarness if inp else H.Harness
        h = make(self.elf, eeprom=self.eeprom, watch=watch, pin=self.pin, binary=self.binary,
                 extra=self.harness_extra + ["--reset-hold", str(self.reset_hold)])
        res.reset_hold_s = self.reset_hold / F_CPU
        mon = BridgeMonitor(cart)
        levels_hw = H.LVL_GIMBAL_THERMAL | H.LVL_WHEEL_THERMAL   # the bridges' own flag pins
        resume = None             # the resume being timed: [dict, reset cycle]
        last_err = last_ill = None
        enc_counts = [0, 0]       # gimbal illegal transitions: firmware, harness truth
        min_gap = [0xFFFFFFFF, 0] # gimbal encoder: fewest cycles between edges, most edges in a tick
        res.inprocess = bool(inp)
        res.harness_cpu = h.cpu
        wall0 = time.perf_counter()
        cpu0 = time.process_time()
        try:
            # ---------------- boot: find the tick phase ----------------
            out = h.step(1, tilt=[(0, enc.tilt(tilt_start))], gimbal=[(0, enc.gimbal(0.0))],
                         wheel=[(0, 0.0)])
            if out.hold_left:
                out = h.step(out.hold_left)       # power-on: the start-up time
            if out.floating:
                mon.floating(-ini["hold_s"], h.ideal / F_CPU, out.floating, res.events)
            boundary = None
            if "ticks" in where and "timing" in where:
                while h.ideal < 40 * TICK + self.reset_hold:
                    out = h.step(BOOT_STEP)
                    if out.floating:
                        mon.floating(-ini["hold_s"], BOOT_STEP / F_CPU, out.floating, res.events)
                    if out.dead:
                        break
                    if wval(out, "ticks"):
                        entry = h.ideal - wval(out, "timing")
                        boundary = entry + COMMIT_MARGIN
                        while boundary <= h.ideal:
                            boundary += TICK
                        res.phase_locked = True
                        break
            if boundary is None:
                boundary = ((h.ideal // TICK) + 1) * TICK
            if boundary > h.ideal:
                out = h.step(boundary - h.ideal)
            # t = 0 at the release; on a pseudo-terminal t counts from the end of boot and
            # the cart is released when the firmware first drives the gimbal
            origin = h.ideal + (0 if self.release_on_drive else hold_cycles)
            release = None if self.release_on_drive else origin
            move_end = h.ideal + int(MOVE_S * F_CPU)
            move_start = h.ideal
            # boot-time requests (in order): parameters, telemetry rate
            if self.pty is None and fw["telemetry_hz"]:
                self.request(frames.TELEM_RATE, frames.telem_rate_payload(fw["telemetry_hz"]))
            if fw["params"] and self.pty is None:
                self._send_params(fw["params"])
            bridge = bridge_from(out, wiring)
            si = 0
            step_i = 0
            last_progress = wall0
            pty_in = b""
            relock = 0              # after an MCU reset: 1 wait for `ticks` cleared, 2 for its first tick
            boundary = None         # a shortened step ends here (the new phase)
            while True:
                c0 = h.ideal
                if out.hold_left:
                    n_cyc = min(out.hold_left, TICK)   # the MCU in reset: nothing to lock to
                elif relock:
                    n_cyc = BOOT_STEP
                elif boundary is not None:
                    n_cyc, boundary = boundary - c0, None
                else:
                    n_cyc = TICK
                dt = n_cyc / F_CPU
                t0 = (c0 - origin) / F_CPU
                if (end_t is not None and t0 >= end_t - 1e-12) or stopping:
                    if self.pty is not None and final_seq is None:
                        # a partial frame from the person's tool would swallow the
                        # request: fill it first (FRAME_MAX zeros, never a sync byte)
                        self.inject(bytes(frames.FRAME_MAX))
                        final_seq = self.request(frames.STATUS)
                        final_until = c0 + FINAL_QUERY_TICKS * TICK
                    if final_seq is None or final_got or c0 >= final_until:
                        if stopping:
                            res.stopped = True
                        break
                hand = self.hand
                if hand is not None and held and c0 >= move_end:
                    if hand.tilt is None:
                        hand.start(phi0, alpha0, t0)
                    hand.service(t0, plant)
                    if hand.released:
                        release = c0
                elif held and self.release_on_drive and c0 >= move_end and bridge.gimbal_driving():
                    release = c0
                if held and release is not None and c0 >= release:
                    # release: the plant is free from here, at the initial state
                    theta_base += plant.theta
                    if hand is not None:     # let go where the hand has it
                        phi0, alpha0 = plant.phi, plant.alpha
                    plant = Plant(cart, phi=phi0, alpha=alpha0, phidot=ini["phidot"],
                                  alphadot=ini["alphadot"], Omega=plant.Omega, substeps=self.substeps)
                    held = False
                    res.events.append((t0, "released"))
                tm = t0 + 0.5 * dt
                # serial requests due in this step
                while si < len(serial) and serial[si]["t"] <= tm:
                    self._do_serial(serial[si])
                    res.events.append((serial[si]["t"], "sent " + serial[si]["send"]))
                    si += 1
                # faults active in this step
                levels = levels_hw
                stuck = False
                pokes = ()
                for f in (faults if faults and faults[0]["t"] <= tm else ()):
                    if f["t"] <= tm and (f["duration"] == 0 or tm < f["t"] + f["duration"]):
                        k = f["kind"]
                        if k == "thermal_gimbal":
                            levels &= ~H.LVL_GIMBAL_THERMAL
                        elif k == "thermal_wheel":
                            levels &= ~H.LVL_WHEEL_THERMAL
                        elif k == "tilt_encoder_stuck":
                            stuck = True
                        elif k in GLITCHES:
                            # one glitch each period_s (0: one only), from f["t"]
                            per = f["period_s"]
                            n = int((tm - f["t"]) / per) if per > 0 else 0
                            if n > f.get("_n", -1) and (per > 0 or "_n" not in f):
                                if "_n" not in f:
                                    res.events.append((f["t"], "fault " + k))
                                f["_n"] = n
                                levels = (levels | H.LVL_INDEX_GLITCH) if k == "index_glitch" \
                                    else levels & ~GLITCHES[k]
                        elif not f.get("_done"):
                            f["_done"] = True
                            if k == "brownout":
                                levels |= H.LVL_BROWNOUT
                                res.events.append((f["t"], "fault brownout (MCU reset, BORF)"))
                                continue
                            if k == "stop_tick":
                                # a debugger's write stopping Timer0: the watchdog must bite
                                pokes = ((layouts.load(self.elf).address("TCCR0"), 0),)
                                res.events.append((f["t"], "fault stop_tick (TCCR0 = 0)"))
                                continue
                            if k == "tilt_encoder_jump":
                                enc.jump_tilt += f["counts"]
                            else:
                                enc.jump_gimbal += f["counts"]
                            res.events.append((f["t"], "fault %s %+g counts" % (k, f["counts"])))
                F_d = 0.0
                for a, b, F in (dist if dist and dist[0][0] <= tm else ()):
                    if a <= tm < b:
                        F_d += F
                # ---- the plant over this step ----
                # the bridges' protection: outputs off (coast) under the current limit or
                # in thermal shutdown
                g_off, w_off = mon.limit(plant, bridge)
                plant.step(dt, 0.0 if g_off else bridge.gimbal_duty, g_off or bridge.gimbal_brake,
                           0.0 if w_off else bridge.wheel_duty * wheel_supply_scale(scn.plant, tm),
                           w_off or bridge.wheel_brake, F_d)
                if held:
                    s_end = min(1.0, max(0.0, (c0 + n_cyc - move_start) / (move_end - move_start)))
                    phi_h = tilt_start + (phi0 - tilt_start) * s_end
                    alpha_h = alpha0 * s_end
                    if hand is not None and hand.tilt is not None:
                        hand.hold(plant, t0 + dt)
                    else:
                        plant.phi = plant.tilt = phi_h
                        plant.alpha = alpha_h
                        plant.phidot = plant.alphadot = 0.0
                    tilt_pts = [(n_cyc, enc.tilt(plant.tilt))]
                    gim_pts = [(n_cyc, enc.gimbal(plant.alpha))]
                    wheel_pts = [(n_cyc, enc.tach(theta_base + plant.theta))]
                else:
                    if not grounded and abs(plant.phi) >= ground:
                        grounded = True
                        res.events.append((t0 + dt, "on the ground"))
                    if grounded:
                        plant.phi = plant.tilt = math.copysign(ground, plant.phi)
                        plant.phidot = 0.0
                        tilt_pts = [(n_cyc, enc.tilt(plant.tilt))]
                        gim_pts = [(n_cyc, enc.gimbal(plant.alpha))]
                        wheel_pts = [(n_cyc, enc.tach(theta_base + plant.theta))]
                    else:
                        tilt_pts, gim_pts, wheel_pts = [], [], []
                        n = self.n_sub if n_cyc == TICK else 1
                        for j in range(1, n):
                            _, al, th, ti = plant.interpolate(j / n)
                            off = n_cyc * j // n
                            tilt_pts.append((off, enc.tilt(ti)))
                            gim_pts.append((off, enc.gimbal(al)))
                            wheel_pts.append((off, enc.tach(theta_base + th)))
                        # the step's end is the plant's state itself (= interpolate(1.0))
                        tilt_pts.append((n_cyc, enc.tilt(plant.tilt)))
                        gim_pts.append((n_cyc, enc.gimbal(plant.alpha)))
                        wheel_pts.append((n_cyc, enc.tach(theta_base + plant.theta)))
                if stuck:
                    tilt_pts = []
                if n_tilt and tilt_pts:
                    z = rng.standard_normal(len(tilt_pts)) * n_tilt
                    tilt_pts = [(o, p + dz) for (o, p), dz in zip(tilt_pts, z)]
                if n_gim and gim_pts:
                    z = rng.standard_normal(len(gim_pts)) * n_gim
                    gim_pts = [(o, p + dz) for (o, p), dz in zip(gim_pts, z)]
                # ---- serial bytes for this step ----
                uart = []
                if self._tx:
                    data = b"".join(self._tx)
                    self._tx = []
                    uart = [(0, b) for b in data]
                if pty_in:
                    uart += [(0, b) for b in pty_in]
                    pty_in = b""
                i_g, i_w = plant.i_gimbal, plant.i_wheel
                adc = (sense_mv(i_g), sense_mv(i_w))
                levels_hw = mon.after(t0, dt, i_g, i_w, res.events)
                if self.pause_hook:
                    self.pause_hook(step_i, h)
                out = h.step(n_cyc, tilt=tilt_pts, gimbal=gim_pts, wheel=wheel_pts, uart=uart,
                             pokes=pokes, levels=levels, adc_mv=adc)
                step_i += 1
                if self.reply_hook:
                    self.reply_hook(n_cyc, out)
                t1 = (h.ideal - origin) / F_CPU
                if out.floating:
                    mon.floating(t0, dt, out.floating, res.events)
                if out.flags & H.OUT_RESET:
                    res.events.append((t1, "MCU reset"))
                    # timed from the reset itself: to the first control tick, and to the
                    # first step in which the firmware drives the gimbal again
                    resume = [{"t": (c0 + out.reset_offset - origin) / F_CPU, "first_tick_s": None,
                               "driving_s": None}, c0 + out.reset_offset]
                    res.resumes.append(resume[0])
                    # the tick restarts at a new phase: short steps until its first tick
                    # has run, then one step to the new boundary (as at boot)
                    relock = 1 if res.phase_locked else 0
                elif relock == 1 and wval(out, "ticks") == 0:
                    relock = 2      # the C start-up has cleared .bss: `ticks` is this run's
                elif relock == 2 and wval(out, "ticks"):
                    relock = 0
                    if resume is not None:
                        entry = h.ideal - wval(out, "timing")
                        resume[0]["first_tick_s"] = (entry - resume[1]) / F_CPU
                    boundary = h.ideal - wval(out, "timing") + COMMIT_MARGIN
                    while boundary <= h.ideal:
                        boundary += TICK
                    res.events.append((t1, "phase locked again"))
                res.resets = out.resets
                bridge = bridge_from(out, wiring)
                if resume is not None and not out.hold_left and bridge.gimbal_driving():
                    resume[0]["driving_s"] = (h.ideal - resume[1]) / F_CPU
                    resume = None
                # ---- what the MCU sent ----
                if out.uart:
                    data = bytes(b for _, b in out.uart)
                    res.uart_out += data
                    if self.pty is not None:
                        try:
                            os.write(self.pty[0], data)
                        except OSError:
                            pass
                    for fr in rx.feed(data):
                        if fr.type == frames.TELEMETRY:
                            tm_ = frames.parse_telemetry(fr.payload)
                            if tm_ is not None:
                                res.telemetry.append((t1, tm_))
                                if tm_.state != state:
                                    name = frames.STATES[tm_.state] if tm_.state < len(frames.STATES) else str(tm_.state)
                                    res.events.append((t1, "state " + name))
                                    state = tm_.state
                        else:
                            res.replies.append((t1, fr))
                            st_ = frames.reply_state(fr)
                            if st_ is not None and st_ != state:
                                name = frames.STATES[st_] if st_ < len(frames.STATES) else str(st_)
                                res.events.append((t1, "state " + name))
                                state = st_
                            if final_seq is not None and fr.type == frames.STATUS | frames.REPLY \
                                    and fr.seq == final_seq:
                                final_got = True
                            if fr.type == frames.BOOT and len(res.replies) > 1 and self.pty is None \
                                    and fw["telemetry_hz"]:
                                # a restart (after the first boot): ask for telemetry again,
                                # as a host that sees the BOOT frame does
                                self.request(frames.TELEM_RATE, frames.telem_rate_payload(fw["telemetry_hz"]))
                            st = fr.payload[0] if fr.payload else -1
                            res.events.append((t1, "reply 0x%02X status %d" % (fr.type, st)))
                # ---- record: one tuple per step, in COLUMNS order ----
                if tilt_pts:
                    last_tc = math.floor(tilt_pts[-1][1])
                if full_watch:
                    _, _, tk, ft, fg, _, fw_err = watch_fmt.unpack_from(out.watch)
                    # illegal transitions: the firmware's count against the harness's truth
                    # (the firmware's wraps modulo 2^16, the harness's modulo 256: their
                    # step-to-step differences summed; not across a restart)
                    if relock or out.hold_left:
                        last_err = None
                    elif last_err is None:
                        last_err, last_ill = fw_err, out.illegal_gimbal
                    elif fw_err != last_err or out.illegal_gimbal != last_ill:
                        enc_counts[0] += (fw_err - last_err) & 0xFFFF
                        enc_counts[1] += (out.illegal_gimbal - last_ill) & 0xFF
                        last_err, last_ill = fw_err, out.illegal_gimbal
                else:
                    ft = wval(out, "enc_tilt", True) or 0
                    fg = wval(out, "enc_gimbal", True) or 0
                    tk = wval(out, "tick_in")
                    tk = -1 if tk is None else tk
                if out.gimbal_min_gap < min_gap[0]:
                    min_gap[0] = out.gimbal_min_gap
                if out.gimbal_edges > min_gap[1]:
                    min_gap[1] = out.gimbal_edges
                if tk >= 0 and n_cyc == TICK and tk == last_tk and not relock:
                    res.late_ticks += 1
                last_tk = tk
                rows.append((t1, plant.phi, plant.tilt, plant.alpha, plant.phidot, plant.alphadot,
                             plant.Omega * RPM, bridge.gimbal_duty, bridge.gimbal_brake,
                             bridge.wheel_duty, bridge.wheel_brake, F_d, state, last_tc,
                             math.floor(gim_pts[-1][1]), ft, fg, tk, bool(out.pins & PIN_LED)))
                if out.dead:
                    res.dead = True
                    res.events.append((t1, "MCU stopped"))
                    break
                # ---- pacing and the pseudo-terminal ----
                if self.pty is not None:
                    target = wall0 + (h.ideal / F_CPU) / self.speed
                    while True:
                        wait = target - time.perf_counter()
                        r, _, _ = select.select([self.pty[0]], [], [], max(0.0, wait))
                        if r:
                            try:
                                pty_in += os.read(self.pty[0], 4096)
                            except OSError:
                                pass
                        if wait <= 0 or stopping:
                            break
                if self.progress and end_t:
                    now = time.perf_counter()
                    if now - last_progress > 0.25:
                        last_progress = now
                        self.progress(max(0.0, min(1.0, t1 / end_t)))
            res.sim_s = h.ideal / F_CPU
            res.bridges = mon.summary()
            res.gimbal_encoder = {
                "max_edges_per_s": 0.0 if min_gap[0] == 0xFFFFFFFF else F_CPU / max(1, min_gap[0]),
                "max_edges_per_tick": min_gap[1],
                "illegal_firmware": enc_counts[0] if full_watch else None,
                "illegal_harness": enc_counts[1] if full_watch else None,
            }
        finally:
            res.wall_s = time.perf_counter() - wall0
            res.cpu_s = time.process_time() - cpu0
            h.close()
            for s, hnd in old.items():
                signal.signal(s, hnd)
        if self.progress and end_t:
            self.progress(1.0)
        cols = list(zip(*rows)) if rows else [()] * len(COLUMNS)
        res.rows = {c: np.asarray(v) for c, v in zip(COLUMNS, cols)}
        res.stopped = res.stopped or bool(stopping)
        return res


def open_pty():
    """A pseudo-terminal pair in raw mode: (master_fd, slave_path).  The slave stays open
    here too, so the path keeps working while a client closes and reopens it."""
    import tty
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return master, os.ttyname(slave), slave
