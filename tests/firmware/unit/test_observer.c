/*
 * test_observer.c - the disturbance observer (firmware/logic/observer.c/.h)
 * against the exact real-valued recursion of observer.h, and its place in the
 * tick (control.c).
 *
 * Stated bounds (observer.h, docs/control.md): with A = rate_a / 2^16, a = the
 * configured a / 2^16, G = the configured G / 2^4, C = obs_cm / 2^4, H = obs_h / 2^4,
 * L = obs_max / 2^4, r, s, dr the rates / 2^8 and u the law's output, in duty:
 *     m_k = m_k-1 + A (u_k-1 - m_k-1)
 *     f_k = clamp(f_k-1 + a (m_k - C r_k + H s_k - f_k-1) - G dr_k, -L, L)
 *     |state / 2^12 - f_k| <= 1/16 + 1/2^11,  |(state >> 1) / 2^11 - f_k| <= 1/16 + 1/2^10
 * for rates as the rate filter makes them (|r|, |s| <= 16129, |dr| <= 32258), |u| <= 799
 * and any configuration (the sanitizers catch any signed overflow on the way), and
 * the configured coefficients:
 *     a = rate_coef(obs_hz), |G - (1 - a) k5 2 pi f_Q / 1000| <= 1/2 + (ka + w + 1) / 2^14
 * Q4 steps, ka = k5 (1 - a) in Q4 and w = 2 pi f_Q / 1000 in Q14 (each floored once).
 * The exact recursion runs in double: its terms are below 2^30 Q11 steps, so its
 * own rounding is far below the bound.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "logic/control.h"
#include "logic/filter.h"
#include "logic/observer.h"
#include "logic/param_table.h"
#include "logic/params.h"

#define TWO_PI 6.283185307179586

static uint32_t rng = 0x9e3779b9u;
static uint32_t xs32(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}
static int32_t rnd(int32_t lo, int32_t hi)
{
    return lo + (int32_t)(xs32() % (uint32_t)(hi - lo + 1));
}
/* a parameter value in [lo, hi], the ends over-represented */
static int pick(int lo, int hi)
{
    uint32_t r = xs32() % 8u;
    return r == 0 ? lo : r == 1 ? hi : (int)rnd(lo, hi);
}
/* a value in [-m, m], the extremes over-represented (m: the rate filter's bounds) */
#define RATE_MAX 16129
static int16_t rnd_ext(int m)
{
    uint32_t r = xs32();
    switch (r & 7u) {
    case 0: return (int16_t)-m;
    case 1: return (int16_t)m;
    default: return (int16_t)rnd(-m, m);
    }
}

struct oraw { int hz, k5, cm, h, max; };

static struct oraw random_params(void)
{
    struct oraw q = {pick(1, OBS_HZ_MAX), pick(0, 32767), pick(0, 32767), pick(-32768, 32767),
                     pick(0, OBS_MAX_MAX)};
    return q;
}

/* the exact recursion's state, in duty */
struct exact { double m, f; };

static double exact_step(struct exact *x, const struct obs_config *c, const struct oraw *q, uint16_t rate_a,
                         int u_prev, int r, int s, int dr)
{
    x->m += rate_a / 65536.0 * (u_prev - x->m);
    double w = x->m - q->cm / 16.0 * (r / 256.0) + q->h / 16.0 * (s / 256.0);
    double f = x->f + c->a / 65536.0 * (w - x->f) - c->g / 16.0 * (dr / 256.0);
    double lim = q->max / 16.0;
    x->f = f > lim ? lim : f < -lim ? -lim : f;
    return x->f;
}

#define BOUND_STATE (1.0 / 16.0 + 1.0 / 2048.0)
#define BOUND_OUT   (1.0 / 16.0 + 1.0 / 1024.0)

