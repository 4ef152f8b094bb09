/*
 * quadrature.h - x4 decoding of a quadrature encoder, one call per edge.
 *
 * Pure C99: called from the encoder pin-change interrupts on the MCU and
 * from host tests.  The state is the pair of channel levels, (A << 1) | B.
 * Counting up: 00 -> 01 -> 11 -> 10 -> 00 (B leads A).  A step where both
 * channels changed at once is illegal: the direction is unknown, so the count
 * is left alone, the error counter goes up, and the state follows the pins.
 * The error counter wraps modulo 256: readers take differences, so it never
 * stops counting (the supervisor sums the deltas).
 */
#ifndef GYROCART_QUADRATURE_H
#define GYROCART_QUADRATURE_H

#include <stdint.h>

#define QUAD_ILLEGAL 2   /* quad_step() result for a double transition */

struct quad {
    int16_t count;       /* wraps modulo 2^16; readers take differences */
    uint8_t state;       /* last (A << 1) | B */
    uint8_t errors;      /* illegal transitions seen, modulo 256 */
};

/* Start from the current pin levels, count 0, no errors. */
void quad_init(struct quad *q, uint8_t ab);

/* The step for a move prev -> cur of (A << 1) | B: -1, 0, +1 or QUAD_ILLEGAL. */
int8_t quad_step(uint8_t prev, uint8_t cur);

/* Apply new pin levels; returns what quad_step() returned. */
int8_t quad_update(struct quad *q, uint8_t ab);

#endif
