/*
 * vectors.h - one deterministic workload for the tick-path functions, built
 * twice: into bench_control.c for the AVR (inline-asm multiplies) and into
 * vectors_host.c for the host (plain C).  tests/firmware/avr/test_control_avr.py checks
 * that both emit the same bytes: the AVR arithmetic is bit-identical to the
 * C that the sanitizer tests verify.  The includer defines EMIT16(v).
 */
#include <stdint.h>

#include "logic/control.h"
#include "logic/filter.h"
#include "logic/flywheel.h"
#include "logic/friction.h"
#include "logic/observer.h"

static uint32_t vec_rng = 0x2545F491u;
static uint32_t vec_next(void)
{
    vec_rng ^= vec_rng << 13;
    vec_rng ^= vec_rng >> 17;
    vec_rng ^= vec_rng << 5;
    return vec_rng;
}

/* an int16, with the extremes over-represented */
static int16_t vec_i16(void)
{
    uint32_t r = vec_next();
    switch (r & 7u) {
    case 0: return INT16_MIN;
    case 1: return INT16_MAX;
    case 2: return (int16_t)((r >> 8) & 0xFFu) - 128;
    default: return (int16_t)(uint16_t)(r >> 16);
    }
}

static void run_vectors(unsigned n_law, unsigned n_ticks)
{
    struct ctl_config cfg;
    struct ctl_gains g;
    for (unsigned i = 0; i < n_law; i++) {
        g.k_alpha = vec_i16();
        g.c_alpha = vec_i16();
        g.k_phi = vec_i16();
        g.k_phidot = vec_i16();
        control_set_law(&cfg, &g, vec_i16(), (uint16_t)(vec_next() % 800u));
        uint8_t s;
        int16_t u = control_law(&cfg, vec_i16(), vec_i16(), vec_i16(), vec_i16(), &s);
        EMIT16(u);
        EMIT16(s);
    }
    /* control ticks on a random trajectory, random cutoffs */
    struct ctl_state st = {0};   /* the observer's residues: control_reset keeps them */
    struct ctl_output out;
    struct ctl_input in = {0, 0};
    control_configure(&cfg, -322, 503, 2383, 40, 3, (uint16_t)(1u + vec_next() % 400u), 700, -1);
    control_reset(&st, &in);
    for (unsigned t = 0; t < n_ticks; t++) {
        in.phi = (int16_t)(in.phi + (int16_t)(vec_next() % 9u) - 4);
        in.alpha = (int16_t)(in.alpha + (int16_t)(vec_next() % 161u) - 80);
        control_tick(&cfg, &st, &in, &out);
        EMIT16(out.u);
        EMIT16(out.duty);
        EMIT16(out.phi_rate);
        EMIT16(out.alpha_rate);
    }
    /* the same trajectory with the friction compensation (all three terms) */
    friction_configure(&cfg.fric, 3000, 400, 500, 2000, 7);
    control_reset(&st, &in);
    for (unsigned t = 0; t < n_ticks; t++) {
        in.phi = (int16_t)(in.phi + (int16_t)(vec_next() % 9u) - 4);
        in.alpha = (int16_t)(in.alpha + (int16_t)(vec_next() % 161u) - 80);
        control_tick(&cfg, &st, &in, &out);
        EMIT16(out.u);
        EMIT16(out.alpha_rate);
    }
    /* the compensation alone: random (also out-of-range) parameters, int16 rates */
    struct fric_state fs;
    friction_restart(&fs);
    for (unsigned t = 0; t < n_ticks; t++) {
        if ((t & 15u) == 0u)
            friction_configure(&cfg.fric, (uint16_t)vec_next(), (uint16_t)vec_next(), (uint16_t)vec_next(),
                               (uint16_t)vec_next(), (uint8_t)vec_next());
        int32_t m = friction_step(&cfg.fric, &fs, vec_i16());
        EMIT16((uint16_t)((uint32_t)m & 0xFFFFu));
        EMIT16((uint16_t)((uint32_t)m >> 16));
    }
    /* the same trajectory with the observer (the shipped cart's values) and the dither */
    friction_configure(&cfg.fric, 0, 385, 0, 2492, 10);
    observer_configure(&cfg.fric.obs, 160, 7226, 71, 3017, 2492);
    control_reset(&st, &in);
    for (unsigned t = 0; t < n_ticks; t++) {
        in.phi = (int16_t)(in.phi + (int16_t)(vec_next() % 9u) - 4);
        in.alpha = (int16_t)(in.alpha + (int16_t)(vec_next() % 161u) - 80);
        control_tick(&cfg, &st, &in, &out);
        EMIT16(out.u);
        EMIT16((uint16_t)((uint32_t)st.fric.obs.f & 0xFFFFu));
        EMIT16((uint16_t)((uint32_t)st.fric.obs.f >> 16));
    }
    /* the observer alone: random (also out-of-range) parameters; rates and steps over
     * the rate filter's whole range (|r|, |s| <= 16129, |dr| <= 32258: observer.h) */
    struct obs_state os = {0};
    observer_restart(&os);
    for (unsigned t = 0; t < n_ticks; t++) {
        if ((t & 15u) == 0u)
            observer_configure(&cfg.fric.obs, (uint16_t)vec_next(), (uint16_t)vec_next(), (uint16_t)vec_next(),
                               (int16_t)vec_next(), (uint16_t)vec_next());
        os.u = (int16_t)((int16_t)(vec_next() % 1599u) - 799);
        int16_t r = (int16_t)(vec_i16() >> 1), s = (int16_t)(vec_i16() >> 1);
        r = r > 16129 ? 16129 : r < -16129 ? -16129 : r;
        s = s > 16129 ? 16129 : s < -16129 ? -16129 : s;
        int16_t dr = vec_i16();
        dr = dr > 32258 ? 32258 : dr < -32258 ? -32258 : dr;
        observer_step(&cfg.fric.obs, &os, (uint16_t)vec_next(), r, s, dr);
        int32_t f = os.f;
        EMIT16((uint16_t)((uint32_t)f & 0xFFFFu));
        EMIT16((uint16_t)((uint32_t)f >> 16));
        EMIT16(os.m);
        EMIT16(os.ffrac);
        EMIT16(cfg.fric.obs.g);
    }
    /* raw filter with extreme coefficients and full-range counts */
    struct rate_filter f;
    rate_reset(&f, 0);
    for (unsigned t = 0; t < n_ticks; t++)
        EMIT16(rate_update(&f, (uint16_t)vec_next(), vec_i16()));
    /* the flywheel loop (16x16 PI) over a synthetic spin-up */
    struct fw_config fc;
    struct flywheel w;
    flywheel_configure(&fc, 100, 1, 5000, 800, 64, 32, 700, 1, 300, 2000);
    flywheel_init(&w, 0);
    int16_t c = 0;
    for (unsigned t = 0; t < 4 * n_ticks; t++) {
        c = (int16_t)(c + (int16_t)(t / 256u) + (int16_t)(vec_next() & 1u));
        int16_t d = flywheel_tick(&w, &fc, c, 1);
        if ((t & 15u) == 4u) {
            EMIT16(d);
            EMIT16(w.rpm);
        }
    }
}
