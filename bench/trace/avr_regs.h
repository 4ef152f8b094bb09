/* avr_regs.h - data-space addresses and the tick vector for the cycle tracer
 * (values from avr-libc's <avr/iom128.h>, see avr_regs.c). */
#ifndef GYROCART_BENCH_AVR_REGS_H
#define GYROCART_BENCH_AVR_REGS_H

#include <stdint.h>

struct trace_regs {
    uint16_t ocr1al, ocr1bl, tccr1a;   /* the PWM update: OCR1x low bytes (the 16-bit write's
                                        * second, committing access) and the COM bits */
    uint16_t tccr1b, tcnt1l, tcnt1h;   /* Timer1 start / restart: the PWM period's phase */
    uint16_t ramend;
    uint8_t tick_vector;               /* TIMER0_COMP: the control tick */
};

extern const struct trace_regs trace_regs;

#endif
