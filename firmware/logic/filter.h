/*
 * filter.h - rate estimate: first-order low-pass of the per-tick difference
 * of an encoder count.  Pure C99, integer only, no division in the tick.
 *
 *   x[n] = 256 * clamp(count[n] - count[n-1], -RATE_DIFF_MAX, RATE_DIFF_MAX)
 *   y[n] = y[n-1] + a * (x[n] - y[n-1])          (y: counts/tick, Q8)
 *
 * a = 1 - exp(-2*pi*fc/CONTROL_HZ) (the pole of a sampled first-order
 * low-pass) is held in Q16 and computed by rate_coef() outside the tick.
 * The product a*(x - y) keeps its fractional part (the `frac` residue) from
 * tick to tick, so the filter has no dead band: the output stays within one
 * Q8 step of the exact real-valued filter (proof in docs/control.md, test in
 * tests/firmware/unit/test_filter.c).
 */
#ifndef GYROCART_FILTER_H
#define GYROCART_FILTER_H

#include <stdint.h>

#include "logic/mul16.h"

#define RATE_Q          8       /* rates are counts per tick in Q8 */
/* 2*pi in Q28: 6.283185307 * 2^28 = 1686629713.1 (rate_coef; observer.c) */
#define TWO_PI_Q28      1686629713UL
/* |per-tick difference| clamp.  With |x|, |y| <= 256*63 + 1 the error
 * x - y always fits int16 (|x - y| <= 32257), so the tick needs no 32-bit
 * compare.  63 counts/tick is 63000 counts/s: 55 rad/s of tilt, 49 rad/s
 * of gimbal at 1273 counts/rad - far beyond any real motion. */
#define RATE_DIFF_MAX   63

struct rate_filter {
    int16_t last;    /* count at the previous tick */
    int16_t y;       /* output, counts/tick Q8 */
    uint16_t frac;   /* fractional residue of a*(x - y), Q16 of one Q8 step */
};

/* Coefficient a in Q16 for a cutoff of cutoff_hz at rate_hz ticks/s.
 * Integer arithmetic only (used when parameters change, not in the tick).
 * Returns 0 for cutoff_hz == 0 and saturates at 65535 (a < 1 always). */
uint16_t rate_coef(uint16_t cutoff_hz, uint16_t rate_hz);

/* Start at rest at count `now` (output 0). */
void rate_reset(struct rate_filter *f, int16_t now);

/* One tick: take the new count, return the filtered rate (counts/tick, Q8). */
int16_t rate_update(struct rate_filter *f, uint16_t a, int16_t now);

/* The same, inline, for the control tick (one implementation: rate_update
 * calls this). */
TICK_INLINE int16_t rate_step(struct rate_filter *f, uint16_t a, int16_t now)
{
    /* wrapping difference of a wrapping counter */
    int16_t d = (int16_t)(uint16_t)((uint16_t)now - (uint16_t)f->last);
    f->last = now;
    if (d > RATE_DIFF_MAX)
        d = RATE_DIFF_MAX;
    else if (d < -RATE_DIFF_MAX)
        d = -RATE_DIFF_MAX;
    /* x = 256 d; y stays within one step of a convex combination of past
     * x, so |y| <= 256*63 + 1 and |x - y| <= 32257 fits int16 */
    int16_t e = (int16_t)((int16_t)(d * 256) - f->y);
    /* |a*e| < 2^16 * 2^15 = 2^31; + frac < 2^16 still fits int32 */
    int32_t acc = mul_su16(e, a) + (int32_t)f->frac;
    /* arithmetic shift = floor; the low 16 bits are the residue 0..65535 */
    f->y = (int16_t)(f->y + (int16_t)(acc >> 16));
    f->frac = (uint16_t)((uint32_t)acc & 0xFFFFu);
    return f->y;
}

#endif
