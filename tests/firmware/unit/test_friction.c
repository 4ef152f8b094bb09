/*
 * test_friction.c - the gimbal friction compensation (firmware/logic/friction.c)
 * against the exact real-valued M_c of its SI definition (gyrocart.model.compensation)
 * in firmware units, and its sum with the law (control.c).
 *
 * Stated bound (friction.h, docs/control.md): with C = ff_coulomb / 2^4, W =
 * ff_width / 2^12, V = ff_viscous / 2^6, D = dither / 2^4 (duty, counts/tick) and
 * r = rate / 2^8 (counts/tick),
 *     M_c = C clamp(r / W, -1, 1) + V r + D s(k)
 *     |M_c,fixed / 2^11 - M_c| <= (|rate| / 2 + 1) / 2^11   for |rate| < ceil(ff_width / 16)
 *                              <  1 / 2^11                   otherwise,
 * for any int16 rate and any parameter values in the table's ranges, and
 * |M_c,fixed| < 2^27 + 2^22 for any values at all (clamped by friction_configure).
 * The exact value is computed in double, exactly: every term is a product of
 * integers below 2^31 scaled by powers of two.  The sanitizers catch any
 * signed overflow on the way.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "logic/control.h"
#include "logic/friction.h"
#include "logic/param_table.h"
#include "logic/params.h"

static uint32_t rng = 0x85ebca6bu;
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
static int16_t rnd_i16(void)
{
    uint32_t r = xs32();
    switch (r & 7u) {
    case 0: return INT16_MIN;
    case 1: return INT16_MAX;
    case 2: return (int16_t)rnd(-600, 600);        /* in and around the band */
    default: return (int16_t)(uint16_t)(r >> 16);
    }
}

struct praw { int coulomb, width, viscous, dither, ticks; };

/* a parameter value in [lo, hi], the ends over-represented */
static int pick(int lo, int hi)
{
    uint32_t r = xs32() % 8u;
    return r == 0 ? lo : r == 1 ? hi : (int)rnd(lo, hi);
}

static struct praw random_params(void)
{
    struct praw q = {pick(0, FRIC_COULOMB_MAX), pick(FRIC_WIDTH_MIN, FRIC_WIDTH_MAX), pick(0, 32767),
                     pick(0, FRIC_DITHER_MAX), pick(1, 255)};
    return q;
}

static double exact(const struct praw *q, int rate, int s)
{
    double r = rate / 256.0, w = q->width / 4096.0, x = r / w;
    x = x > 1.0 ? 1.0 : x < -1.0 ? -1.0 : x;
    return q->coulomb / 16.0 * x + q->viscous / 64.0 * r + q->dither / 16.0 * s;
}

static double bound(const struct praw *q, int rate)
{
    int band = (q->width + 15) / 16;
    return abs(rate) < band ? (abs(rate) / 2.0 + 1.0) / 2048.0 : 1.0 / 2048.0;
}

static void test_table_ranges_match(void)
{
    /* the parameter table's ranges are the ones the bound is proven for */
    struct param_desc d;
    params_desc(PARAM_FF_COULOMB, &d);
    CHECK(d.min == 0 && d.max == FRIC_COULOMB_MAX && d.q == FRIC_MAG_Q, "ff_coulomb 0..%d Q4", FRIC_COULOMB_MAX);
    params_desc(PARAM_FF_WIDTH, &d);
    CHECK(d.min == FRIC_WIDTH_MIN && d.max == FRIC_WIDTH_MAX && d.q == FRIC_WIDTH_Q, "ff_width %d..%d Q12",
          FRIC_WIDTH_MIN, FRIC_WIDTH_MAX);
    params_desc(PARAM_FF_VISCOUS, &d);
    CHECK(d.min == 0 && d.max == 32767 && d.q == FRIC_VISC_Q, "ff_viscous 0..32767 Q6");
    params_desc(PARAM_DITHER, &d);
    CHECK(d.min == 0 && d.max == FRIC_DITHER_MAX && d.q == FRIC_MAG_Q, "dither 0..%d Q4", FRIC_DITHER_MAX);
    params_desc(PARAM_DITHER_TICKS, &d);
    CHECK(d.min == 1 && d.max == 255 && d.type == PT_U8, "dither_ticks 1..255");
    int live = 0;
    for (uint8_t id = PARAM_FF_COULOMB; id <= PARAM_DITHER_TICKS; id++) {
        params_desc(id, &d);
        live += d.cls == PARAM_CLASS_LIVE;
    }
    CHECK(live == 5 && PARAM_FF_COULOMB == PARAM_SCHED3_KPD + 1,
          "all five are live-tunable, in one block after the gain schedule's");
}

