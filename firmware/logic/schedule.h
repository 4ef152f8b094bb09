/*
 * schedule.h - the balance law's gains scheduled on the flywheel speed.
 *
 * The closed loop depends on the flywheel's angular momentum H = Omega I_G33:
 * gains good at 5000 rpm are unstable at 2000 rpm on the scaled cart.  The
 * parameters hold up to SCHED_MAX points (speed rpm -> the four gains, in the
 * law's raw units, control.h); point 0 is (wheel_arm, k_alpha, c_alpha,
 * k_phi, k_phidot), so the arming speed is the table's lowest point and a
 * one-point table (sched_n = 1, the default) is the single gain set.
 *
 * In the tick the gains are interpolated LINEARLY between the two points
 * around the measured speed, and held at the end point's gains outside the
 * table, with no division: sched_configure() (main loop) precomputes per
 * segment recip = floor(2^24 / span), span = rpm[i+1] - rpm[i] >= 256, and
 * each gain's step dg = g[i+1] - g[i] (validated to fit int16), and the tick
 * forms, for d = rpm - rpm[i] in [1, span),
 *     f = (d * recip) >> 8                 the position in the segment, Q16, 7 <= f < 2^16
 *     g = g[i] + ((dg * f + 2^15) >> 16)
 * from 16x16 -> 32 products only (one per gain, one for f).  |dg f| < 2^31:
 * no overflow; |dg f / 2^16| < |dg|, so g lies between the two points' gains
 * (each segment monotonic, as f is monotonic in d) and the gains at the points
 * are exact (d = 0 takes the point itself).
 * Error against the exact linear interpolation: f is low by at most
 * d/256 + 1 Q16 steps (< 36 for spans up to 9000 rpm), so |g - exact| <=
 * 1/2 + |dg| * 36 / 65536 raw steps.
 * The tick recomputes the gains only when the measured speed (updated every
 * 16 ticks) or the configuration has changed (cart.c).
 */
#ifndef GYROCART_SCHEDULE_H
#define GYROCART_SCHEDULE_H

#include <stdint.h>
#include <string.h>

#include "logic/control.h"
#include "logic/mul16.h"
#include "logic/params.h"

#define SCHED_MAX       4
#define SCHED_MIN_SPAN  256   /* rpm between neighbouring points: recip fits 16 bits */

/* sched_check() verdicts */
#define SCHED_OK            0u
#define SCHED_E_COUNT       1u   /* sched_n outside 1..SCHED_MAX */
#define SCHED_E_ORDER       2u   /* speeds not strictly increasing by >= SCHED_MIN_SPAN */
#define SCHED_E_STEP        3u   /* a gain changes by more than 32767 raw steps between neighbours */

struct sched {
    uint8_t n;                          /* points in use, 1..SCHED_MAX */
    int16_t rpm[SCHED_MAX];
    struct ctl_gains g[SCHED_MAX];
    uint16_t recip[SCHED_MAX - 1];      /* floor(2^24 / span), clamped to 65535 */
    struct ctl_gains dg[SCHED_MAX - 1]; /* g[i+1] - g[i], each within int16 */
    uint8_t gen;                        /* changes with every sched_configure(): the tick's cache key */
};

/* The points' speeds as the parameters give them (point 0: wheel_arm). */
static inline void sched_speeds(const struct params *p, int16_t rpm[SCHED_MAX])
{
    rpm[0] = (int16_t)p->WHEEL_ARM;
    rpm[1] = (int16_t)p->SCHED1_RPM;
    rpm[2] = (int16_t)p->SCHED2_RPM;
    rpm[3] = (int16_t)p->SCHED3_RPM;
}

/* Gain k (0 k_alpha, 1 c_alpha, 2 k_phi, 3 k_phidot) of point i, by parameter
 * id: point 0's gains are ids K_ALPHA.., point i's follow SCHEDi_RPM (the
 * layout is checked at compile time in schedule.c). */
static inline int16_t sched_param_gain(const struct params *p, uint8_t i, uint8_t k)
{
    uint8_t id = (uint8_t)(i == 0 ? PARAM_K_ALPHA + k : PARAM_SCHED1_KA + 5u * (i - 1u) + k);
    return (int16_t)params_get(p, id);
}

/* SCHED_OK if the parameters' table is usable: 1 <= sched_n <= SCHED_MAX,
 * each used point's speed at least SCHED_MIN_SPAN above the one before, and
 * no gain changing by more than 32767 raw steps between neighbours (the
 * tick's step fits int16).  Inline here so that the dispatcher (proto.c),
 * which validates sets with it, links without schedule.c.  Main loop only. */
static inline uint8_t sched_check(const struct params *p)
{
    if (p->SCHED_N < 1u || p->SCHED_N > SCHED_MAX)
        return SCHED_E_COUNT;
    int16_t rpm[SCHED_MAX];
    sched_speeds(p, rpm);
    for (uint8_t i = 1; i < p->SCHED_N; i++) {
        /* speeds are 0..9000 (param_table.h), so the difference fits int16 */
        if (rpm[i] - rpm[i - 1] < SCHED_MIN_SPAN)
            return SCHED_E_ORDER;
        for (uint8_t k = 0; k < 4u; k++) {
            int32_t d = (int32_t)sched_param_gain(p, i, k) - sched_param_gain(p, (uint8_t)(i - 1u), k);
            if (d > INT16_MAX || d < -INT16_MAX)
                return SCHED_E_STEP;
        }
    }
    return SCHED_OK;
}

/* Parameters -> table (main loop: divides).  A table sched_check() refuses
 * (only possible for values that bypassed the protocol's check) becomes the
 * one-point table of point 0. */
void sched_configure(struct sched *s, const struct params *p);

/* a + dg f / 2^16, rounded: the step of one gain at position f of its segment. */
TICK_INLINE int16_t sched_step(int16_t a, int16_t dg, uint16_t f)
{
    return (int16_t)(a + (int16_t)((mul_su16(dg, f) + 0x8000L) >> 16));
}

/* The gains at a measured speed (tick: no division). */
_Static_assert(sizeof(struct ctl_gains) == 4u * sizeof(int16_t), "struct ctl_gains is not four int16_t");
TICK_INLINE void sched_gains(const struct sched *s, int16_t rpm, struct ctl_gains *out)
{
    uint8_t i = (uint8_t)(s->n - 1u);
    while (i > 0 && rpm < s->rpm[i])
        i--;
    /* now rpm >= rpm[i], or i == 0 (at or below the lowest point) */
    if (i == s->n - 1u || rpm <= s->rpm[i]) {
        *out = s->g[i];
        return;
    }
    uint16_t d = (uint16_t)(rpm - s->rpm[i]);           /* 1 .. span-1 < 2^15 */
    uint16_t f = (uint16_t)((uint32_t)mul_su16((int16_t)d, s->recip[i]) >> 8);
    /* the four gains in a loop (as arrays: struct ctl_gains is four int16_t,
     * copied, not aliased): a quarter of the code of four inline steps, and
     * this runs at most one tick in 16 */
    int16_t a[4], dg[4], g[4];
    memcpy(a, &s->g[i], sizeof a);
    memcpy(dg, &s->dg[i], sizeof dg);
    for (uint8_t k = 0; k < 4u; k++)
        g[k] = sched_step(a[k], dg[k], f);
    memcpy(out, g, sizeof g);
}

#endif
