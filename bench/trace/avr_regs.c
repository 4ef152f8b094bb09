/*
 * avr_regs.c - the few ATmega128 addresses the cycle tracer needs, from
 * avr-libc's own <avr/iom128.h> (as hil/m128_regs.c does for the harness),
 * so the tracer and the firmware cannot disagree.
 */
#define _AVR_IO_H_
#define _SFR_IO8(io)    ((io) + 0x20)
#define _SFR_IO16(io)   ((io) + 0x20)
#define _SFR_MEM8(mem)  (mem)
#define _SFR_MEM16(mem) (mem)
#include <avr/iom128.h>

#include "avr_regs.h"

const struct trace_regs trace_regs = {
    .ocr1al = OCR1AL, .ocr1bl = OCR1BL, .tccr1a = TCCR1A,
    .tccr1b = TCCR1B, .tcnt1l = TCNT1L, .tcnt1h = TCNT1H,
    .ramend = RAMEND,
    .tick_vector = TIMER0_COMP_vect_num,
};