/* random parameters and rates, and every rate of the band's edges */
static void test_against_exact(void)
{
    long n = 0, fails = 0;
    double worst = 0.0;
    for (int run = 0; run < 4000; run++) {
        struct praw q = random_params();
        struct fric_config c;
        struct fric_state st;
        friction_configure(&c, (uint16_t)q.coulomb, (uint16_t)q.width, (uint16_t)q.viscous,
                           (uint16_t)q.dither, (uint8_t)q.ticks);
        friction_restart(&st);
        int band = (q.width + 15) / 16;
        for (int i = 0; i < 300; i++) {
            int rate;
            if (i < 8) {
                const int edge[8] = {0, 1, -1, band - 1, band, -band + 1, -band, INT16_MIN};
                rate = edge[i];
            } else {
                rate = rnd_i16();
            }
            int s = (st.neg ? -1 : 1);
            int32_t m = friction_step(&c, &st, (int16_t)rate);
            double e = fabs(m / 2048.0 - exact(&q, rate, s));
            double b = bound(&q, rate);
            if (e / b > worst)
                worst = e / b;
            if (e > b || fabs((double)m) >= 134217728.0 + 4194304.0)
                fails++;
            n++;
        }
    }
    CHECK(fails == 0, "%ld steps, random parameters in range and int16 rates: within the bound (worst %.3f of it)",
          n, worst);
}

/* out-of-range values: clamped, never an overflow (the sanitizers would stop here) */
static void test_out_of_range(void)
{
    struct fric_config c;
    struct fric_state st;
    long fails = 0;
    for (int run = 0; run < 2000; run++) {
        friction_configure(&c, (uint16_t)xs32(), (uint16_t)xs32(), (uint16_t)xs32(), (uint16_t)xs32(),
                           (uint8_t)xs32());
        friction_restart(&st);
        for (int i = 0; i < 50; i++) {
            int32_t m = friction_step(&c, &st, rnd_i16());
            if (fabs((double)m) >= 134217728.0 + 4194304.0)
                fails++;
        }
    }
    friction_configure(&c, 65535u, 0u, 65535u, 65535u, 0u);
    CHECK(c.ticks == 1 && c.band == FRIC_WIDTH_MIN / 16 && c.coulomb == (int32_t)FRIC_COULOMB_MAX * 128 &&
          c.dither == (int32_t)FRIC_DITHER_MAX * 128 && c.viscous == 32767,
          "out-of-range values clamped to the table's ranges");
    CHECK(fails == 0, "any uint16 parameter values: |M_c| < 2^27 + 2^22");
}

