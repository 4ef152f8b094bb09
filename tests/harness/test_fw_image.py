"""Properties of the firmware image the drivers promise: no floating point, the
interrupt handlers the drivers rely on are in the vector table, the stack paint is in
.init3."""

import re
import subprocess

from gyrocart.hil.symbols import names, read_symbols


def handlers(elf):
    """Vector names with a handler of their own: avr-libc makes every vector a weak alias
    of __bad_interrupt, which a handler (a strong __vector_N) replaces."""
    syms = list(read_symbols(elf))
    bad = {s.address for s in syms if s.name == "__bad_interrupt"}
    return {s.name for s in syms if s.name.startswith("__vector_") and s.address not in bad}


def test_no_soft_float(fw_elf):
    # libgcc's soft-float routines (__addsf3, __mulsf3, __fixsfsi, __floatsisf, ...) and
    # avr-libc's float formatting/maths
    pat = re.compile(r"__\w*[sd]f\d?\w*|__fp_\w+|dtostr\w*|vfprintf\w*|sqrt|sin|cos|atan2?")
    bad = sorted(n for n in names(fw_elf) if pat.fullmatch(n))
    assert not bad, bad


def test_interrupt_handlers_present(fw_elf):
    syms = handlers(fw_elf)
    # ATmega128 vector numbers (avr-libc iom128.h): INT0 1, INT4..7 5..8, TIMER0_COMP 15,
    # USART0_RX 18, USART0_UDRE 19
    for n in (1, 5, 6, 7, 8, 15, 18, 19):
        assert "__vector_%d" % n in syms, "no handler for vector %d" % n


def test_adc_is_polled_not_interrupt_driven(fw_elf):
    # the tick reads the ADC (drv/adc.h): no ADC interrupt (vector 21) to preempt it
    assert "__vector_21" not in handlers(fw_elf)


def test_stack_paint_runs_in_init3(fw_elf):
    out = subprocess.run(["avr-objdump", "-h", "-j", ".text", "-t", str(fw_elf)], check=True,
                         capture_output=True, text=True).stdout
    assert re.search(r"\bstack_paint\b", out)
    dis = subprocess.run(["avr-objdump", "-d", str(fw_elf)], check=True, capture_output=True,
                         text=True).stdout
    # .init3 comes after .init2 (SP set) and before __do_copy_data / __do_clear_bss (.init4)
    order = [m.group(1) for m in re.finditer(r"^[0-9a-f]+ <(__init|stack_paint|__do_copy_data|__do_clear_bss|main)>:", dis, re.M)]
    assert order.index("stack_paint") < order.index("main")
    assert "__do_copy_data" not in order or order.index("stack_paint") < order.index("__do_copy_data")
