/*
 * tach.h - flywheel tachometer: Timer2 counts rising edges on its T2 pin
 * (PD7) in hardware, so a fast wheel costs no interrupt per edge.
 *
 * The 8-bit counter is read once per control tick; the difference to the
 * previous read is the number of edges in that tick.  It holds up to 255
 * edges per tick (255 kHz at 1 kHz ticks), far above the wheel's rate, and
 * the synchronizer of the T pin needs pulses longer than 1/F_CPU anyway.
 */
#ifndef GYROCART_TACH_H
#define GYROCART_TACH_H

#include <stdint.h>

void tach_init(void);

/* Edges since the previous call (call once per tick, from the tick only). */
uint8_t tach_edges_since_last(void);

/* Raw free-running 8-bit count, for diagnostics. */
uint8_t tach_raw(void);

#endif
