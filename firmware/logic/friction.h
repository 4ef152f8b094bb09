/*
 * friction.h - the gimbal friction compensation, added to the balance law's
 * sum before the duty clamp (control.h), fixed point, one step per tick.
 *
 *   M_c = ff_coulomb * clamp(rate / ff_width, -1, 1)   smoothed sign of the gimbal rate
 *       + ff_viscous * rate                            viscous part
 *       + dither * s(k)                                square wave: s = +1 for
 *                                                      dither_ticks ticks, then -1, ...
 *
 * rate is the law's filtered gimbal rate (counts/tick Q8, control.h) and k
 * counts the ticks since the gimbal was last not driven (friction_restart):
 * s = +1 on the first balancing tick.  The host's SI definition is
 * gyrocart.model.compensation; its conversion to these units is
 * gyrocart.hil.gains.compensation_to_raw.
 *
 * The disturbance observer (observer.h) is the fourth part: its configuration and
 * state live here (friction_restart restarts it), control.c runs its step.
 *
 * Parameters (param_table.h), raw units:
 *   ff_coulomb, dither  duty, Q4 (ff_coulomb 0..256 duty, dither 0..799 duty)
 *   ff_width            counts/tick, Q12 (1/32 .. 2 counts/tick)
 *   ff_viscous          duty per (count/tick), Q6 (the unit of c_alpha)
 *   dither_ticks        ticks, 1..255
 *
 * The result is in the law's Q11 duty accumulator.  No division and no float
 * in the tick: friction_configure() (main loop) turns ff_coulomb / ff_width
 * into a slope, and the tick multiplies the rate by it inside the band
 * |rate| < ff_width and takes +-ff_coulomb outside it.  Error against the exact
 * real-valued M_c, in duty (docs/control.md; tests/firmware/unit/test_friction.c):
 *   |M_c,fixed - M_c| <= (|rate| / 2 + 1) / 2^11   inside the band (|rate| <= 511 Q8:
 *                                                   < 0.125 duty; 0.006 at the
 *                                                   default width, |rate| <= 24)
 *                     <  1 / 2^11                   outside it,
 * and |M_c,fixed| < 2^27 + 2^22 (Q11) for any int16 rate and parameter values.
 */
#ifndef GYROCART_FRICTION_H
#define GYROCART_FRICTION_H

#include <stdint.h>

#include "logic/mul16.h"
#include "logic/observer.h"

#define FRIC_MAG_Q       4     /* ff_coulomb, dither: duty Q4 */
#define FRIC_WIDTH_Q     12    /* ff_width: counts/tick Q12 */
#define FRIC_VISC_Q      6     /* ff_viscous: duty per (count/tick) Q6 */
/* The ranges keep the slope ff_coulomb / ff_width (Q11 duty per Q8 rate step) in
 * 16 bits, so the band is one 16x16 product: ff_coulomb <= 256 duty (20 times the
 * friction of the scaled cart's gearhead), 1/32 <= ff_width <= 2 counts/tick. */
#define FRIC_COULOMB_MAX 4095
#define FRIC_DITHER_MAX  12784 /* 799 duty */
#define FRIC_WIDTH_MIN   128
#define FRIC_WIDTH_MAX   8191

struct fric_config {
    int32_t coulomb;     /* ff_coulomb in Q11 duty */
    int32_t dither;      /* dither in Q11 duty */
    uint16_t slope;      /* ff_coulomb 2^11 / ff_width, rounded: Q11 duty per Q8 rate step */
    int16_t band;        /* ceil(ff_width / 16): |rate| >= band is outside the smoothing band */
    int16_t viscous;     /* Q6 */
    uint8_t ticks;       /* dither_ticks, >= 1 */
    uint8_t terms;       /* FRIC_T_*: the nonzero terms besides the dither */
    struct obs_config obs; /* the disturbance observer (observer.h), its own configure */
};
#define FRIC_T_COULOMB 1u
#define FRIC_T_VISCOUS 2u

struct fric_state {
    uint8_t n;           /* ticks done in this half period */
    uint8_t neg;         /* 0: s = +1, 1: s = -1 */
    struct obs_state obs; /* the disturbance observer's, restarted with the dither */
};

/* From the parameters (raw units).  Out-of-range values are clamped (magnitudes
 * to 0..FRIC_MAG_MAX, viscous to 0..32767, width and ticks to >= 1): the
 * parameter store validates first, this is the last line.  Divides: not for the
 * tick. */
void friction_configure(struct fric_config *c, uint16_t ff_coulomb, uint16_t ff_width,
                        uint16_t ff_viscous, uint16_t dither, uint8_t dither_ticks);

/* k = 0 again: the next step gives s = +1, and the observer starts from f^ = 0
 * (cart_tick calls it on every tick that follows one in which the gimbal was not
 * driven). */
TICK_INLINE void friction_restart(struct fric_state *st)
{
    st->n = 0;
    st->neg = 0;
    observer_restart(&st->obs);
}

/* M_c in Q11 duty for the filtered gimbal rate (counts/tick Q8); advances k. */
TICK_INLINE int32_t friction_step(const struct fric_config *c, struct fric_state *st, int16_t rate)
{
    int32_t m = st->neg ? -c->dither : c->dither;
    /* >=: a dither_ticks lowered live ends the half period at once */
    if (++st->n >= c->ticks) {
        st->n = 0;
        st->neg ^= 1u;
    }
    /* the terms that are zero cost nothing (the default is the dither alone) */
    if (c->terms & FRIC_T_COULOMB) {
        if (rate >= c->band)
            m += c->coulomb;
        else if (rate <= (int16_t)-c->band)
            m -= c->coulomb;
        else    /* |rate| < band: Q8 rate x Q11 slope = Q11 duty, |.| <= ff_coulomb 2^7 + 2^10 */
            m += mul_su16(rate, c->slope);
    }
    if (c->terms & FRIC_T_VISCOUS)  /* Q6 x Q8 = Q14 duty; >> 3 to Q11 (floor) */
        m += mul_ss16(c->viscous, rate) >> 3;
    return m;
}

#endif
