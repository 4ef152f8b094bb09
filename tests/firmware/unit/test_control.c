/*
 * test_control.c - the fixed-point balance law (firmware/logic/control.c)
 * against an exact real-valued reference.
 *
 * Stated bound (derived in docs/control.md, "Error bound"): for any int16
 * gains, angles, rates, M_2 and any duty_max in 0..799,
 *     |u - sat(V)| <= 1/2 + 11/16384 duty,
 *     V = (K_phi*phi - K_alpha*alpha)/2^12 + (K_phidot*phi_rate - C_alpha*alpha_rate)/2^14 + M_2
 * (rounding to the nearest duty step is the 1/2; the two floor shifts into
 * the Q11 accumulator are the 11/16384).  V is exact in double: every
 * product is below 2^31 and the scalings are powers of two.
 * End to end through the rate filters (each < 1 Q8 step from the exact
 * filter, test_filter.c) the bound grows by (|C_alpha| + |K_phidot|)/2^14.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "config.h"
#include "logic/control.h"

#define LAW_BOUND (0.5 + 11.0 / 16384.0)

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

static double law_exact(const struct ctl_gains *g, int m2, int phi, int alpha, int phir, int alphar)
{
    return ((double)g->k_phi * phi - (double)g->k_alpha * alpha) / 4096.0 +
           ((double)g->k_phidot * phir - (double)g->c_alpha * alphar) / 16384.0 + m2;
}

static double sat(double v, int lim)
{
    return v > lim ? lim : v < -lim ? -lim : v;
}

/* One comparison; returns the error, counts failures of value and flag. */
static long law_fail, flag_fail, unsaturated;
static double law_worst;
static void compare(const struct ctl_gains *g, int m2, int dmax, int phi, int alpha, int phir, int alphar)
{
    uint8_t s = 9;
    struct ctl_config c;
    control_set_law(&c, g, (int16_t)m2, (uint16_t)dmax);
    int16_t u = control_law(&c, (int16_t)phi, (int16_t)alpha, (int16_t)phir, (int16_t)alphar, &s);
    double v = law_exact(g, m2, phi, alpha, phir, alphar);
    double e = fabs(u - sat(v, dmax));
    if (e > law_worst)
        law_worst = e;
    if (e > LAW_BOUND || u > dmax || u < -dmax)
        law_fail++;
    /* the flag: certainly set beyond the bound, certainly clear inside it */
    if ((fabs(v) > dmax + LAW_BOUND && s != 1) || (fabs(v) < dmax - LAW_BOUND && s != 0) || s > 1)
        flag_fail++;
    if (s == 0)
        unsaturated++;
}

static void reset_stats(void)
{
    law_fail = flag_fail = unsaturated = 0;
    law_worst = 0.0;
}

static int16_t law1(const struct ctl_gains *g, int m2, int dmax, int phi, int alpha, int phir,
                    int alphar, uint8_t *s)
{
    struct ctl_config c;
    control_set_law(&c, g, (int16_t)m2, (uint16_t)dmax);
    return control_law(&c, (int16_t)phi, (int16_t)alpha, (int16_t)phir, (int16_t)alphar, s);
}

static void test_exact_cases(void)
{
    struct ctl_gains g = {0, 0, 0, 0};
    uint8_t s;
    g.k_phi = 4096;     /* 1 duty per count */
    CHECK_EQ_INT(law1(&g, 0, 799, 100, 0, 0, 0, &s), 100, "K_phi = 1 duty/count, phi = 100: u = 100");
    g.k_phi = 0;
    g.k_alpha = -4096;
    CHECK_EQ_INT(law1(&g, 0, 799, 0, 10, 0, 0, &s), 10, "K_alpha = -1 duty/count, alpha = 10: u = -K_alpha*alpha = 10");
    g.k_alpha = 0;
    g.c_alpha = 64;     /* 1 duty per count/tick */
    CHECK_EQ_INT(law1(&g, 0, 799, 0, 0, 0, 256, &s), -1, "C_alpha = 1, alpha_rate = 1 count/tick: u = -1");
    g.c_alpha = 0;
    g.k_phidot = 640;   /* 10 duty per count/tick */
    CHECK_EQ_INT(law1(&g, 0, 799, 0, 0, 128, 0, &s), 5, "K_phidot = 10, phi_rate = 0.5 count/tick: u = 5");
    g.k_phidot = 0;
    CHECK_EQ_INT(law1(&g, -7, 799, 0, 0, 0, 0, &s), -7, "M_2 = -7 passes through");
    g.k_phi = 2048;     /* 0.5 duty/count: ties round up */
    CHECK_EQ_INT(law1(&g, 0, 799, 1, 0, 0, 0, &s), 1, "V = +0.5 rounds to 1");
    CHECK_EQ_INT(law1(&g, 0, 799, -1, 0, 0, 0, &s), 0, "V = -0.5 rounds to 0");
    CHECK_EQ_INT(law1(&g, 0, 799, 3, 0, 0, 0, &s), 2, "V = 1.5 rounds to 2");
    CHECK_EQ_INT(law1(&g, 0, 799, -3, 0, 0, 0, &s), -1, "V = -1.5 rounds to -1");
    g.k_phi = 4096;
    CHECK(law1(&g, 0, 600, 601, 0, 0, 0, &s) == 600 && s == 1, "u = 601 clips to duty_max 600, flagged");
    CHECK(law1(&g, 0, 600, -700, 0, 0, 0, &s) == -600 && s == 1, "u = -700 clips to -600, flagged");
    CHECK(law1(&g, 0, 600, 600, 0, 0, 0, &s) == 600 && s == 0, "u = 600 exactly is not flagged");
    CHECK(law1(&g, 0, 600, -600, 0, 0, 0, &s) == -600 && s == 0, "u = -600 exactly is not flagged");
    g.k_phi = 2048;
    CHECK(law1(&g, 0, 600, 1201, 0, 0, 0, &s) == 600 && s == 1, "V = 600.5 rounds to 601: clipped, flagged");
    CHECK(law1(&g, 0, 600, -1201, 0, 0, 0, &s) == -600 && s == 0, "V = -600.5 rounds to -600: not flagged");
    CHECK(law1(&g, 0, 0, 5, 0, 0, 0, NULL) == 0, "duty_max 0 forces 0 (and a NULL flag pointer is allowed)");
    struct ctl_config c;
    control_set_law(&c, &g, 0, 5000);
    CHECK_EQ_INT(c.duty_max, CTL_DUTY_TOP, "control_set_law clamps duty_max to 799");
}

