"""PWM, DIR/BRAKE, LED, THERMAL FLAG inputs, ADC and the flywheel tachometer, through the pins.

Until the control glue exists, the firmware commands nothing by itself but duty 0; the
motor tests write a command into the driver's command record (cmd_gimbal/cmd_wheel, as a
debugger would) and check what motors_commit() makes of it at the next tick: the Timer1
registers read back by the harness, and the DIR/BRAKE pins.
"""

import struct

import fwstate
import hilclient as hc
from fwstate import BOOT, TICK

DRIVE, BRAKE, COAST = 0, 1, 2
TOP = 799


def command(syms, name, mode, dir_, mag):
    addr, size = syms[name]
    return [(addr + i, b) for i, b in enumerate(struct.pack("<BBH", mode, dir_, mag))]


def test_startup_is_duty_zero_brake_low(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, ["cmd_gimbal"])
    with h:
        r = h.step(BOOT)
        assert r.pwm_top == TOP                      # fast PWM mode 14, clock running: 20 kHz
        assert (r.gimbal_high, r.wheel_high) == (0, 0)
        assert r.pins & (hc.PIN_GIMBAL_DIR | hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_DIR | hc.PIN_WHEEL_BRAKE) == 0


def test_commanded_duty_dir_brake_coast(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, ["cmd_gimbal", "cmd_wheel"])
    with h:
        h.step(BOOT)
        cases = [
            # (gimbal cmd, wheel cmd) -> expected (gimbal_high, wheel_high, pins)
            ((DRIVE, 1, 400), (DRIVE, 0, 1), 401, 2, hc.PIN_GIMBAL_DIR),
            ((DRIVE, 0, 799), (BRAKE, 0, 0), 800, 800, hc.PIN_WHEEL_BRAKE),
            ((COAST, 0, 0), (DRIVE, 1, 100), 0, 101, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_DIR),
            ((BRAKE, 0, 0), (COAST, 0, 0), 800, 0, hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_BRAKE),
            ((DRIVE, 0, 0), (DRIVE, 0, 0), 0, 0, 0),
        ]
        mask = hc.PIN_GIMBAL_DIR | hc.PIN_GIMBAL_BRAKE | hc.PIN_WHEEL_DIR | hc.PIN_WHEEL_BRAKE
        for g, wcmd, eg, ew, pins in cases:
            pokes = command(syms, "cmd_gimbal", *g) + command(syms, "cmd_wheel", *wcmd)
            h.step(TICK, pokes=pokes)                # the next tick commits it
            r = h.step(TICK)                          # a whole step at the new output
            assert (r.gimbal_high, r.wheel_high, r.pins & mask) == (eg, ew, pins), (g, wcmd)
            # time average over the step: constant, so equal to the end value
            assert r.n_duty_samples == TICK // 800
            assert r.gimbal_high_sum == eg * r.n_duty_samples
            assert r.wheel_high_sum == ew * r.n_duty_samples


def test_duty_average_sees_a_change_mid_step(fw_elf, syms):
    """The commit happens at the tick, inside a step spanning several ticks; the average
    over the step lies strictly between the old and new duty."""
    h, w = fwstate.start(fw_elf, syms, ["cmd_gimbal"])
    with h:
        h.step(BOOT)
        r = h.step(4 * TICK, pokes=command(syms, "cmd_gimbal", DRIVE, 1, 600))
        assert r.gimbal_high == 601
        avg = r.gimbal_high_sum / r.n_duty_samples
        assert 0 < avg < 601


def test_status_led_blinks_at_1hz(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, [])
    with h:
        levels = []
        for _ in range(25):                       # 2.5 s in 100 ms steps
            r = h.step(100 * TICK)
            levels.append(bool(r.pins & hc.PIN_STATUS_LED))
        toggles = sum(a != b for a, b in zip(levels, levels[1:]))
        assert 4 <= toggles <= 5                  # every 500 ticks


def test_thermal_flags_and_adc_reach_the_tick(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, ["tick_in"])
    with h:
        h.step(BOOT)
        s = w.decode(h.step(3 * TICK, adc_mv=(754, 2500)))["tick_in"]
        assert s["thermal"] == 0
        # ADC = Vin * 1024 / Vref (datasheet), Vref = AVCC = 5 V; allow the 1 LSB of rounding
        assert abs(s["adc0"] - 754 * 1024 / 5000) <= 1
        assert abs(s["adc1"] - 2500 * 1024 / 5000) <= 1
        s = w.decode(h.step(2 * TICK, levels=hc.LVL_WHEEL_THERMAL))["tick_in"]
        assert s["thermal"] == 0x01                 # gimbal flag asserted (pin low)
        s = w.decode(h.step(2 * TICK, levels=hc.LVL_GIMBAL_THERMAL))["tick_in"]
        assert s["thermal"] == 0x02
        s = w.decode(h.step(2 * TICK, levels=0))["tick_in"]
        assert s["thermal"] == 0x03


def test_flywheel_tach_counts_in_timer2(fw_elf, syms):
    """7.25 pulses per tick: Timer2 (clocked from T2) counts every rising edge; the tick's
    per-tick edge count is 7 or 8 and sums to the pulses given."""
    h, w = fwstate.start(fw_elf, syms, ["tick_in", "tach_last"])
    with h:
        s = w.decode(h.step(BOOT))
        start = s["tach_last"]
        pos, per_tick = 0.0, []
        for _ in range(40):
            pos += 7.25
            s = w.decode(h.step(TICK, wheel=[(TICK, pos)]))
            per_tick.append(s["tick_in"]["wheel_edges"])
        s = w.decode(h.step(2 * TICK))
        assert set(per_tick[2:]) <= {7, 8}
        assert (s["tach_last"] - start) % 256 == int(pos) % 256