static void test_table_ranges_match(void)
{
    /* the parameter table's ranges are the ones the bound is proven for */
    struct param_desc d;
    params_desc(PARAM_OBS_HZ, &d);
    CHECK(d.min == 0 && d.max == OBS_HZ_MAX && d.q == 0 && d.type == PT_U16, "obs_hz 0..%d Hz", OBS_HZ_MAX);
    params_desc(PARAM_OBS_K5, &d);
    CHECK(d.min == 0 && d.max == 32767 && d.q == OBS_K5_Q, "obs_k5 0..32767 Q4");
    params_desc(PARAM_OBS_CM, &d);
    CHECK(d.min == 0 && d.max == 32767 && d.q == OBS_COEF_Q, "obs_cm 0..32767 Q4");
    params_desc(PARAM_OBS_H, &d);
    CHECK(d.type == PT_I16 && d.min == -32768 && d.max == 32767 && d.q == OBS_COEF_Q, "obs_h int16 Q4");
    params_desc(PARAM_OBS_MAX, &d);
    CHECK(d.min == 0 && d.max == OBS_MAX_MAX && d.q == 4, "obs_max 0..%d Q4 (799 duty)", OBS_MAX_MAX);
    int live = 0;
    for (uint8_t id = PARAM_OBS_HZ; id <= PARAM_OBS_MAX; id++) {
        params_desc(id, &d);
        live += d.cls == PARAM_CLASS_LIVE;
    }
    CHECK(live == 5 && PARAM_OBS_HZ == PARAM_DITHER_TICKS + 1 && PARAM_OBS_MAX == PARAM_COUNT - 1,
          "all five are live-tunable, after the friction compensation's, at the end of the table");
}

/* a = rate_coef(f_Q); G within its bound of (1 - a) k5 2 pi f_Q / f_tick; L = obs_max 2^7 */
static void test_configure(void)
{
    long fails = 0, n = 0;
    double worst = 0.0;
    for (int hz = 0; hz <= OBS_HZ_MAX; hz++) {
        for (int j = 0; j < 40; j++) {
            int k5 = j == 0 ? 32767 : j == 1 ? 0 : pick(0, 32767), mx = pick(0, OBS_MAX_MAX);
            struct obs_config c;
            observer_configure(&c, (uint16_t)hz, (uint16_t)k5, 100, -7, (uint16_t)mx);
            double al = c.a / 65536.0, w = TWO_PI * hz / 1000.0;
            double g = (1.0 - al) * k5 / 16.0 * w * 16.0;             /* Q4 steps */
            double ka = floor(k5 * (65536.0 - c.a) / 65536.0), wq = floor(w * 16384.0);
            double b = 0.5 + (ka + wq + 1.0) / 16384.0 + 1e-9;
            double e = fabs(c.g - g);
            if (e / b > worst)
                worst = e / b;
            if (c.a != rate_coef((uint16_t)hz, 1000) || c.on != (hz != 0) || e > b || c.cm != 100 || c.h != -7 ||
                c.lim != (int32_t)mx * 256 || c.g < 0)
                fails++;
            n++;
        }
    }
    CHECK(fails == 0, "%ld configurations: a = rate_coef(obs_hz), G within 1/2 + (ka + w + 1)/2^14 Q4 steps (worst %.3f)",
          n, worst);
    struct obs_config c;
    observer_configure(&c, 65535u, 65535u, 65535u, 0, 65535u);
    CHECK(c.a == rate_coef(OBS_HZ_MAX, 1000) && c.cm == 32767 && c.lim == (int32_t)OBS_MAX_MAX * 256 &&
          c.g > 0 && c.g <= OBS_G_MAX, "out-of-range values clamped to the table's ranges (G %d)", c.g);
    int gmax = 0;
    for (int hz = 1; hz <= OBS_HZ_MAX; hz++) {
        observer_configure(&c, (uint16_t)hz, 32767u, 0, 0, 0);
        gmax = c.g > gmax ? c.g : gmax;
    }
    CHECK(gmax < OBS_G_MAX, "G <= k5 / e below its clamp at every bandwidth (largest %d at k5 = 32767)", gmax);
}

