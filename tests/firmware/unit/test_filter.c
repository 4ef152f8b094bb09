/*
 * test_filter.c - the rate filter (firmware/logic/filter.c) against the
 * exact real-valued first-order filter, and its coefficient against exp().
 *
 * Claim under test (docs/control.md, "Rate filter"): with the fractional
 * residue carried, the Q8 output differs from the real-valued filter
 *   R[n] = R[n-1] + (a/2^16) * (x[n] - R[n-1])
 * on the same input by strictly less than one Q8 step, for ever (the input
 * difference is clamped to +-63 counts/tick, so |x - y| always fits int16).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define PI 3.14159265358979323846

#include "check.h"
#include "config.h"
#include "logic/filter.h"
#include "vectors.h"

static uint32_t rng = 0x12345678u;
static uint32_t xs32(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}
static int32_t rnd(int32_t lo, int32_t hi) /* inclusive */
{
    return lo + (int32_t)(xs32() % (uint32_t)(hi - lo + 1));
}

static void test_coef(void)
{
    int worst = 0, bad = 0;
    for (unsigned fc = 1; fc <= CONTROL_HZ; fc++) {
        double exact = 65536.0 * (1.0 - exp(-2.0 * PI * fc / CONTROL_HZ));
        long want = lround(exact);
        if (want > 65535)
            want = 65535;
        long got = rate_coef((uint16_t)fc, CONTROL_HZ);
        int err = (int)labs(got - want);
        if (err > worst)
            worst = err;
        if (err > 1)
            bad++;
    }
    CHECK(bad == 0, "rate_coef within 1 Q16 step of 1-exp(-2 pi fc/fs) for fc = 1..%u Hz (worst %d)",
          CONTROL_HZ, worst);
    CHECK_EQ_INT(rate_coef(40, 1000), lround(65536.0 * (1.0 - exp(-2.0 * PI * 0.04))),
                 "rate_coef(40 Hz) is the matched pole");
    CHECK_EQ_INT(rate_coef(0, 1000), 0, "cutoff 0 gives a = 0 (filter frozen)");
    CHECK_EQ_INT(rate_coef(5000, 1000), 65535, "cutoff above fs saturates at 65535");
    CHECK_EQ_INT(rate_coef(40, 0), 0, "rate 0 is refused with a = 0");
}

/* Run the filter and the real-valued reference on the same count sequence. */
static double run_vs_reference(uint16_t a, int ticks, int maxstep, int smooth, int16_t *y_end)
{
    struct rate_filter f;
    int16_t count = (int16_t)rnd(-32768, 32767);
    rate_reset(&f, count);
    double R = 0.0, alpha = a / 65536.0, worst = 0.0;
    int vel = 0;
    for (int n = 0; n < ticks; n++) {
        int d;
        if (smooth) {           /* random acceleration: a trajectory */
            vel += rnd(-2, 2);
            if (vel > maxstep) vel = maxstep;
            if (vel < -maxstep) vel = -maxstep;
            d = vel;
        } else {                /* white noise: the worst case for the residue */
            d = rnd(-maxstep, maxstep);
        }
        count = (int16_t)(uint16_t)((uint16_t)count + (uint16_t)d);
        int16_t y = rate_update(&f, a, count);
        R += alpha * (256.0 * d - R);
        double e = fabs(y - R);
        if (e > worst)
            worst = e;
        if (y_end)
            *y_end = y;
    }
    return worst;
}

static void test_reference(void)
{
    static const uint16_t cutoffs[] = {1, 5, 40, 80, 200, 400, 1000};
    long total = 0;
    for (unsigned i = 0; i < sizeof cutoffs / sizeof cutoffs[0]; i++) {
        uint16_t a = rate_coef(cutoffs[i], CONTROL_HZ);
        double w1 = run_vs_reference(a, 30000, 63, 0, NULL);
        double w2 = run_vs_reference(a, 30000, 63, 1, NULL);
        total += 60000;
        CHECK(w1 < 1.0 && w2 < 1.0,
              "fc %u Hz: |y - R| < 1 Q8 step over 2 x 30000 random ticks (worst %.4f noise, %.4f trajectory)",
              cutoffs[i], w1, w2);
    }
    CHECK(total >= 100000, "%ld random ticks compared with the real-valued filter", total);
}

