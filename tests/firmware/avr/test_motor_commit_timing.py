"""motors_commit() leaves at least 1 us (16 cycles at 16 MHz) between a DIRECTION/BRAKE
write and a PWM change, as the LMD18200-family bridges ask: counted on the disassembly of
the ELF that is flashed (straight-line code with interrupts off, so its cycles are exact).

A PWM change is a write of the PWM port (the pin level while OC1x is disconnected) or of
TCCR1A (the COM bits); a DIR/BRAKE change is a write of the DIR/BRAKE port.  The timer's
own edges are kept apart from DIR/BRAKE changes by the driver's plan (a connected channel
never changes DIR/BRAKE), which test_hil_outputs.py checks through the pins.
"""

import re
import subprocess

from gyrocart.hil import board
from repo_paths import FW_ELF, ROOT

F_CPU = board.clock().f_cpu   # firmware/board.h
GAP = F_CPU // 1_000_000
PORTB, PORTC, TCCR1A = 0x18, 0x15, 0x2F     # I/O addresses (ATmega128, iom128.h)
PWM_PORTS = {PORTB, TCCR1A}

# ATmega128 instruction cycles (AVR instruction set manual) for what the commit uses.
ONE = {"in", "out", "ldi", "or", "and", "andi", "ori", "com", "mov", "dec", "eor", "nop"}
TWO = {"ld", "ldd", "lds", "st", "std", "sts", "adiw", "sbiw", "rjmp", "movw"}


def commit_code(elf=FW_ELF):
    dis = subprocess.run(["avr-objdump", "-d", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    body = dis.split("<motors_commit>:\n", 1)[1].split("\n\n", 1)[0]
    code = []
    for line in body.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(\S+)\s*([^;]*)", line)
        if m:
            code.append((int(m.group(1), 16), m.group(2), m.group(3).strip()))
    return code


def write_times(code):
    """(cycle at which each `out` to an I/O register takes effect, register), running the
    code once from the top; `ldi r, N / dec r / brne .-4` is avr-gcc's delay loop."""
    t, out, i = 0, [], 0
    while i < len(code):
        _, op, args = code[i]
        if op == "ret":
            break
        if op == "ldi" and i + 2 < len(code) and code[i + 1][1] == "dec" and code[i + 2][1] == "brne":
            n = int(args.split(",")[1], 0)
            t += 1 + 3 * n - 1
            i += 3
            continue
        if op in ONE:
            t += 1
        elif op in TWO:
            t += 2
        else:
            raise AssertionError("motors_commit: %s is not straight-line code this test knows" % op)
        if op == "out":
            out.append((t, int(args.split(",")[0], 0)))
        i += 1
    return out


def gaps(code):
    w = write_times(code)
    return [abs(ta - tb) for ta, ra in w if ra == PORTC for tb, rb in w if rb in PWM_PORTS]


def test_dir_brake_writes_are_1us_from_every_pwm_write():
    code = commit_code()
    w = write_times(code)
    g = gaps(code)
    assert min(g) >= GAP, (w, g)


def test_dir_brake_of_a_connected_channel_come_before_its_pwm():
    """A channel the timer drives after the commit gets its DIR/BRAKE before the PWM is
    connected (a DIR/BRAKE write at least 1 us before the first PWM write), one left to
    the PORT gets them after its PWM has stopped (a DIR/BRAKE write at least 1 us after the
    last), so no timer edge of a connected PWM comes within 1 us of a DIR/BRAKE change."""
    w = write_times(commit_code())
    pwm = [t for t, r in w if r in PWM_PORTS]
    dirb = [t for t, r in w if r == PORTC]
    assert any(t <= min(pwm) - GAP for t in dirb), w
    assert any(t >= max(pwm) + GAP for t in dirb), w



def test_second_gap_holds_the_work_motors_c_counts():
    """motors.c derives the second gap's padding from BRIDGE_GAP_CYCLES and the cycles of
    work it states for that gap (MOTOR_GAP2_WORK_CYCLES): the ELF's gap from the TCCR1A
    write to the last DIR/BRAKE write must be that work plus that padding, so the stated
    count is the one the compiler produced."""
    src = (ROOT / "firmware" / "drv" / "motors.c").read_text()
    work = int(re.search(r"#define MOTOR_GAP2_WORK_CYCLES (\d+)UL", src).group(1))
    w = write_times(commit_code())
    last_com = max(t for t, r in w if r == TCCR1A)
    last_dirb = max(t for t, r in w if r == PORTC)
    assert last_dirb - last_com == work + max(0, GAP - work), (w, work)