/* random configurations, trajectories near rest and far from it: against the exact recursion */
static void test_against_exact(void)
{
    long n = 0, fails = 0, clamped = 0, free_run = 0;
    double worst = 0.0;
    for (int run = 0; run < 20000; run++) {
        struct oraw q = random_params();
        if (run % 4 == 0) {          /* the shipped cart's values, random bandwidth */
            q.k5 = 7226;
            q.cm = 284;
            q.h = 12068;
            q.max = 2492;
        }
        struct obs_config c;
        struct obs_state st = {0};
        observer_configure(&c, (uint16_t)q.hz, (uint16_t)q.k5, (uint16_t)q.cm, (int16_t)q.h, (uint16_t)q.max);
        observer_restart(&st);
        struct exact x = {0.0, 0.0};
        uint16_t rate_a = (uint16_t)(run % 3 == 0 ? rate_coef(40, 1000) : pick(0, 65535));
        int mode = run % 5;              /* 0: int16 extremes; else a random walk of growing size */
        int span = mode == 0 ? 0 : mode == 1 ? 4 : mode == 2 ? 64 : mode == 3 ? 1024 : 16129;
        int r = 0, s = 0, u = 0;
        for (int i = 0; i < 500; i++) {
            int r1, s1, dr;
            if (mode == 0) {
                r1 = rnd_ext(RATE_MAX);
                s1 = rnd_ext(RATE_MAX);
                dr = rnd_ext(2 * RATE_MAX);
            } else {
                r1 = r + rnd(-span / 4 - 1, span / 4 + 1);
                r1 = r1 > span ? span : r1 < -span ? -span : r1;
                s1 = s + rnd(-span / 8 - 1, span / 8 + 1);
                s1 = s1 > span ? span : s1 < -span ? -span : s1;
                dr = r1 - r;
            }
            int up = st.u;
            observer_step(&c, &st, rate_a, (int16_t)r1, (int16_t)s1, (int16_t)dr);
            int32_t f = st.f >> 1;
            double fx = exact_step(&x, &c, &q, rate_a, up, r1, s1, dr);
            double e = fabs(f / 2048.0 - fx) / BOUND_OUT, es = fabs(st.f / 4096.0 - fx) / BOUND_STATE;
            e = es > e ? es : e;
            if (e > worst)
                worst = e;
            if (e > 1.0 || labs((long)st.f) > (long)q.max * 256)
                fails++;
            if (labs((long)st.f) == (long)q.max * 256)
                clamped++;
            else
                free_run++;
            /* the law's clamped output of this tick (the caller stores it) */
            u = mode == 0 ? rnd(-799, 799) : u + rnd(-40, 40);
            u = u > 799 ? 799 : u < -799 ? -799 : u;
            st.u = (int16_t)u;
            r = r1;
            s = s1;
            n++;
        }
    }
    CHECK(fails == 0, "%ld steps (%ld at the limit, %ld inside): state within 1/16 + 1/2^11, output within "
          "1/16 + 1/2^10 duty of the exact recursion (worst %.3f of the bound)", n, clamped, free_run, worst);
    CHECK(clamped > 300000 && free_run > 2000000, "both the limit and the free estimate were exercised");
}

/* At rest (no rate, no step) with the applied torque U held, f^ -> m -> U (within the
 * limit): the observer's fixed point.  In the loop (u = law + f^) that makes the law's
 * own sum zero at rest (docs/control.md). */
static void test_fixed_point(void)
{
    struct obs_config c;
    struct obs_state st = {0};
    observer_configure(&c, 160, 7226, 71, 3017, 2492);
    long fails = 0;
    const int U[5] = {0, 1, -37, 150, -799};
    for (int j = 0; j < 5; j++) {
        observer_restart(&st);
        int32_t f = 0;
        for (int i = 0; i < 3000; i++) {
            st.u = (int16_t)U[j];
            observer_step(&c, &st, rate_coef(40, 1000), 0, 0, 0);
            f = st.f >> 1;
        }
        double want = U[j] > 155.75 ? 155.75 : U[j] < -155.75 ? -155.75 : U[j];
        if (fabs(f / 2048.0 - want) > BOUND_OUT)
            fails++;
    }
    observer_restart(&st);
    observer_step(&c, &st, rate_coef(40, 1000), 0, 0, 0);
    CHECK(st.f == 0 && st.m == 0, "from restart at rest: f^ = 0");
    CHECK(fails == 0, "held torque U at rest: f^ -> U (clamped to obs_max)");
    /* a gimbal already moving at the restart: only the rate's steps enter, no kick of G r */
    observer_restart(&st);
    observer_step(&c, &st, rate_coef(40, 1000), 2000, 0, 0);
    int32_t f = st.f >> 1;
    CHECK(st.f == (int32_t)floor(c.a * (-71.0 * 2000.0) / 65536.0),
          "a steady rate at the restart: f^ = -a C_m r only (%ld Q11)", (long)f);
}

/* The tick adds f^ to the law's sum before the clamp, with the tick's own rates, its rate
 * step and the previous tick's clamped output; off (obs_hz 0) it changes nothing. */
