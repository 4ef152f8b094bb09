/*
 * observer.h - the disturbance observer on the gimbal axis, fixed point, one
 * step per tick: an estimate f^ of the torque the nominal gimbal model
 *
 *     k5 alphadd = M - C_m alphadot + H phidot - f
 *
 * does not explain (the gearhead's friction, whatever its size and shape),
 * added to the law's sum before the duty clamp (control.h) so that the gimbal
 * sees the torque the law asks for.  With Q a first-order low-pass of bandwidth
 * f_Q, f^ = Q(M - C_m alphadot + H phidot) - k5 s Q(alphadot), in discrete time
 * (the host's SI model: gyrocart.model.compensation.ObserverModel, the measured
 * comparison in docs/friction.md):
 *
 *   m_k  = m_k-1 + A (u_k-1 - m_k-1)        the law's applied output of the tick
 *                                           before (after the clamp: no wind-up),
 *                                           through the rate filter (A = rate_a), to
 *                                           match the rates' lag
 *   w_k  = m_k - C_m r_k + H s_k            r, s: the law's filtered gimbal and
 *                                           tilt rates (counts/tick)
 *   f^_k = clamp(f^_k-1 + a (w_k - f^_k-1) - G (r_k - r_k-1), -L, L)
 *
 * with a = 1 - exp(-2 pi f_Q / f_tick) and G = (1 - a) k5 2 pi f_Q / f_tick.
 * This is q <- q + a (m - C_m r + H s + g r - q), f^ = q - g r with g = k5 / tau,
 * tau = 1 / (2 pi f_Q), written for f^ itself: no state holds the large g r, the
 * state is the bounded estimate, and the limit L on it is a limit on f^ that
 * cannot wind up.  f^ starts at 0 (observer_restart, with the dither); since the
 * rate's step r_k - r_k-1 is what enters, a gimbal already moving then kicks
 * nothing.  H is for the design wheel speed (the cart file's): docs/friction.md
 * measures the observer at rest with the wheel 20 % slower.
 *
 * Parameters (param_table.h), raw units:
 *   obs_hz   f_Q, Hz (0: off; then nothing runs and f^ = 0)
 *   obs_k5   k5, duty per (count/tick^2), Q4 (0 .. 2048)
 *   obs_cm   C_m, duty per (count/tick), Q4 (0 .. 2048)
 *   obs_h    H, duty per (tilt count/tick), Q4 (signed)
 *   obs_max  L, duty, Q4 (0 .. 799)
 * observer_configure() (main loop) turns them into a (rate_coef, Q16), G (Q4)
 * and L.  No division and no float in the tick.
 *
 * Fixed point (docs/control.md; tests/firmware/unit/test_observer.c): m is Q4
 * duty with a Q16 residue (filter.h's low-pass on x = 16 u); f^ is Q12 duty with
 * a Q16 residue, the unit of the products C_m r, H s, G dr (Q4 x Q8), so they
 * enter exactly, and m enters as a byte move (m 2^8); a (w - f^) is a 32 x 16
 * product from two 16 x 16 ones, exact with its residue; the law gets f^ >> 1
 * (Q11).  Against the exact real-valued recursion above (with the firmware's a,
 * A, G and the parameters' values):
 *     |f^_Q12 / 2^12 - f^| <= 1/16 + 1/2^11 duty   (the m filter's one Q4 step,
 *                                                   the residue)
 *     |f^_Q11 / 2^11 - f^| <= 1/16 + 1/2^10 duty   (+ the shift's floor), 0.0635,
 * for any bandwidth; every intermediate fits int32 for rates as the rate filter
 * makes them (|r|, |s| <= 256*63 + 1, so |dr| <= 2 (256*63 + 1)), |u| <= 799
 * and any parameter values (observer_step below; docs/control.md).
 */
#ifndef GYROCART_OBSERVER_H
#define GYROCART_OBSERVER_H

#include <stdint.h>

#include "logic/mul16.h"

#define OBS_HZ_MAX   500    /* f_Q <= f_tick / 2 */
#define OBS_K5_Q     4      /* obs_k5: duty per (count/tick^2) Q4 */
#define OBS_COEF_Q   4      /* obs_cm, obs_h: duty per (count/tick) Q4 */
#define OBS_G_Q      4      /* G: duty per (count/tick) Q4 */
#define OBS_G_MAX    12055  /* G <= k5 / e for obs_k5 <= 32767 (observer.c) */
#define OBS_MAX_MAX  12784  /* obs_max: 799 duty, Q4 */

