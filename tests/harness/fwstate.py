"""Decoders of the firmware's RAM structures the HIL tests watch.

Layouts mirror firmware/drv/*.c and *.h (avr-gcc packs structs without padding).
If a struct changes there, change it here: the size checks in watch() catch most drifts.
"""

import struct

import hilclient

TICK = 16000   # cycles per control tick
BOOT = 160000  # a fixed start-up allowance, only where nothing is watched (boot() is better)
BOOT_MAX = 40 * TICK   # start-up takes ~70k cycles (EEPROM record, configuration)

# name: (format, field names)
LAYOUTS = {
    "enc_tilt": ("<hBH", "count state errors"),           # struct quad
    "enc_gimbal": ("<hBH", "count state errors"),
    "enc_tilt_at_index": ("<h", "value"),
    "enc_index_seen": ("<B", "value"),
    "enc_index_rejected": ("<B", "value"),
    "timing": ("<6H", "cycles_last cycles_max interval_last interval_max late overruns"),
    "tick_in": ("<IhhBHhHBBHHHB", "tick tilt tilt_at_index index_seen tilt_errors gimbal "
                "gimbal_errors wheel_edges thermal adc0 adc1 cycles_prev deadline_missed"),
    "ticks": ("<I", "value"),
    "tach_last": ("<B", "value"),
    "reset_mcucsr": ("<B", "value"),
    "reset_keep": ("<HHB18sH", "magic resets valid data crc"),   # reset.c struct keep
    # the last tick's decision: struct cart_out, the last member of app.c's
    # struct cart `cart` (logic/cart.h), so it sits at the end of that symbol
    "last_out": ("<BhBhBHBBhhhhhh", "gimbal_mode gimbal_duty wheel_mode wheel_duty state fault "
                 "result tilt_ref phi alpha phi_rate alpha_rate u wheel_rpm"),
    "keep_loaded_valid": ("<B", "value"),
    "uart_st": ("<3H", "framing overrun rx_full"),
    "uart_rx": ("<HBBB", "buf head tail mask"),
    # motors.c struct motor_cmd
    "cmd_gimbal": ("<HBBBBBB", "ocr com pwm dir brake early early_bits"),
    "cmd_wheel": ("<HBBBBBB", "ocr com pwm dir brake early early_bits"),
}

# Watched names that are the last member of a bigger variable: name -> variable.
MEMBERS_AT_END = {"last_out": "cart"}


class Watched:
    """Watch a set of firmware variables; decode them from a step result."""

    def __init__(self, syms, names):
        self.names = list(names)
        self.spec = []
        for n in self.names:
            fmt, fields = LAYOUTS[n]
            if n in MEMBERS_AT_END:
                addr, whole = syms[MEMBERS_AT_END[n]]
                size = struct.calcsize(fmt)
                addr += whole - size
            else:
                addr, size = syms[n]
            if struct.calcsize(fmt) != size:
                raise AssertionError("%s is %d bytes in the ELF, %d in fwstate.LAYOUTS"
                                     % (n, size, struct.calcsize(fmt)))
            self.spec.append((addr, size))

    def decode(self, result):
        out = {}
        for n, raw in zip(self.names, result.watch):
            fmt, fields = LAYOUTS[n]
            vals = struct.unpack(fmt, raw)
            names = fields.split()
            out[n] = vals[0] if names == ["value"] else dict(zip(names, vals))
        return out


def start(elf, syms, names, **kw):
    """The harness on elf, watching names (and always `ticks`, for boot())."""
    names = list(names)
    if "ticks" not in names:
        names.append("ticks")
    w = Watched(syms, names)
    h = hilclient.Hil(elf, watch=w.spec, **kw)
    return h, w


def boot(h, w, chunk=TICK // 4, **first):
    """Step until the firmware has (re)started and run its first control tick: `ticks`
    seen at 0 (power-on RAM, or .bss cleared by the C start-up after a reset), then
    above 0.  `first` goes with the first step (e.g. initial encoder positions at
    offset 0).  Returns the last StepResult."""
    done, cleared = 0, False
    while done < BOOT_MAX:
        r = h.step(chunk, **first)
        first = {}
        done += chunk
        ticks = w.decode(r)["ticks"]
        cleared = cleared or ticks == 0
        if cleared and ticks > 0:
            return r
    raise AssertionError("no control tick within %d cycles of start" % BOOT_MAX)