static void test_tick_adds_it(void)
{
    struct ctl_config cfg;
    struct ctl_state st = {0};
    struct ctl_output out;
    long fails = 0, moved = 0, n = 0;
    for (int run = 0; run < 200; run++) {
        control_configure(&cfg, (int16_t)rnd(-1300, 0), (int16_t)rnd(0, 2000), (int16_t)rnd(0, 9500),
                          (int16_t)rnd(-300, 300), (int16_t)rnd(-50, 50), (uint16_t)rnd(5, 400),
                          (uint16_t)rnd(0, 799), 1);
        int on = run % 4 != 0;
        friction_configure(&cfg.fric, 0, 385, 0, (uint16_t)(run % 2 ? 2492 : 0), 10);
        observer_configure(&cfg.fric.obs, (uint16_t)(on ? rnd(1, 500) : 0), (uint16_t)rnd(0, 20000),
                           (uint16_t)rnd(0, 2000), (int16_t)rnd(-20000, 20000), (uint16_t)rnd(0, 12784));
        struct ctl_input in = {(int16_t)rnd(-200, 200), (int16_t)rnd(-2000, 2000)};
        control_reset(&st, &in);
        struct fric_state shadow = {0};
        friction_restart(&shadow);
        shadow.obs.ffrac = st.fric.obs.ffrac;     /* the residues control_reset keeps */
        shadow.obs.mfrac = st.fric.obs.mfrac;
        int16_t r_prev = 0;
        for (int t = 0; t < 500; t++) {
            in.phi = (int16_t)(in.phi + rnd(-4, 4));
            in.alpha = (int16_t)(in.alpha + rnd(-60, 60));
            int16_t u_prev = st.fric.obs.u;
            control_tick(&cfg, &st, &in, &out);
            int32_t mc = friction_step(&cfg.fric, &shadow, out.alpha_rate);
            int32_t fh = 0;
            if (on) {
                shadow.obs.u = u_prev;
                observer_step(&cfg.fric.obs, &shadow.obs, cfg.rate_a, out.alpha_rate, out.phi_rate,
                              (int16_t)(out.alpha_rate - r_prev));
                fh = shadow.obs.f >> 1;
            }
            r_prev = out.alpha_rate;
            uint8_t s;
            int16_t law = control_law(&cfg, in.phi, in.alpha, out.phi_rate, out.alpha_rate, &s);
            double v = ((double)cfg.g.k_phi * in.phi - (double)cfg.g.k_alpha * in.alpha) / 4096.0 +
                       ((double)cfg.g.k_phidot * out.phi_rate - (double)cfg.g.c_alpha * out.alpha_rate) / 16384.0 +
                       cfg.m2 + (mc + fh) / 2048.0;
            double lim = cfg.duty_max;
            double sv = v > lim ? lim : v < -lim ? -lim : v;
            if (fabs(out.u - sv) > 0.5 + 11.0 / 16384.0 || st.fric.obs.u != out.u)
                fails++;
            if (!on && (st.fric.obs.f != 0 || st.fric.obs.m != 0))
                fails++;
            if (fh != 0 && out.u != law)
                moved++;
            n++;
        }
    }
    CHECK(fails == 0, "control_tick: u = sat(law + M_c + f^) within the law's bound, %ld ticks; "
          "off: the observer's state stays 0", n);
    CHECK(moved > 10000, "and f^ moved u on %ld of them", moved);
}

/* observer_restart (through friction_restart): f^, m and u zeroed, the residues kept */
static void test_restart(void)
{
    struct fric_state st;
    st.n = 3;
    st.neg = 1;
    st.obs.f = 12345;
    st.obs.m = -77;
    st.obs.u = 5;
    st.obs.ffrac = 4321;
    st.obs.mfrac = 99;
    friction_restart(&st);
    CHECK(st.n == 0 && st.neg == 0 && st.obs.f == 0 && st.obs.m == 0 && st.obs.u == 0 &&
          st.obs.ffrac == 4321 && st.obs.mfrac == 99, "restart: dither and observer zeroed, residues kept");
}

int main(void)
{
    test_table_ranges_match();
    test_configure();
    test_against_exact();
    test_fixed_point();
    test_tick_adds_it();
    test_restart();
    return check_done();
}
