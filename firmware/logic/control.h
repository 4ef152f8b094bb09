/*
 * control.h - the balance law, fixed point, one call per control tick.
 *
 *   u = -K_alpha*alpha - C_alpha*alpha_rate + K_phi*phi + K_phidot*phi_rate + M_2 + M_c
 *
 * M_c is the gimbal friction compensation (friction.h), added in the tick
 * before the clamp; control_law() is the law without it.
 *
 * Units and Q formats (derivation and overflow proof: docs/control.md):
 *   phi, alpha        encoder counts, Q0 (int16), after sign/trim (angles.h)
 *   phi_rate, ...     counts per tick, Q8 (int16), from filter.h
 *   K_alpha, K_phi    duty per count,          Q12 (int16): +-8,   step 2.4e-4
 *   C_alpha, K_phidot duty per (count/tick),   Q6  (int16): +-512, step 1.6e-2
 *   M_2               duty, Q0
 *   u                 duty steps, rounded to nearest, saturated to +-duty_max
 *
 * The sum is formed in a Q11 duty accumulator from 16x16->32 products only
 * (cheap on the AVR), with no division and no float, and cannot overflow
 * for any int16 inputs and gains (tests/firmware/unit/test_control.c checks the
 * extremes).  Result vs the exact real-valued law: |u - sat(u_exact)| <=
 * 1/2 + 11/16384 duty for the law itself, plus M_c's own error (friction.h,
 * < 4.9e-3 duty); the rate filters add at most (|C_alpha| + |K_phidot|) / 2^14 duty.
 *
 * The four gains live in struct ctl_gains so a later gain schedule (speed ->
 * gains, interpolated in the tick) can rewrite cfg->g directly; M_2 and the
 * saturation are precomputed into accumulator units by control_set_law().
 */
#ifndef GYROCART_CONTROL_H
#define GYROCART_CONTROL_H

#include <stdint.h>

#include "logic/filter.h"
#include "logic/friction.h"

#define CTL_KPOS_Q   12   /* K_alpha, K_phi */
#define CTL_KRATE_Q  6    /* C_alpha, K_phidot */
#define CTL_ACC_Q    11   /* accumulator */
#define CTL_DUTY_TOP 799  /* |duty_max| ceiling: Timer1 TOP */

struct ctl_gains {
    int16_t k_alpha;    /* Q12 duty/count */
    int16_t c_alpha;    /* Q6 duty/(count/tick) */
    int16_t k_phi;      /* Q12 duty/count */
    int16_t k_phidot;   /* Q6 duty/(count/tick) */
};

struct ctl_config {
    struct ctl_gains g;
    int32_t bias;       /* M_2 * 2^11 + 2^10: M_2 and the rounding half step, Q11 */
    int32_t acc_hi;     /* (duty_max + 1) * 2^11: at or above, u = +duty_max */
    int32_t acc_lo;     /* -duty_max * 2^11: below, u = -duty_max */
    int16_t m2;         /* duty, as configured */
    int16_t duty_max;   /* 0..CTL_DUTY_TOP */
    uint16_t rate_a;    /* rate filter coefficient, Q16 (rate_coef) */
    int8_t gmotor_sign; /* +1 or -1: gimbal motor wiring */
    struct fric_config fric; /* friction compensation (friction.h); none after control_configure */
};

struct ctl_state {
    struct rate_filter phi_f;
    struct rate_filter alpha_f;
    struct fric_state fric;
};

struct ctl_input {
    int16_t phi;        /* tilt, counts (angles.h: tilt_phi) */
    int16_t alpha;      /* gimbal, counts (angles.h: gimbal_alpha) */
};

struct ctl_output {
    int16_t u;          /* law output, duty, saturated, in the paper's M_u sense */
    int16_t duty;       /* u times the motor sign: what the gimbal PWM gets */
    int16_t phi_rate;   /* counts/tick Q8 */
    int16_t alpha_rate; /* counts/tick Q8 */
    uint8_t saturated;  /* 1 if |u| was clipped to duty_max */
};

/* Fill *cfg from parameter values (raw table units), with no friction
 * compensation (friction_configure(&cfg->fric, ...) sets it).  Out-of-range values
 * are clamped (duty_max to 0..CTL_DUTY_TOP, sign to +-1, cutoff to >= 1):
 * the parameter store validates first, this is the last line.  Not for the
 * tick: it computes the filter coefficient. */
void control_configure(struct ctl_config *cfg, int16_t k_alpha, int16_t c_alpha,
                       int16_t k_phi, int16_t k_phidot, int16_t m2,
                       uint16_t rate_cutoff_hz, uint16_t duty_max, int16_t gmotor_sign);

/* The law's part of the configuration alone: gains, M_2 (any int16) and
 * duty_max (clamped to 0..CTL_DUTY_TOP).  No division; cheap. */
void control_set_law(struct ctl_config *cfg, const struct ctl_gains *g, int16_t m2,
                     uint16_t duty_max);

/* Start the rate filters at rest at the given angles, the dither at k = 0 and the
 * observer from zero (observer_restart: its residues, below one step, are kept - zero
 * from the C start-up in the firmware). */
void control_reset(struct ctl_state *st, const struct ctl_input *in);

/* The law alone on given rates (no state), with cfg's gains, M_2 and
 * duty_max.  Saturated to +-duty_max; *saturated (may be NULL) set if clipped. */
int16_t control_law(const struct ctl_config *cfg, int16_t phi, int16_t alpha,
                    int16_t phi_rate, int16_t alpha_rate, uint8_t *saturated);

/* One control tick: update the rate filters from the new angles and apply
 * the law with the friction compensation (which advances its k).  Always call it every tick (also when not balancing) so the
 * rates are settled when balance is armed; the supervisor decides whether
 * out->duty reaches the motor. */
void control_tick(const struct ctl_config *cfg, struct ctl_state *st,
                  const struct ctl_input *in, struct ctl_output *out);

/* The same with the gains g instead of cfg->g (the gain schedule's, schedule.h). */
void control_tick_gains(const struct ctl_config *cfg, const struct ctl_gains *g,
                        struct ctl_state *st, const struct ctl_input *in, struct ctl_output *out);

#endif