/* s(k) = +1 for dither_ticks ticks, then -1, ...; k = 0 again after friction_restart */
static void test_dither_sequence(void)
{
    const int T[4] = {1, 2, 10, 255};
    long fails = 0;
    for (int j = 0; j < 4; j++) {
        struct fric_config c;
        struct fric_state st;
        friction_configure(&c, 0, 385, 0, 160, (uint8_t)T[j]);   /* 10 duty */
        friction_restart(&st);
        int restarted = 0;
        for (int k = 0; k < 6 * T[j] + 3; k++) {
            int s = (k / T[j]) % 2 == 0 ? 1 : -1;
            if (friction_step(&c, &st, 0) != s * 10 * 2048)
                fails++;
            if (!restarted && k == 3 * T[j] + 1) {  /* a restart in the middle: k = 0 next */
                friction_restart(&st);
                k = -1;
                restarted = 1;
            }
        }
    }
    CHECK(fails == 0, "s(k) = +1 for dither_ticks ticks then -1, from k = 0 (restarts included)");

    struct fric_config c;
    struct fric_state st;
    friction_configure(&c, 0, 385, 0, 160, 10);
    friction_restart(&st);
    for (int k = 0; k < 6; k++)
        friction_step(&c, &st, 0);
    friction_configure(&c, 0, 385, 0, 160, 4);         /* lowered live, 6 ticks into the half */
    int32_t a = friction_step(&c, &st, 0), b = friction_step(&c, &st, 0);
    CHECK(a == 10 * 2048 && b == -10 * 2048, "dither_ticks lowered below the ticks done: the half period ends");
}

/* The tick adds M_c to the law's sum before the clamp: u = sat(round(law + M_c)). */
static void test_tick_adds_it(void)
{
    struct ctl_config cfg;
    struct ctl_state st;
    struct ctl_output out;
    long fails = 0, moved = 0;
    for (int run = 0; run < 200; run++) {
        control_configure(&cfg, (int16_t)rnd(-1300, 0), (int16_t)rnd(0, 2000), (int16_t)rnd(0, 9500),
                          (int16_t)rnd(-300, 300), (int16_t)rnd(-50, 50), (uint16_t)rnd(5, 400),
                          (uint16_t)rnd(0, 799), 1);
        struct praw q = random_params();
        q.coulomb = rnd(0, 400);
        q.dither = rnd(0, 4000);
        friction_configure(&cfg.fric, (uint16_t)q.coulomb, (uint16_t)q.width, (uint16_t)rnd(0, 300),
                           (uint16_t)q.dither, (uint8_t)q.ticks);
        struct ctl_input in = {(int16_t)rnd(-200, 200), (int16_t)rnd(-2000, 2000)};
        control_reset(&st, &in);
        struct fric_state shadow;
        friction_restart(&shadow);
        for (int t = 0; t < 500; t++) {
            in.phi = (int16_t)(in.phi + rnd(-4, 4));
            in.alpha = (int16_t)(in.alpha + rnd(-60, 60));
            control_tick(&cfg, &st, &in, &out);
            /* the same sum from the parts: the law alone with the tick's rates, plus M_c */
            int32_t mc = friction_step(&cfg.fric, &shadow, out.alpha_rate);
            uint8_t s;
            int16_t law = control_law(&cfg, in.phi, in.alpha, out.phi_rate, out.alpha_rate, &s);
            /* the real sum with this M_c: within the law's own bound (M_c adds no rounding) */
            double v = ((double)cfg.g.k_phi * in.phi - (double)cfg.g.k_alpha * in.alpha) / 4096.0 +
                       ((double)cfg.g.k_phidot * out.phi_rate - (double)cfg.g.c_alpha * out.alpha_rate) / 16384.0 +
                       cfg.m2 + mc / 2048.0;
            double lim = cfg.duty_max;
            double sv = v > lim ? lim : v < -lim ? -lim : v;
            if (fabs(out.u - sv) > 0.5 + 11.0 / 16384.0)
                fails++;
            if (out.u != law)
                moved++;
        }
    }
    CHECK(fails == 0, "control_tick: u = sat(law + M_c) within the law's bound, 100000 ticks");
    CHECK(moved > 10000, "and M_c moved u on %ld of them", moved);
}

int main(void)
{
    test_table_ranges_match();
    test_against_exact();
    test_out_of_range();
    test_dither_sequence();
    test_tick_adds_it();
    return check_done();
}