struct obs_config {
    int32_t lim;         /* L in Q12 duty */
    uint16_t a;          /* a in Q16 (rate_coef(obs_hz)) */
    int16_t cm;          /* C_m, Q4 */
    int16_t h;           /* H, Q4 */
    int16_t g;           /* G = (1 - a) k5 2 pi f_Q / f_tick, Q4 (<= k5 / e <= OBS_G_MAX) */
    uint8_t on;          /* obs_hz != 0 */
};

struct obs_state {
    int32_t f;           /* f^, Q12 duty */
    uint16_t ffrac;      /* f^'s residue, Q16 of one Q12 step */
    int16_t m;           /* m, Q4 duty */
    uint16_t mfrac;      /* m's residue, Q16 of one Q4 step */
    int16_t u;           /* the law's (clamped) output of the tick before, duty */
};

/* From the parameters (raw units), at CONTROL_HZ.  Out-of-range
 * values are clamped (obs_hz to OBS_HZ_MAX, obs_k5 and obs_cm to 32767, obs_max to
 * OBS_MAX_MAX): the parameter store validates first, this is the last line.  Not
 * for the tick (rate_coef, a 64-bit product). */
void observer_configure(struct obs_config *c, uint16_t obs_hz, uint16_t obs_k5, uint16_t obs_cm,
                        int16_t obs_h, uint16_t obs_max);

/* f^ = 0, m = 0, u = 0: the start at arming (friction_restart calls it).  The two
 * residues are left as they are: below one step of f^ and m, they are what the exact
 * recursion would round away, and zeroing them would cost every undriven tick. */
TICK_INLINE void observer_restart(struct obs_state *st)
{
    st->f = 0;
    st->m = 0;
    st->u = 0;
}

/*
 * One step: the new f^ in st->f (Q12 duty; the law adds st->f >> 1, Q11).  rate_a: the
 * law's rate filter coefficient (A, Q16); r, s: the filtered gimbal and tilt rates
 * (counts/tick Q8, |.| <= 256*63 + 1 = 16129 as the filter makes them); dr = r_k -
 * r_k-1 (|dr| <= 32258).  The caller stores the law's clamped output in st->u after
 * the step (control.c).  Bounds (|u| <= 799, any configuration):
 *   |16 u - m| <= 25569                                       int16
 *   |H s - C_m r| <= 32768 * 16129 + 32767 * 16129 < 2^30     Q12, one msub
 *   |e| = |w - f^| < 2^30 + 2^21.7 + 2^21.7 < 1.01 * 2^30     (|m 2^8|, |L| < 2^21.7)
 *   a e = a (e >> 16) 2^16 + a (e & 0xFFFF): |e >> 16| <= 16250, a (e >> 16) < 1.01 * 2^30;
 *         a (e & 0xFFFF) + ffrac <= (2^16 - 1)^2 + 2^16 - 1 < 2^32 (uint32)
 *   |G dr| <= 12055 * 32258 < 0.37 * 2^30                     Q12
 *   |f^ + a e / 2^16 - G dr| < 2^21.7 + 1.01 * 2^30 + 2^16 + 0.37 * 2^30 < 1.39 * 2^30,
 * then clamped to +-L.
 */
TICK_INLINE void observer_step(const struct obs_config *c, struct obs_state *st, uint16_t rate_a,
                                  int16_t r, int16_t s, int16_t dr)
{
    /* m: filter.h's low-pass with its residue (no dead band), on x = 16 u */
    int16_t em = (int16_t)((int16_t)(st->u * 16) - st->m);
    int32_t am = mul_su16(em, rate_a) + (int32_t)st->mfrac;
    st->m = (int16_t)(st->m + (int16_t)(am >> 16));
    st->mfrac = (uint16_t)((uint32_t)am & 0xFFFFu);
    /* w - f^ in Q12: H s - C_m r (Q4 x Q8, exact), m Q4 * 2^8 */
    int32_t e = msub_ss16(mul_ss16(c->h, s), c->cm, r) + (int32_t)st->m * 256 - st->f;
    /* a e / 2^16 with its residue: the high half signed, the low half unsigned */
    uint32_t lo = mul_uu16((uint16_t)((uint32_t)e & 0xFFFFu), c->a) + st->ffrac;
    int32_t f = st->f + mul_su16((int16_t)(e >> 16), c->a) + (int32_t)(lo >> 16);
    /* - G dr: Q4 x Q8 = Q12, exact */
    f -= mul_ss16(c->g, dr);
    st->ffrac = (uint16_t)(lo & 0xFFFFu);
    if (f > c->lim) {
        f = c->lim;
        st->ffrac = 0;
    } else if (f < -c->lim) {
        f = -c->lim;
        st->ffrac = 0;
    }
    st->f = f;
}

#endif