static void test_no_dead_band(void)
{
    /* 1 Hz cutoff: a*(x - y) < 1 Q8 step for |x - y| < 160; without the
     * residue the output would stop short.  It must reach the exact rate. */
    uint16_t a = rate_coef(1, CONTROL_HZ);
    struct rate_filter f;
    rate_reset(&f, 0);
    int16_t c = 0, y = 0;
    for (int n = 0; n < 20000; n++) {
        c = (int16_t)(c + 3);
        y = rate_update(&f, a, c);
    }
    CHECK_EQ_INT(y, 3 * 256, "constant 3 counts/tick at 1 Hz cutoff settles exactly to 768 (Q8)");
    for (int n = 0; n < 20000; n++) {
        c = (int16_t)(c - 1);
        y = rate_update(&f, a, c);
    }
    CHECK_EQ_INT(y, -256, "then -1 count/tick settles exactly to -256");
    /* one count every third tick: mean 85.33 Q8, the output dithers around it */
    int lo = 32767, hi = -32768;
    for (int n = 0; n < 30000; n++) {
        if (n % 3 == 0)
            c = (int16_t)(c + 1);
        y = rate_update(&f, a, c);
        if (n > 20000) {
            if (y < lo) lo = y;
            if (y > hi) hi = y;
        }
    }
    CHECK(lo >= 84 && hi <= 87, "1/3 count/tick reads 84..87 Q8 (mean 85.3; got %d..%d)", lo, hi);
}

static void test_wrap_and_clamp(void)
{
    uint16_t a = 65535u;    /* almost no filtering: output follows the input */
    struct rate_filter f;
    rate_reset(&f, 32767);
    int16_t y = rate_update(&f, a, -32768);
    CHECK(y >= 255 && y <= 256, "a count wrapping 32767 -> -32768 is +1 count/tick (y = %d)", y);
    rate_reset(&f, 0);
    y = rate_update(&f, a, 1000);
    CHECK(y >= 63 * 256 - 1 && y <= 63 * 256, "a 1000-count jump is clamped to 63 counts/tick (y = %d)", y);
    /* slam between the clamps: x - y exceeds int16, e is clamped */
    int16_t c = 0;
    int ok = 1;
    for (int n = 0; n < 1000; n++) {
        c = (int16_t)(c + ((n & 1) ? 20000 : -20000));
        y = rate_update(&f, a, c);
        if (y < -63 * 256 - 1 || y > 63 * 256 + 1)
            ok = 0;
    }
    CHECK(ok, "alternating +-20000-count steps keep |y| <= 63*256+1 (no overflow)");
    /* the same with slow and mid coefficients and full-range random counts */
    static const uint16_t as[] = {0, 1, 410, 14000, 65535};
    ok = 1;
    for (unsigned i = 0; i < 5; i++) {
        rate_reset(&f, 0);
        for (int n = 0; n < 20000; n++) {
            y = rate_update(&f, as[i], (int16_t)rnd(-32768, 32767));
            if (y < -63 * 256 - 1 || y > 63 * 256 + 1)
                ok = 0;
        }
    }
    CHECK(ok, "full-range random counts, a in {0, 1, 410, 14000, 65535}: output in range, no UB");
    rate_reset(&f, 5);
    CHECK(f.y == 0 && f.frac == 0 && f.last == 5, "rate_reset starts at rest at the given count");
    y = rate_update(&f, 0, 50);
    CHECK_EQ_INT(y, 0, "a = 0 holds the output");
}

/* rate_coef bit for bit as recorded (tests/vectors/rate_coef.txt) from this
 * filter.c (its Q30 products in 64 bits): every cutoff 0..1001 Hz at the control
 * rate, and cutoffs spread over 0..65535 at other rates (saturation, rate 1). */
static void test_coef_vectors(void)
{
    FILE *f = VECTORS_OPEN("rate_coef.txt");
    CHECK(f != 0, "rate_coef.txt opened");
    if (!f)
        return;
    char line[128], *fl[3];
    int n, count = 0, fails = 0;
    while ((n = vectors_line(f, line, sizeof line, fl, 3)) >= 0) {
        unsigned long fs = strtoul(fl[0], 0, 10), fc = strtoul(fl[1], 0, 10), a = strtoul(fl[2], 0, 10);
        if (n != 3 || fs > 65535u || fc > 65535u || a > 65535u) {
            CHECK(0, "well-formed rate_coef.txt line");
            continue;
        }
        uint16_t got = rate_coef((uint16_t)fc, (uint16_t)fs);
        if (got != a && fails++ < 5)
            CHECK(0, "rate_coef(%lu, %lu) = %u, recorded %lu", fc, fs, got, a);
        count++;
    }
    fclose(f);
    CHECK(count >= 1000, "%d rate_coef vectors read", count);
    CHECK_EQ_INT(fails, 0, "every rate_coef vector matches");
}

int main(void)
{
    test_coef();
    test_coef_vectors();
    test_reference();
    test_no_dead_band();
    test_wrap_and_clamp();
    return check_done();
}