/* >= 10^5 random inputs in three regimes, each against the exact law. */
static void test_random(void)
{
    const long n = 150000;
    struct ctl_gains g;

    /* full int16 range of everything: mostly saturated, all overflow paths */
    reset_stats();
    for (long i = 0; i < n; i++) {
        g.k_alpha = (int16_t)rnd(-32768, 32767);
        g.c_alpha = (int16_t)rnd(-32768, 32767);
        g.k_phi = (int16_t)rnd(-32768, 32767);
        g.k_phidot = (int16_t)rnd(-32768, 32767);
        compare(&g, rnd(-32768, 32767), rnd(0, 799), rnd(-32768, 32767), rnd(-32768, 32767), rnd(-32768, 32767),
                rnd(-32768, 32767));
    }
    CHECK(law_fail == 0 && flag_fail == 0,
          "%ld random full-range inputs: |u - sat(V)| <= 1/2 + 11/16384 (worst %.6f), flag right (%ld value, %ld flag failures)",
          n, law_worst, law_fail, flag_fail);

    /* the cart's working range: gains up to 4x the defaults, phi to the
     * stop and beyond, alpha over the gimbal range, rates of a real motion */
    reset_stats();
    for (long i = 0; i < n; i++) {
        g.k_alpha = (int16_t)rnd(-1300, 1300);
        g.c_alpha = (int16_t)rnd(-2000, 2000);
        g.k_phi = (int16_t)rnd(-9500, 9500);
        g.k_phidot = (int16_t)rnd(-1000, 1000);
        compare(&g, rnd(-799, 799), rnd(0, 1) ? rnd(0, 799) : 799, rnd(-600, 600), rnd(-3000, 3000),
                rnd(-2560, 2560), rnd(-6400, 6400));
    }
    CHECK(law_fail == 0 && flag_fail == 0,
          "%ld random working-range inputs: within the bound (worst %.6f)", n, law_worst);
    CHECK(unsaturated > n / 4, "the working-range set exercises the unsaturated law (%ld of %ld)",
          unsaturated, n);

    /* small signals: u near zero, every rounding boundary */
    reset_stats();
    for (long i = 0; i < n; i++) {
        g.k_alpha = (int16_t)rnd(-32768, 32767);
        g.c_alpha = (int16_t)rnd(-32768, 32767);
        g.k_phi = (int16_t)rnd(-32768, 32767);
        g.k_phidot = (int16_t)rnd(-32768, 32767);
        compare(&g, rnd(-3, 3), 799, rnd(-3, 3), rnd(-3, 3), rnd(-12, 12), rnd(-12, 12));
    }
    CHECK(law_fail == 0 && flag_fail == 0 && unsaturated == n,
          "%ld random small-signal inputs: within the bound (worst %.6f), none saturated", n, law_worst);
}

