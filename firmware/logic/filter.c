#include "logic/filter.h"

/*
 * a = 1 - exp(-w), w = 2*pi*fc/fs, without float or exp():
 * b(v) = 1 - exp(-v) obeys b(2v) = b(v) * (2 - b(v)).  Start from a tiny
 * v = w / 2^K with the series b = v - v^2/2 + v^3/6 (error < v^4/24, far
 * below one Q30 step), then double K times.  The doubling never enlarges
 * the relative error (d b'/b' = (2-2b)/(2-b) * d b/b), so the result is
 * good to a few Q30 steps before the final rounding to Q16.
 */
#define COEF_K      10
#define Q30_ONE     (1UL << 30)

static uint32_t mul_q30(uint32_t x, uint32_t y)
{
    return (uint32_t)(((uint64_t)x * y) >> 30);
}

uint16_t rate_coef(uint16_t cutoff_hz, uint16_t rate_hz)
{
    if (cutoff_hz == 0 || rate_hz == 0)
        return 0;
    if (cutoff_hz > rate_hz)        /* beyond fs: a is 1 - exp(-2pi) or more */
        return 65535u;
    /* w = 2*pi*fc/fs in Q28, <= 2*pi*2^28 < 2^31 since fc <= fs; 32-bit only */
    uint32_t w_q28 = (TWO_PI_Q28 / rate_hz) * cutoff_hz;
    /* v = w / 2^K in Q30 = w_Q28 * 4 / 2^K; v < 2*pi/1024 */
    uint32_t v = w_q28 >> (COEF_K - 2);
    uint32_t v2 = mul_q30(v, v);
    uint32_t v3 = mul_q30(v2, v);
    uint32_t b = v - v2 / 2u + v3 / 6u;
    for (int i = 0; i < COEF_K; i++)
        b = mul_q30(b, 2u * Q30_ONE - b);   /* b < 1, so 2 - b < 2: no overflow */
    uint32_t a = (b + (1UL << 13)) >> 14;   /* Q30 -> Q16, rounded */
    return a > 65535u ? 65535u : (uint16_t)a;
}

void rate_reset(struct rate_filter *f, int16_t now)
{
    f->last = now;
    f->y = 0;
    f->frac = 0;
}

int16_t rate_update(struct rate_filter *f, uint16_t a, int16_t now)
{
    return rate_step(f, a, now);
}
