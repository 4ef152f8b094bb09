"""One HIL run: the firmware in the harness, the plant in this process, in lockstep.

The simulation owns time.  Each exchange is one control tick (1 ms = 16000 cycles):

  1. the bridge inputs the MCU held at the end of the last step (coupling.bridge_from)
     hold for the whole of the next step (the firmware commits commands once per tick,
     and the step boundaries sit just after that commit: phaselock.py);
  2. the plant integrates that step (Plant.step: one RK4 step of 1 ms; the fastest mode,
     the nutation, has w_n dt = 0.04, see docs/sim.md); any plant with the interface
     of plantapi.PlantModel can take its place (Runner(plant=...));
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
         tick has ended (phaselock.PhaseLock);
  hold   initial.hold_s seconds: the tilt encoder is moved through the index to phi0 and
         the gimbal to alpha0 (a person setting the cart up), parameters and TELEM_RATE are
         sent; the flywheel runs as its motor drives it;
  run    from t = 0 the plant is free: phi0, alpha0 and the given rates; ARM at arm_at.

The parts, each in its own module: phaselock (step lengths), faults (injectors by
kind), pushes (the scenario's pushes and encoder noise), recorder (rows: all or a ring, streamed to disk), pacer (the wall clock of a
--pty session).  Runner.run() sets them up; _step() is one step as a sequence of
part calls, in the order that defines the run.

The plant: "c" (default where it is built: the generated C plant, hil/plant) or
"python" (gyrocart.model.plant.Plant, the reference), or any factory.  With the C plant
and the harness in-process, the steps of a cart running free (or held by the
scenario before its release) run in chunks in C
(cloop.LoopEngine, hil_lib_loop: the same steps, bit for bit, without a return to
Python per step); the two plants agree to 1e-9 on every scenario tested.
"""

import collections
import math
import signal
import threading
import time

from ..model.plant import Plant
from ..protocol.messages import MAX_IDS
from . import frames
from . import harness as H
from .coupling import Encoders, Wiring, bridge_from, sense_mv, BridgeMonitor, wheel_supply_scale
from .faults import Faults
from .pushes import Disturbances, Noise
from .pacer import Pacer
from .phaselock import PhaseLock, Watched, watch_layout, F_CPU, TICK
from .recorder import COLUMNS, Recorder  # noqa: F401  (COLUMNS: the rows' columns, for outputs)
from .symbols import data_symbols

DT = TICK / F_CPU
INDEX_LEAD = 5.0              # the tilt starts this many states on the far side of the index
MOVE_S = 0.05                 # setting up the initial pose takes this long
SPIN_DELAY_S = 0.1            # the spin request goes out this long into the hold (after the
                              # firmware's first flywheel speed measurement, a 64-tick window)
PTY_KEEP_S = 60.0             # rows kept in memory of a --pty session (the last minute; all
                              # of them go to the CSV file it streams to)
PTY_KEEP_FRAMES = 10_000      # events, telemetry frames and replies kept of a --pty session
PTY_KEEP_UART = 1 << 20       # bytes of the MCU's output kept of a --pty session
FINAL_QUERY_TICKS = 200       # the longest wait for the firmware's STATUS at the end of a --pty session
N_SUB = 2                     # encoder points per step (docs/sim.md: error < 0.05 count)
RPM = 30.0 / math.pi


class Stop(Exception):
    """SIGTERM or SIGINT during a run: end it cleanly."""


