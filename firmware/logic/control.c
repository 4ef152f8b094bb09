#include "logic/control.h"

#include "config.h"
#include "logic/mul16.h"

void control_set_law(struct ctl_config *cfg, const struct ctl_gains *g, int16_t m2,
                     uint16_t duty_max)
{
    int32_t lim = duty_max > CTL_DUTY_TOP ? CTL_DUTY_TOP : (int32_t)duty_max;
    cfg->g = *g;
    cfg->m2 = m2;
    cfg->duty_max = (int16_t)lim;
    /* multiplications, not shifts: m2 may be negative */
    cfg->bias = (int32_t)m2 * ((int32_t)1 << CTL_ACC_Q) + ((int32_t)1 << (CTL_ACC_Q - 1));
    cfg->acc_hi = (lim + 1) * ((int32_t)1 << CTL_ACC_Q);
    cfg->acc_lo = -lim * ((int32_t)1 << CTL_ACC_Q);
}

void control_configure(struct ctl_config *cfg, int16_t k_alpha, int16_t c_alpha,
                       int16_t k_phi, int16_t k_phidot, int16_t m2,
                       uint16_t rate_cutoff_hz, uint16_t duty_max, int16_t gmotor_sign)
{
    struct ctl_gains g = {k_alpha, c_alpha, k_phi, k_phidot};
    control_set_law(cfg, &g, m2, duty_max);
    cfg->rate_a = rate_coef(rate_cutoff_hz ? rate_cutoff_hz : 1u, CONTROL_HZ);
    cfg->gmotor_sign = (int8_t)(gmotor_sign < 0 ? -1 : 1);
    friction_configure(&cfg->fric, 0, 1, 0, 0, 1);
    observer_configure(&cfg->fric.obs, 0, 0, 0, 0, 0);
}

void control_reset(struct ctl_state *st, const struct ctl_input *in)
{
    rate_reset(&st->phi_f, in->phi);
    rate_reset(&st->alpha_f, in->alpha);
    friction_restart(&st->fric);
}

/* The observer's step out of line: inline, its registers made the whole tick keep a
 * frame and spill, about 110 cycles more even with it off; called, the off path
 * is the law's as before and the on path pays the call. */
static __attribute__((noinline)) void observer_call(const struct obs_config *c, struct obs_state *st,
                                                       uint16_t rate_a, int16_t r, int16_t s, int16_t dr)
{
    observer_step(c, st, rate_a, r, s, dr);
}

/*
 * The law.  Each product lies in [-2^30 + 2^15, 2^30], so a difference of
 * two lies in [-(2^31 - 2^15), 2^31 - 2^15]: no overflow (docs/control.md).
 * pos is Q12 duty, rate is Q14 duty.  Shifting pos by 1 and rate by 3 brings
 * both to Q11 with |pos/2| + |rate/8| <= 1.25 * 2^30, and the bias
 * (|M_2| <= 2^15, so |bias| <= 2^26 + 2^10) still fits: |a| < 2^31.
 * The shifts are arithmetic (floor): error < 1/2 + 7/8 Q11 steps.
 * M_c, the friction compensation (|M_c| < 2^27 + 2^22, friction.h), and the
 * observer's f^ (|f^| < 2^21, observer.h) still fit:
 * |a| < 1.25 * 2^30 + 2^26 + 2^10 + 2^27 + 2^22 + 2^21 < 1.45 * 2^30.
 * Saturation is decided on the Q11 sum, so the final shift by 11 runs on a
 * value that fits 21 bits: a byte move and a 16-bit shift by 3.
 */
TICK_INLINE int16_t law(const struct ctl_config *c, const struct ctl_gains *g, int16_t phi,
                        int16_t alpha, int16_t phi_rate, int16_t alpha_rate, struct fric_state *fs,
                        uint8_t *saturated)
{
    int32_t pos = msub_ss16(mul_ss16(g->k_phi, phi), g->k_alpha, alpha);
    int32_t rate = msub_ss16(mul_ss16(g->k_phidot, phi_rate), g->c_alpha, alpha_rate);
    int32_t a = (pos >> 1) + (rate >> 3) + c->bias;
    /* the friction compensation, last: pos and rate are dead, fewer registers live */
    if (fs) {
        a += friction_step(&c->fric, fs, alpha_rate);
        /* the observer's f^ of this tick (tick() ran its step): |f^| <= L, < 2^21 in Q11 */
        if (c->fric.obs.on)
            a += fs->obs.f >> 1;
    }
    if (a >= c->acc_hi) {
        *saturated = 1;
        return c->duty_max;
    }
    if (a < c->acc_lo) {
        *saturated = 1;
        return (int16_t)-c->duty_max;
    }
    *saturated = 0;
    /* a in [-lim*2^11, (lim+1)*2^11): a >> 8 fits int16; floor(floor(a/2^8)/2^3) = floor(a/2^11) */
    return (int16_t)((int16_t)(a >> 8) >> 3);
}

/* The law and the control tick at -O2 (the rest of the image is -Os): the
 * tick's version takes 481 cycles instead of 525 (host/gyrocart/bench/run.py, whole tick
 * ISR median -44), and the image is even 32 bytes smaller.  Same arithmetic: the
 * results are bit-identical (tests/firmware/avr/test_control_avr.py). */
#if defined(__AVR__)
#define CONTROL_FAST __attribute__((optimize("O2")))
#else
#define CONTROL_FAST    /* host builds: clang (the fuzzers) has no such attribute */
#endif

CONTROL_FAST
int16_t control_law(const struct ctl_config *cfg, int16_t phi, int16_t alpha,
                    int16_t phi_rate, int16_t alpha_rate, uint8_t *saturated)
{
    uint8_t s;
    int16_t u = law(cfg, &cfg->g, phi, alpha, phi_rate, alpha_rate, 0, &s);   /* no M_c */
    if (saturated)
        *saturated = s;
    return u;
}

TICK_INLINE void tick(const struct ctl_config *cfg, const struct ctl_gains *g, struct ctl_state *st,
                      const struct ctl_input *in, struct ctl_output *out)
{
    out->phi_rate = rate_step(&st->phi_f, cfg->rate_a, in->phi);
    int16_t r0 = st->alpha_f.y;
    out->alpha_rate = rate_step(&st->alpha_f, cfg->rate_a, in->alpha);
    /* the observer's step before the law, which reads its f^ from memory: nothing of
     * it stays in registers across the law.  Both rates are within 256*63 + 1 of 0
     * (filter.h): their step fits int16. */
    if (cfg->fric.obs.on)
        observer_call(&cfg->fric.obs, &st->fric.obs, cfg->rate_a, out->alpha_rate, out->phi_rate,
                      (int16_t)(out->alpha_rate - r0));
    out->u = law(cfg, g, in->phi, in->alpha, out->phi_rate, out->alpha_rate, &st->fric, &out->saturated);
    /* the observer's M of the next tick: the law's output after the clamp */
    st->fric.obs.u = out->u;
    /* |u| <= 799, so the negation cannot overflow */
    out->duty = cfg->gmotor_sign < 0 ? (int16_t)-out->u : out->u;
}

CONTROL_FAST
void control_tick(const struct ctl_config *cfg, struct ctl_state *st,
                  const struct ctl_input *in, struct ctl_output *out)
{
    tick(cfg, &cfg->g, st, in, out);
}

CONTROL_FAST
void control_tick_gains(const struct ctl_config *cfg, const struct ctl_gains *g,
                        struct ctl_state *st, const struct ctl_input *in, struct ctl_output *out)
{
    tick(cfg, g, st, in, out);
}
