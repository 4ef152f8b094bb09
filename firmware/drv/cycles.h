/*
 * cycles.h - Timer3 as a free-running CPU cycle counter (clk/1, normal mode,
 * wraps every 65536 cycles = 4.1 ms).  Differences of two reads taken less
 * than 4 ms apart are exact cycle counts.  No interrupts.
 */
#ifndef GYROCART_CYCLES_H
#define GYROCART_CYCLES_H

#include <stdint.h>

void cycles_init(void);

/* Current count.  Reads the 16-bit TCNT3 through the TEMP register: call
 * with interrupts disabled, or from code no interrupt reading a 16-bit
 * Timer1/3 register can preempt (see cycles_now_atomic). */
uint16_t cycles_now(void);

/* Same, with interrupts masked around the 16-bit read. */
uint16_t cycles_now_atomic(void);

#endif