class Run:
    """Everything a run produced: rows (numpy arrays by column), events, telemetry, timing."""

    def __init__(self, scenario, keep_frames=None):
        self.scenario = scenario
        self.rows = {}
        self.rows_total = 0       # rows recorded (more than rows holds when a ring kept the latest)
        # (t, text): state changes, replies, faults; (t, frames.Telemetry); (t, frames.Frame)
        # replies to requests: all, or the latest keep_frames of each
        self.events = [] if keep_frames is None else collections.deque(maxlen=keep_frames)
        self.telemetry = [] if keep_frames is None else collections.deque(maxlen=keep_frames)
        self.replies = [] if keep_frames is None else collections.deque(maxlen=keep_frames)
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
    plant     "c" (the generated C plant), "python" (gyrocart.model.plant.Plant), or a plant
              factory (plantapi.PlantModel: called with the cart and the initial state);
              None: "c" where hil/build has it, else "python"
    loop      the steps of a free (or held) cart in chunks in C (cloop.LoopEngine): None (default) with
              the C plant in-process, False never, True required, "callbacks" with any plant
              called back from C (slow: for the tests that compare it with the runner's steps)
    keep_rows  rows kept in memory (Run.rows): None all of them (default without a pty),
              else a ring of the latest (default with a pty: PTY_KEEP_S seconds of them)
    stream_csv  None, or a path that receives every row as CSV during the run
              (outputs.write_csv's format): a session of any length on disk
    """

    def __init__(self, scenario, elf, eeprom=None, pty=None, speed=1.0, duration=None, pin=True,
                 binary=None, progress=None, pause_hook=None, n_sub=N_SUB, substeps=1,
                 harness_extra=("--duty-sample", "0"), reply_hook=None, hand=None,
                 release_on_drive=None, inprocess=None, reset_hold=None, plant=None,
                 keep_rows=None, stream_csv=None, loop=None):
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
        if plant is None:
            plant = "c" if c_plant_available() else "python"
        if plant == "c":
            if not c_plant_available():
                from ..errors import InputFileError
                raise InputFileError("hil/build: no C plant (build it with `make hil`)")
            from .cloop import LoopCPlant
            plant = LoopCPlant
        elif plant == "python":
            plant = Plant
        elif isinstance(plant, str):
            raise ValueError("plant: 'c', 'python' or a factory, not %r" % plant)
        self.plant_factory = plant
        self.loop = loop
        self.engine = None          # the LoopEngine of the run, if the loop runs
        if keep_rows is None and pty is not None:
            keep_rows = int(PTY_KEEP_S / DT)
        self.keep_rows = keep_rows
        self.stream_csv = stream_csv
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

    def _serial_schedule(self):
        """The requests of the scenario, in time order.  ARM twice (firmware/app.c): in INIT
        it starts the flywheel, in READY it balances.  On a pseudo-terminal the person at
        the other end does all that (nothing is sent for them)."""
        if self.pty is not None:
            return []
        serial = list(self.scn.serial)
        fw, ini = self.scn.firmware, self.scn.initial
        if fw["spin"]:
            serial.append({"t": -ini["hold_s"] + SPIN_DELAY_S, "send": "arm", "params": {}})
        if fw["arm"]:
            serial.append({"t": fw["arm_at"], "send": "arm", "params": {}})
        serial.sort(key=lambda e: e["t"])
        return serial

    def _make_plant(self, **state):
        return self.plant_factory(self.cart, substeps=self.substeps, **state)

    def _open_harness(self, watch):
        # No duty sampling (about 20 % of the harness's time): the phase lock makes the
        # PWM registers at the end of a step the whole next step's duty.
        from . import inproc
        inp = inproc.available(self.binary) if self.inprocess is None else self.inprocess
        make = inproc.InProcessHarness if inp else H.Harness
        h = make(self.elf, eeprom=self.eeprom, watch=watch, pin=self.pin, binary=self.binary,
                 extra=self.harness_extra + ["--reset-hold", str(self.reset_hold)])
        self.res.inprocess = bool(inp)
        self.res.harness_cpu = h.cpu
        return h

    # ---- the run ----
    def run(self):
        scn = self.scn
        # the scenario was checked against a table when loaded; check it against the
        # firmware that runs it, before the harness starts
        from .scenario import check_params
        check_params(scn, self._param_table(), self.elf)
        self.cart = cart = scn.make_cart()
        self.wiring = Wiring.from_scenario(scn.wiring)
        self.enc = enc = Encoders(cart, self.wiring)
        ini = self.ini = scn.initial
        self.ground = math.radians(scn.plant["ground_deg"])
        self.res = res = Run(scn, None if self.pty is None else PTY_KEEP_FRAMES)
        self._tx = []
        self._seq = 0
        self.rx = frames.Receiver()

        watch, where, self.unpack_watch = watch_layout(data_symbols(self.elf), self.elf)
        self.watched = Watched(where)
        res.watched = tuple(where)
        self.lock = PhaseLock(self.watched)

        omega0 = 0.0 if ini["flywheel"] == "rest" else (
            ini["flywheel_rpm"] * math.pi / 30 if ini["flywheel_rpm"] >= 0 else cart.Omega)
        # Held plant: only the flywheel moves (phi, alpha forced after each step).
        self.plant = self._make_plant(phi=0.0, alpha=0.0, Omega=omega0)
        self.theta_base = 0.0
        self.held = True
        self.grounded = False
        self.phi0, self.alpha0 = ini["phi"], ini["alpha"]
        # the index is where the encoder reads 0: at tilt -offset (the sensor's zero error,
        # cart file), not at the upright; the set-up starts on its far side from phi0
        index_at = -enc.tilt_offset
        self.tilt_start = index_at + (-INDEX_LEAD if self.phi0 >= index_at else INDEX_LEAD) / enc.k_tilt
        hold_cycles = int(round(ini["hold_s"] * 1000)) * TICK

        self.dist = Disturbances(scn.disturbances)
        self.faults = Faults(scn.faults, enc, res.events, self.elf)
        self.noise = Noise.from_scenario(scn.seed, scn.noise)
        self.serial, self.si = self._serial_schedule(), 0
        self.end_t = self.duration   # None: until stopped (pty)
        self.recorder = Recorder(self.keep_rows, self.stream_csv)
        self.last_tc, self.last_tk = 0, None
        self.state = -1
        self.stopping = stopping = []
        # The end of a paced session: the state seen last may be old (the person's tool
        # streamed nothing since, and the cart changes state by itself: READY once the
        # flywheel is up, FALLEN), so the runner asks the firmware once more (STATUS)
        # and ends when the reply is in, the plant running on meanwhile.
        self.final_seq, self.final_got, self.final_until = None, False, 0

        def on_signal(signum, frame):
            stopping.append(signum)

        old = {}
        if self.pty is not None:
            for s in (signal.SIGTERM, signal.SIGINT):
                old[s] = signal.signal(s, on_signal)
        elif threading.current_thread() is threading.main_thread():
            # (a run in a worker thread - a campaign's Dask worker - leaves the signals
            # to its process: Python lets only the main thread set handlers)
            old[signal.SIGTERM] = signal.signal(signal.SIGTERM, on_signal)

        h = None
        wall0 = time.perf_counter()
        cpu0 = time.process_time()
        try:
            self.h = h = self._open_harness(watch)
            res.reset_hold_s = self.reset_hold / F_CPU
            self.mon = mon = BridgeMonitor(cart)
            self.levels_hw = H.LVL_GIMBAL_THERMAL | H.LVL_WHEEL_THERMAL   # the bridges' own flag pins
            self.resume = None             # the resume being timed: [dict, reset cycle]
            self.last_err = self.last_ill = None
            self.enc_counts = [0, 0]       # gimbal illegal transitions: firmware, harness truth
            self.min_gap = [0xFFFFFFFF, 0] # gimbal encoder: fewest cycles between edges, most edges in a tick
            self.pacer = None if self.pty is None else Pacer(self.pty[0], self.speed, wall0)
            wall0 = time.perf_counter()
            cpu0 = time.process_time()
            if self.pacer is not None:
                self.pacer.wall0 = wall0
            out = self._boot(h)
            # t = 0 at the release; on a pseudo-terminal t counts from the end of boot and
            # the cart is released when the firmware first drives the gimbal
            self.origin = h.ideal + (0 if self.release_on_drive else hold_cycles)
            for o in self._boot_outs:
                self._uart_out(o, (h.ideal - self.origin) / F_CPU)
            self._boot_outs = []
            self.release = None if self.release_on_drive else self.origin
            self.move_end = h.ideal + int(MOVE_S * F_CPU)
            self.move_start = h.ideal
            # boot-time requests (in order): parameters, telemetry rate
            fw = scn.firmware
            if self.pty is None and fw["telemetry_hz"]:
                self.request(frames.TELEM_RATE, frames.telem_rate_payload(fw["telemetry_hz"]))
            if fw["params"] and self.pty is None:
                self._send_params(fw["params"])
            self.bridge = bridge_from(out, self.wiring)
            self.step_i = 0
            self.last_progress = wall0
            self.engine = engine = self._engine()
            while True:
                if engine is not None:
                    out, ran = engine.run(out)
                    if ran:
                        if out is None:
                            break
                        continue
                out = self._step(out)
                if out is None:
                    break
            res.sim_s = h.ideal / F_CPU
            res.bridges = mon.summary()
            full_watch = self.unpack_watch is not None
            res.gimbal_encoder = {
                "max_edges_per_s": 0.0 if self.min_gap[0] == 0xFFFFFFFF else F_CPU / max(1, self.min_gap[0]),
                "max_edges_per_tick": self.min_gap[1],
                "illegal_firmware": self.enc_counts[0] if full_watch else None,
                "illegal_harness": self.enc_counts[1] if full_watch else None,
            }
        finally:
            res.wall_s = time.perf_counter() - wall0
            res.cpu_s = time.process_time() - cpu0
            self.recorder.close()
            if h is not None:
                h.close()
            for s, hnd in old.items():
                signal.signal(s, hnd)
        if self.progress and self.end_t:
            self.progress(1.0)
        res.rows = self.recorder.rows()
        res.rows_total = self.recorder.n
        res.stopped = res.stopped or bool(stopping)
        return res

    def _engine(self):
        """The loop in C for this run, or None (the runner makes every step)."""
        from .cloop import LoopCPlant, LoopEngine
        from .inproc import InProcessHarness
        loop, inproc = self.loop, isinstance(self.h, InProcessHarness)
        c_plant = self.plant_factory is LoopCPlant
        if loop is False or (loop is None and not (inproc and c_plant and self.unpack_watch)):
            return None
        if self.unpack_watch is None:
            raise ValueError("loop: the loop in C needs the firmware's watched variables")
        if not inproc:
            raise ValueError("loop: the loop in C needs the harness in-process")
        if loop == "callbacks":
            return LoopEngine(self, callbacks=True)
        if not c_plant:
            raise ValueError("loop: the loop in C steps the C plant (plant='c'), or loop='callbacks'")
        return LoopEngine(self)

    # ---- boot: find the tick phase ----
    def _boot(self, h):
        mon, res, enc, hold_s = self.mon, self.res, self.enc, self.ini["hold_s"]
        out = h.step(1, tilt=[(0, enc.tilt(self.tilt_start))], gimbal=[(0, enc.gimbal(0.0))],
                     wheel=[(0, 0.0)])
        if out.hold_left:
            out = h.step(out.hold_left)       # power-on: the start-up time
        if out.floating:
            mon.floating(-hold_s, h.ideal / F_CPU, out.floating, res.events)

        # what the MCU sends before its first tick (the BOOT frame of a quick start-up)
        # is kept for _uart_out once the run's time origin is set
        self._boot_outs = [out]

        def on_out(o, cycles):
            self._boot_outs.append(o)
            if o.floating:
                mon.floating(-hold_s, cycles / F_CPU, o.floating, res.events)

        last = self.lock.boot(h, out, on_out, 40 * TICK + self.reset_hold)
        if last is not self._boot_outs[-1]:
            self._boot_outs.append(last)
        res.phase_locked = self.lock.locked
        return last

    # ---- one step: the parts in order ----
    def _step(self, out):
        """One step after the reply `out`; returns this step's reply, None when the run ends."""
        h = self.h
        c0 = h.ideal
        n_cyc = self.lock.step_cycles(out, c0)
        dt = n_cyc / F_CPU
        t0 = (c0 - self.origin) / F_CPU
        if self._ending(c0, t0):
            return None
        self._hold_or_release(c0, t0)
        tm = t0 + 0.5 * dt
        self._serial_due(tm)
        sf = self.faults.for_step(tm, self.levels_hw)
        F_d = self.dist.force(tm)
        self._plant_step(dt, tm, F_d)
        tilt_pts, gim_pts, wheel_pts = self._encoder_paths(n_cyc, c0, t0, dt)
        if sf.stuck:
            tilt_pts = []
        tilt_pts, gim_pts = self.noise.apply(tilt_pts, gim_pts)
        tilt_pts, gim_pts, wheel_pts = self.noise.apply_edges(tilt_pts, gim_pts, wheel_pts)
        uart = self._uart_in()
        plant = self.plant
        i_g, i_w = plant.i_gimbal, plant.i_wheel
        adc = (sense_mv(i_g), sense_mv(i_w))
        self.levels_hw = self.mon.after(t0, dt, i_g, i_w, self.res.events)
        if self.pause_hook:
            self.pause_hook(self.step_i, h)
        out = h.step(n_cyc, tilt=tilt_pts, gimbal=gim_pts, wheel=wheel_pts, uart=uart,
                     pokes=sf.pokes, levels=sf.levels, adc_mv=adc)
        self.step_i += 1
        if self.reply_hook:
            self.reply_hook(n_cyc, out)
        t1 = (h.ideal - self.origin) / F_CPU
        self._after_reply(out, c0, t0, dt, t1)
        self._uart_out(out, t1)
        self._record(out, n_cyc, t1, F_d, tilt_pts, gim_pts)
        if out.dead:
            self.res.dead = True
            self.res.events.append((t1, "MCU stopped"))
            return None
        if self.pacer is not None:
            self.pacer.wait(h.ideal, self.stopping)
        if self.progress and self.end_t:
            now = time.perf_counter()
            if now - self.last_progress > 0.25:
                self.last_progress = now
                self.progress(max(0.0, min(1.0, t1 / self.end_t)))
        return out

    def _ending(self, c0, t0):
        """True when the run ends before the step at c0 (its duration, or a signal; a
        --pty session first asks the firmware for its STATUS)."""
        end_t, stopping = self.end_t, self.stopping
        if (end_t is not None and t0 >= end_t - 1e-12) or stopping:
            if self.pty is not None and self.final_seq is None:
                # a partial frame from the person's tool would swallow the
                # request: fill it first (FRAME_MAX zeros, never a sync byte)
                self.inject(bytes(frames.FRAME_MAX))
                self.final_seq = self.request(frames.STATUS)
                self.final_until = c0 + FINAL_QUERY_TICKS * TICK
            if self.final_seq is None or self.final_got or c0 >= self.final_until:
                if stopping:
                    self.res.stopped = True
                return True
        return False

    def _hold_or_release(self, c0, t0):
        """The hand (or the scenario's hold) and the release of the plant."""
        hand = self.hand
        if hand is not None and self.held and c0 >= self.move_end:
            if hand.tilt is None:
                hand.start(self.phi0, self.alpha0, t0)
            hand.service(t0, self.plant)
            if hand.released:
                self.release = c0
        elif self.held and self.release_on_drive and c0 >= self.move_end and self.bridge.gimbal_driving():
            self.release = c0
        if self.held and self.release is not None and c0 >= self.release:
            # release: the plant is free from here, at the initial state
            plant = self.plant
            self.theta_base += plant.theta
            if hand is not None:     # let go where the hand has it
                self.phi0, self.alpha0 = plant.phi, plant.alpha
            self.plant = self._make_plant(phi=self.phi0, alpha=self.alpha0, phidot=self.ini["phidot"],
                                          alphadot=self.ini["alphadot"], Omega=plant.Omega)
            self.held = False
            self.res.events.append((t0, "released"))

    def _serial_due(self, tm):
        """The scenario's requests due in the step whose middle is tm."""
        serial = self.serial
        while self.si < len(serial) and serial[self.si]["t"] <= tm:
            self._do_serial(serial[self.si])
            self.res.events.append((serial[self.si]["t"], "sent " + serial[self.si]["send"]))
            self.si += 1

    def _plant_step(self, dt, tm, F_d):
        # the bridges' protection: outputs off (coast) under the current limit or
        # in thermal shutdown
        plant, bridge = self.plant, self.bridge
        g_off, w_off = self.mon.limit(plant, bridge)
        plant.step(dt, 0.0 if g_off else bridge.gimbal_duty, g_off or bridge.gimbal_brake,
                   0.0 if w_off else bridge.wheel_duty * wheel_supply_scale(self.scn.plant, tm),
                   w_off or bridge.wheel_brake, F_d)

    def _encoder_paths(self, n_cyc, c0, t0, dt):
        """The encoders' points over the step: the held pose, the ground, or the plant's
        path (n_sub points on its curve)."""
        plant, enc, tb = self.plant, self.enc, self.theta_base
        if self.held:
            s_end = min(1.0, max(0.0, (c0 + n_cyc - self.move_start) / (self.move_end - self.move_start)))
            phi_h = self.tilt_start + (self.phi0 - self.tilt_start) * s_end
            alpha_h = self.alpha0 * s_end
            hand = self.hand
            if hand is not None and hand.tilt is not None:
                hand.hold(plant, t0 + dt)
            else:
                plant.phi = plant.tilt = phi_h
                plant.alpha = alpha_h
                plant.phidot = plant.alphadot = 0.0
            return ([(n_cyc, enc.tilt(plant.tilt))], [(n_cyc, enc.gimbal(plant.alpha))],
                    [(n_cyc, enc.tach(tb + plant.theta))])
        if not self.grounded and abs(plant.phi) >= self.ground:
            self.grounded = True
            self.res.events.append((t0 + dt, "on the ground"))
        if self.grounded:
            plant.phi = plant.tilt = math.copysign(self.ground, plant.phi)
            plant.phidot = 0.0
            return ([(n_cyc, enc.tilt(plant.tilt))], [(n_cyc, enc.gimbal(plant.alpha))],
                    [(n_cyc, enc.tach(tb + plant.theta))])
        tilt_pts, gim_pts, wheel_pts = [], [], []
        n = self.n_sub if n_cyc == TICK else 1
        for j in range(1, n):
            _, al, th, ti = plant.interpolate(j / n)
            off = n_cyc * j // n
            tilt_pts.append((off, enc.tilt(ti)))
            gim_pts.append((off, enc.gimbal(al)))
            wheel_pts.append((off, enc.tach(tb + th)))
        # the step's end is the plant's state itself (= interpolate(1.0))
        tilt_pts.append((n_cyc, enc.tilt(plant.tilt)))
        gim_pts.append((n_cyc, enc.gimbal(plant.alpha)))
        wheel_pts.append((n_cyc, enc.tach(tb + plant.theta)))
        return tilt_pts, gim_pts, wheel_pts

    def _uart_in(self):
        """The bytes onto the line in this step: queued requests, then the pseudo-terminal's."""
        uart = []
        if self._tx:
            data = b"".join(self._tx)
            self._tx = []
            uart = [(0, b) for b in data]
        if self.pacer is not None:
            uart += [(0, b) for b in self.pacer.take()]
        return uart

    def _after_reply(self, out, c0, t0, dt, t1):
        """Floating outputs, MCU resets (the phase lock, their resume times), the new bridge."""
        res, h = self.res, self.h
        if out.floating:
            self.mon.floating(t0, dt, out.floating, res.events)
        reset = bool(out.flags & H.OUT_RESET)
        if reset:
            res.events.append((t1, "MCU reset"))
            # timed from the reset itself: to the first control tick, and to the
            # first step in which the firmware drives the gimbal again
            self.resume = [{"t": (c0 + out.reset_offset - self.origin) / F_CPU, "first_tick_s": None,
                            "driving_s": None}, c0 + out.reset_offset]
            res.resumes.append(self.resume[0])
        if self.lock.after(out, h, reset):
            if self.resume is not None:
                self.resume[0]["first_tick_s"] = (self.lock.entry - self.resume[1]) / F_CPU
            res.events.append((t1, "phase locked again"))
        res.resets = out.resets
        self.bridge = bridge = bridge_from(out, self.wiring)
        if self.resume is not None and not out.hold_left and bridge.gimbal_driving():
            self.resume[0]["driving_s"] = (h.ideal - self.resume[1]) / F_CPU
            self.resume = None

    def _uart_out(self, out, t1):
        """What the MCU sent: to the pseudo-terminal, parsed into telemetry and replies."""
        if not out.uart:
            return
        res = self.res
        data = bytes(b for _, b in out.uart)
        res.uart_out += data
        if self.pacer is not None:
            self.pacer.send(data)
            if len(res.uart_out) > 2 * PTY_KEEP_UART:
                del res.uart_out[:-PTY_KEEP_UART]
        fw = self.scn.firmware
        for fr in self.rx.feed(data):
            if fr.type == frames.TELEMETRY:
                tm_ = frames.parse_telemetry(fr.payload)
                if tm_ is not None:
                    res.telemetry.append((t1, tm_))
                    self._state(t1, tm_.state)
            else:
                res.replies.append((t1, fr))
                st_ = frames.reply_state(fr)
                if st_ is not None:
                    self._state(t1, st_)
                if self.final_seq is not None and fr.type == frames.STATUS | frames.REPLY \
                        and fr.seq == self.final_seq:
                    self.final_got = True
                if fr.type == frames.BOOT and len(res.replies) > 1 and self.pty is None \
                        and fw["telemetry_hz"]:
                    # a restart (after the first boot): ask for telemetry again,
                    # as a host that sees the BOOT frame does
                    self.request(frames.TELEM_RATE, frames.telem_rate_payload(fw["telemetry_hz"]))
                st = fr.payload[0] if fr.payload else -1
                res.events.append((t1, "reply 0x%02X status %d" % (fr.type, st)))

    def _state(self, t1, st):
        if st != self.state:
            name = frames.STATES[st] if st < len(frames.STATES) else str(st)
            self.res.events.append((t1, "state " + name))
            self.state = st

    def _record(self, out, n_cyc, t1, F_d, tilt_pts, gim_pts, plant=None):
        """The step's row, the encoder checks, late ticks (plant: the state at the step's
        end, if not self.plant's: the loop's recording)."""
        res, lock = self.res, self.lock
        if tilt_pts:
            self.last_tc = math.floor(tilt_pts[-1][1])
        if self.unpack_watch is not None:
            _, _, tk, ft, fg, _, fw_err = self.unpack_watch(out.watch)
            # illegal transitions: the firmware's count against the harness's truth
            # (the firmware's wraps modulo 2^16, the harness's modulo 256: their
            # step-to-step differences summed; not across a restart)
            if lock.relock or out.hold_left:
                self.last_err = None
            elif self.last_err is None:
                self.last_err, self.last_ill = fw_err, out.illegal_gimbal
            elif fw_err != self.last_err or out.illegal_gimbal != self.last_ill:
                self.enc_counts[0] += (fw_err - self.last_err) & 0xFFFF
                self.enc_counts[1] += (out.illegal_gimbal - self.last_ill) & 0xFF
                self.last_err, self.last_ill = fw_err, out.illegal_gimbal
        else:
            w = self.watched
            ft = w.value(out, "enc_tilt", True) or 0
            fg = w.value(out, "enc_gimbal", True) or 0
            tk = w.value(out, "tick_in")
            tk = -1 if tk is None else tk
        min_gap = self.min_gap
        if out.gimbal_min_gap < min_gap[0]:
            min_gap[0] = out.gimbal_min_gap
        if out.gimbal_edges > min_gap[1]:
            min_gap[1] = out.gimbal_edges
        if tk >= 0 and n_cyc == TICK and tk == self.last_tk and not lock.relock:
            res.late_ticks += 1
        self.last_tk = tk
        plant, bridge = self.plant if plant is None else plant, self.bridge
        self.recorder.add((t1, plant.phi, plant.tilt, plant.alpha, plant.phidot, plant.alphadot,
                           plant.Omega * RPM, bridge.gimbal_duty, bridge.gimbal_brake,
                           bridge.wheel_duty, bridge.wheel_brake, F_d, self.state, self.last_tc,
                           math.floor(gim_pts[-1][1]), ft, fg, tk, bool(out.pins & H.PIN_STATUS_LED)))


def c_plant_available():
    """The C plant is built (model.cplant's library).  The loop in C needs the harness
    library besides (the harness in-process); without it the runner steps the C plant."""
    import os
    from ..model.cplant import library_path
    return os.path.isfile(library_path())


def open_pty():
    """A pseudo-terminal pair in raw mode: (master_fd, slave_path).  The slave stays open
    here too, so the path keeps working while a client closes and reopens it."""
    import os
    import tty
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return master, os.ttyname(slave), slave
