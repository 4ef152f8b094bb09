#include "control.h"

#include "config.h"

void control_configure(struct ctl_config *cfg, int16_t k_alpha, int16_t c_alpha,
                       int16_t k_phi, int16_t k_phidot, int16_t m2,
                       uint16_t rate_cutoff_hz, uint16_t duty_max, int16_t gmotor_sign)
{
    cfg->g.k_alpha = k_alpha;
    cfg->g.c_alpha = c_alpha;
    cfg->g.k_phi = k_phi;
    cfg->g.k_phidot = k_phidot;
    cfg->g.m2 = m2;
    cfg->rate_a = rate_coef(rate_cutoff_hz ? rate_cutoff_hz : 1u, CONTROL_HZ);
    cfg->duty_max = (int16_t)(duty_max > CTL_DUTY_TOP ? CTL_DUTY_TOP : duty_max);
    cfg->gmotor_sign = (int8_t)(gmotor_sign < 0 ? -1 : 1);
}

void control_reset(struct ctl_state *st, const struct ctl_input *in)
{
    rate_reset(&st->phi_f, in->phi);
    rate_reset(&st->alpha_f, in->alpha);
}

/* Signed 16x16 -> 32 product: the cast pattern avr-gcc maps onto its
 * widening multiply (__mulhisi3), not a 32x32 one. */
static inline int32_t mul16(int16_t a, int16_t b)
{
    return (int32_t)a * (int32_t)b;
}

int16_t control_law(const struct ctl_gains *g, int16_t duty_max,
                    int16_t phi, int16_t alpha, int16_t phi_rate, int16_t alpha_rate,
                    uint8_t *saturated)
{
    /*
     * Each product lies in [-2^30 + 2^15, 2^30], so a difference of two lies
     * in [-(2^31 - 2^15), 2^31 - 2^15]: no overflow (docs/control.md).
     * pos is Q12 duty, rate is Q14 duty.  Shifting pos by 1 and rate by 3
     * brings both to Q11 with |pos/2| + |rate/8| <= 1.25 * 2^30, and M_2
     * (|m2| <= 2^15, i.e. 2^26 in Q11) still fits: the sum stays below 2^31.
     * The shifts are arithmetic (floor); their error is < 1/2 + 7/8 Q11 steps.
     */
    int32_t pos = mul16(g->k_phi, phi) - mul16(g->k_alpha, alpha);
    int32_t rate = mul16(g->k_phidot, phi_rate) - mul16(g->c_alpha, alpha_rate);
    int32_t acc = (pos >> 1) + (rate >> 3) + (int32_t)g->m2 * ((int32_t)1 << CTL_ACC_Q);
    /* round to nearest duty step: add half a step, then floor */
    acc += (int32_t)1 << (CTL_ACC_Q - 1);
    int32_t lim = (int32_t)duty_max;
    int32_t u = acc >> CTL_ACC_Q;
    uint8_t sat = 0;
    if (u > lim) {
        u = lim;
        sat = 1;
    } else if (u < -lim) {
        u = -lim;
        sat = 1;
    }
    if (saturated)
        *saturated = sat;
    return (int16_t)u;
}

void control_tick(const struct ctl_config *cfg, struct ctl_state *st,
                  const struct ctl_input *in, struct ctl_output *out)
{
    out->phi_rate = rate_update(&st->phi_f, cfg->rate_a, in->phi);
    out->alpha_rate = rate_update(&st->alpha_f, cfg->rate_a, in->alpha);
    out->u = control_law(&cfg->g, cfg->duty_max, in->phi, in->alpha,
                         out->phi_rate, out->alpha_rate, &out->saturated);
    /* |u| <= 799, so the negation cannot overflow */
    out->duty = cfg->gmotor_sign < 0 ? (int16_t)-out->u : out->u;
}