/* Every combination of extreme values of all nine operands. */
static void test_extremes(void)
{
    static const int v[] = {-32768, -32767, -1, 0, 1, 32767};
    static const int m2v[] = {-32768, 0, 32767};
    static const int dm[] = {0, 1, 799};
    const int nv = 6;
    long count = 0;
    struct ctl_gains g;
    reset_stats();
    for (int a = 0; a < nv; a++)
     for (int b = 0; b < nv; b++)
      for (int c = 0; c < nv; c++)
       for (int d = 0; d < nv; d++)
        for (int e = 0; e < nv; e++)
         for (int f = 0; f < nv; f++)
          for (int h = 0; h < nv; h++)
           for (int k = 0; k < nv; k++)
            for (int m = 0; m < 3; m++) {
                g.k_alpha = (int16_t)v[a];
                g.c_alpha = (int16_t)v[b];
                g.k_phi = (int16_t)v[c];
                g.k_phidot = (int16_t)v[d];
                compare(&g, m2v[m], dm[count % 3], v[e], v[f], v[h], v[k]);
                count++;
            }
    CHECK(law_fail == 0 && flag_fail == 0,
          "%ld combinations of {-32768,-32767,-1,0,1,32767} for gains/angles/rates, M_2 extremes: within the bound (worst %.6f)",
          count, law_worst);

    /* the two largest sums the proof allows, each way */
    g.k_phi = -32768; g.k_alpha = 32767; g.k_phidot = -32768; g.c_alpha = 32767;
    uint8_t s;
    int16_t u = law1(&g, 32767, 799, -32768, -32768, -32768, -32768, &s);
    CHECK(u == 799 && s == 1, "largest positive sum saturates to +799");
    g.k_phi = 32767; g.k_alpha = -32768; g.k_phidot = 32767; g.c_alpha = -32768;
    u = law1(&g, -32768, 799, -32768, -32768, -32768, -32768, &s);
    CHECK(u == -799 && s == 1, "largest negative sum saturates to -799");
}

static void test_configure(void)
{
    struct ctl_config c;
    control_configure(&c, -322, 503, 2383, 0, 0, 40, 600, 1);
    CHECK(c.g.k_alpha == -322 && c.g.c_alpha == 503 && c.g.k_phi == 2383 && c.g.k_phidot == 0 &&
          c.m2 == 0 && c.duty_max == 600 && c.gmotor_sign == 1, "configure copies the gains");
    CHECK_EQ_INT(c.rate_a, rate_coef(40, CONTROL_HZ), "configure computes the filter coefficient");
    control_configure(&c, 0, 0, 0, 0, 0, 0, 5000, 0);
    CHECK(c.duty_max == CTL_DUTY_TOP && c.gmotor_sign == 1 && c.rate_a == rate_coef(1, CONTROL_HZ),
          "duty_max clamps to 799, sign 0 reads +1, cutoff 0 reads 1 Hz");
    control_configure(&c, 0, 0, 0, 0, 0, 40, 799, -1);
    CHECK_EQ_INT(c.gmotor_sign, -1, "motor sign -1 kept");
}

/* control_tick end to end: rate filters + law + motor sign, against the
 * real-valued filter and law on random trajectories. */
static void test_tick_vs_reference(void)
{
    const long n = 100000;
    struct ctl_config cfg;
    struct ctl_state st;
    struct ctl_output out;
    long fails = 0, sign_fails = 0;
    double worst = 0.0, worst_bound = 0.0;
    for (int run = 0; run < 10; run++) {
        int16_t ka = (int16_t)rnd(-1300, 0), ca = (int16_t)rnd(0, 2000), kp = (int16_t)rnd(0, 9500),
                kpd = (int16_t)rnd(-300, 300);
        int sign = run & 1 ? -1 : 1;
        control_configure(&cfg, ka, ca, kp, kpd, (int16_t)rnd(-50, 50), (uint16_t)rnd(5, 400), 799,
                          (int16_t)sign);
        struct ctl_input in = {(int16_t)rnd(-200, 200), (int16_t)rnd(-2000, 2000)};
        control_reset(&st, &in);
        double a = cfg.rate_a / 65536.0, rp = 0.0, ra = 0.0;
        double bound = LAW_BOUND + (fabs((double)ca) + fabs((double)kpd)) / 16384.0;
        if (bound > worst_bound)
            worst_bound = bound;
        int vp = 0, va = 0;
        for (long t = 0; t < n / 10; t++) {
            vp += rnd(-1, 1);
            va += rnd(-2, 2);
            vp = vp > 8 ? 8 : vp < -8 ? -8 : vp;
            va = va > 60 ? 60 : va < -60 ? -60 : va;
            if (in.phi + vp > 600 || in.phi + vp < -600) vp = -vp;
            if (in.alpha + va > 30000 || in.alpha + va < -30000) va = -va;
            in.phi = (int16_t)(in.phi + vp);
            in.alpha = (int16_t)(in.alpha + va);
            control_tick(&cfg, &st, &in, &out);
            rp += a * (256.0 * vp - rp);
            ra += a * (256.0 * va - ra);
            double v = ((double)kp * in.phi - (double)ka * in.alpha) / 4096.0 +
                       ((double)kpd * rp - (double)ca * ra) / 16384.0 + cfg.m2;
            double e = fabs(out.u - sat(v, 799));
            if (e > worst)
                worst = e;
            if (e > bound)
                fails++;
            if (out.duty != sign * out.u)
                sign_fails++;
        }
    }
    CHECK(fails == 0, "%ld ticks of random trajectories: |u - u_ref| <= 1/2 + 11/16384 + (|C|+|Kpd|)/2^14 (worst %.4f, largest bound %.4f)",
          n, worst, worst_bound);
    CHECK(sign_fails == 0, "duty = gmotor_sign * u on every tick");
}

int main(void)
{
    test_exact_cases();
    test_random();
    test_extremes();
    test_configure();
    test_tick_vs_reference();
    return check_done();
}
