/*
 * control_float.c - BENCHMARK ONLY, never linked into the shipped firmware:
 * firmware/logic/control.c with the balance law in avr-libc float, for the
 * fixed/float comparison of `make bench`.  host/gyrocart/bench/run.py links it into an
 * otherwise identical firmware (it replaces firmware/logic/control.c) and
 * measures it the same way as the shipped ELF.
 *
 * The law is the same as control.h's, in the same units:
 *   u = K_phi/2^12 phi - K_alpha/2^12 alpha + K_phidot/2^14 phi_rate
 *       - C_alpha/2^14 alpha_rate + M_2,
 * rounded to nearest (floor(u + 1/2)) and saturated to +-duty_max exactly as the
 * fixed-point law decides it (u + 1/2 >= duty_max + 1 -> +duty_max,
 * u + 1/2 < -duty_max -> -duty_max).  The gains are converted to float once
 * (control_set_law), not per tick.  struct ctl_config (firmware/logic/control.h,
 * not changed for a benchmark) has no room for them, so they live beside it in
 * a two-slot table keyed by the config's address (app.c keeps two configs).
 * The rate filters are the shipped ones (filter.h).
 */
#include "logic/control.h"

#include "config.h"

struct law_f {
    const struct ctl_config *owner;
    float k_phi, k_alpha, k_phidot, c_alpha, m2_half, top, bottom;
};

static struct law_f law_slots[2];

static struct law_f *slot_for(const struct ctl_config *cfg)
{
    if (law_slots[1].owner == cfg)
        return &law_slots[1];
    return &law_slots[0];
}

void control_set_law(struct ctl_config *cfg, const struct ctl_gains *g, int16_t m2,
                     uint16_t duty_max)
{
    int32_t lim = duty_max > CTL_DUTY_TOP ? CTL_DUTY_TOP : (int32_t)duty_max;
    cfg->g = *g;
    cfg->m2 = m2;
    cfg->duty_max = (int16_t)lim;
    cfg->bias = (int32_t)m2 * ((int32_t)1 << CTL_ACC_Q) + ((int32_t)1 << (CTL_ACC_Q - 1));
    cfg->acc_hi = (lim + 1) * ((int32_t)1 << CTL_ACC_Q);
    cfg->acc_lo = -lim * ((int32_t)1 << CTL_ACC_Q);

    struct law_f *s = law_slots[0].owner == cfg || !law_slots[0].owner ? &law_slots[0]
                      : law_slots[1].owner == cfg || !law_slots[1].owner ? &law_slots[1]
                      : &law_slots[0];
    s->owner = cfg;
    s->k_phi = (float)g->k_phi / 4096.0f;
    s->k_alpha = (float)g->k_alpha / 4096.0f;
    s->k_phidot = (float)g->k_phidot / 16384.0f;
    s->c_alpha = (float)g->c_alpha / 16384.0f;
    s->m2_half = (float)m2 + 0.5f;
    s->top = (float)(lim + 1);
    s->bottom = (float)-lim;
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
}

void control_reset(struct ctl_state *st, const struct ctl_input *in)
{
    rate_reset(&st->phi_f, in->phi);
    rate_reset(&st->alpha_f, in->alpha);
    friction_restart(&st->fric);
}

/* The law in float: four products, three sums, rounding and saturation. */
static inline __attribute__((always_inline))
int16_t law_with(const struct law_f *f, const struct ctl_config *c, int16_t phi, int16_t alpha,
                 int16_t phi_rate, int16_t alpha_rate, float mc, uint8_t *saturated)
{
    float v = f->k_phi * (float)phi - f->k_alpha * (float)alpha
              + f->k_phidot * (float)phi_rate - f->c_alpha * (float)alpha_rate + f->m2_half + mc;
    if (v >= f->top) {
        *saturated = 1;
        return c->duty_max;
    }
    if (v < f->bottom) {
        *saturated = 1;
        return (int16_t)-c->duty_max;
    }
    *saturated = 0;
    int16_t t = (int16_t)v;            /* toward zero; |v| < 800 fits */
    if ((float)t > v)
        t--;                           /* floor */
    return t;
}

static inline __attribute__((always_inline))
int16_t law(const struct ctl_config *c, int16_t phi, int16_t alpha,
            int16_t phi_rate, int16_t alpha_rate, float mc, uint8_t *saturated)
{
    return law_with(slot_for(c), c, phi, alpha, phi_rate, alpha_rate, mc, saturated);
}

int16_t control_law(const struct ctl_config *cfg, int16_t phi, int16_t alpha,
                    int16_t phi_rate, int16_t alpha_rate, uint8_t *saturated)
{
    uint8_t s;
    int16_t u = law(cfg, phi, alpha, phi_rate, alpha_rate, 0.0f, &s);
    if (saturated)
        *saturated = s;
    return u;
}

void control_tick(const struct ctl_config *cfg, struct ctl_state *st,
                  const struct ctl_input *in, struct ctl_output *out)
{
    out->phi_rate = rate_step(&st->phi_f, cfg->rate_a, in->phi);
    out->alpha_rate = rate_step(&st->alpha_f, cfg->rate_a, in->alpha);
    /* the friction compensation as the shipped tick adds it (fixed point, friction.h) */
    float mc = (float)friction_step(&cfg->fric, &st->fric, out->alpha_rate) * (1.0f / 2048.0f);
    out->u = law(cfg, in->phi, in->alpha, out->phi_rate, out->alpha_rate, mc, &out->saturated);
    out->duty = cfg->gmotor_sign < 0 ? (int16_t)-out->u : out->u;
}

/* The tick with the gain schedule's gains (control.h): the float gains precomputed
 * for cfg are used when g is cfg's own gains (a one-point table, as in the default
 * scenario the benchmark runs), and converted here otherwise. */
void control_tick_gains(const struct ctl_config *cfg, const struct ctl_gains *g,
                        struct ctl_state *st, const struct ctl_input *in, struct ctl_output *out)
{
    const struct law_f *f = slot_for(cfg);
    struct law_f other;
    if (g->k_alpha != cfg->g.k_alpha || g->c_alpha != cfg->g.c_alpha || g->k_phi != cfg->g.k_phi ||
        g->k_phidot != cfg->g.k_phidot) {
        other = *f;
        other.k_phi = (float)g->k_phi / 4096.0f;
        other.k_alpha = (float)g->k_alpha / 4096.0f;
        other.k_phidot = (float)g->k_phidot / 16384.0f;
        other.c_alpha = (float)g->c_alpha / 16384.0f;
        f = &other;
    }
    out->phi_rate = rate_step(&st->phi_f, cfg->rate_a, in->phi);
    out->alpha_rate = rate_step(&st->alpha_f, cfg->rate_a, in->alpha);
    float mc = (float)friction_step(&cfg->fric, &st->fric, out->alpha_rate) * (1.0f / 2048.0f);
    out->u = law_with(f, cfg, in->phi, in->alpha, out->phi_rate, out->alpha_rate, mc, &out->saturated);
    out->duty = cfg->gmotor_sign < 0 ? (int16_t)-out->u : out->u;
}
