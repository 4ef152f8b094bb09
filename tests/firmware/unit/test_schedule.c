/*
 * test_schedule.c - the gain schedule on flywheel speed (logic/schedule.h):
 * exact answers at the points and between them, clamping outside the table,
 * monotonic segments, the documented error bound against exact linear
 * interpolation at every rpm, extreme gains (sanitizers), validation of the
 * table, and the supervisor's reaction to the flywheel sagging below the
 * arming speed while balancing.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "logic/cart.h"
#include "logic/params.h"
#include "logic/schedule.h"
#include "logic/supervisor.h"

static struct params three_points(void)
{
    struct params p;
    params_defaults(&p);
    p.SCHED_N = 3;
    p.WHEEL_ARM = 2000;
    p.K_ALPHA = -100, p.C_ALPHA = 400, p.K_PHI = 3000, p.K_PHIDOT = 0;
    p.SCHED1_RPM = 3000;
    p.SCHED1_KA = -300, p.SCHED1_CA = 800, p.SCHED1_KP = 6000, p.SCHED1_KPD = 100;
    p.SCHED2_RPM = 5000;
    p.SCHED2_KA = -244, p.SCHED2_CA = 1197, p.SCHED2_KP = 8843, p.SCHED2_KPD = 0;
    return p;
}

static int same_gains(struct ctl_gains a, struct ctl_gains b)
{
    return a.k_alpha == b.k_alpha && a.c_alpha == b.c_alpha && a.k_phi == b.k_phi && a.k_phidot == b.k_phidot;
}

static struct ctl_gains at(const struct sched *s, int rpm)
{
    struct ctl_gains g;
    sched_gains(s, (int16_t)rpm, &g);
    return g;
}

static int16_t field(struct ctl_gains g, int k)
{
    return k == 0 ? g.k_alpha : k == 1 ? g.c_alpha : k == 2 ? g.k_phi : g.k_phidot;
}

static void test_known_answers(void)
{
    struct params p = three_points();
    struct sched s;
    CHECK_EQ_INT(sched_check(&p), SCHED_OK, "three increasing points are valid");
    sched_configure(&s, &p);
    CHECK_EQ_INT(s.n, 3, "three points in use");
    CHECK_EQ_INT(s.recip[0], 16777, "recip of a 1000 rpm span: floor(2^24/1000)");
    CHECK_EQ_INT(s.recip[1], 8388, "recip of a 2000 rpm span");
    struct ctl_gains g0 = {-100, 400, 3000, 0}, g1 = {-300, 800, 6000, 100}, g2 = {-244, 1197, 8843, 0};
    CHECK(same_gains(at(&s, 2000), g0), "exactly point 0 at 2000 rpm");
    CHECK(same_gains(at(&s, 3000), g1), "exactly point 1 at 3000 rpm");
    CHECK(same_gains(at(&s, 5000), g2), "exactly point 2 at 5000 rpm");
    struct ctl_gains m = at(&s, 2500);
    CHECK(m.k_alpha == -200 && m.c_alpha == 600 && m.k_phi == 4500 && m.k_phidot == 50,
          "midway 2000..3000: -200, 600, 4500, 50 (got %d %d %d %d)", m.k_alpha, m.c_alpha, m.k_phi, m.k_phidot);
    m = at(&s, 4000);   /* midway 3000..5000: -272, 998.5, 7421.5, 50 */
    CHECK(m.k_alpha == -272 && abs(m.c_alpha - 998) <= 1 && abs(m.k_phi - 7421) <= 1 && m.k_phidot == 50,
          "midway 3000..5000 (got %d %d %d %d)", m.k_alpha, m.c_alpha, m.k_phi, m.k_phidot);
    /* clamped outside the table */
    CHECK(same_gains(at(&s, 1999), g0) && same_gains(at(&s, 0), g0) && same_gains(at(&s, -500), g0) &&
          same_gains(at(&s, INT16_MIN), g0), "below the lowest point: point 0's gains");
    CHECK(same_gains(at(&s, 5001), g2) && same_gains(at(&s, 9000), g2) && same_gains(at(&s, INT16_MAX), g2),
          "above the highest point: the last point's gains");
}

static void test_bound_and_monotonic(void)
{
    struct params p = three_points();
    struct sched s;
    sched_configure(&s, &p);
    const int rpm[3] = {2000, 3000, 5000};
    int bound_ok = 1, mono_ok = 1;
    for (int seg = 0; seg < 2; seg++) {
        for (int k = 0; k < 4; k++) {
            double a = field(s.g[seg], k), b = field(s.g[seg + 1], k);
            double tol = 0.5 + fabs(b - a) * 36.0 / 65536.0;
            int prev = field(at(&s, rpm[seg]), k);
            for (int r = rpm[seg]; r <= rpm[seg + 1]; r++) {
                int got = field(at(&s, r), k);
                double exact = a + (b - a) * (r - rpm[seg]) / (double)(rpm[seg + 1] - rpm[seg]);
                if (fabs(got - exact) > tol + 1e-9) {
                    bound_ok = 0;
                    printf("# seg %d gain %d rpm %d: got %d exact %.3f\n", seg, k, r, got, exact);
                }
                if ((b >= a && got < prev) || (b < a && got > prev))
                    mono_ok = 0;
                prev = got;
            }
        }
    }
    CHECK(bound_ok, "every rpm of both segments within 1/2 + |dg| 36/2^16 of exact linear interpolation");
    CHECK(mono_ok, "each gain monotonic along each segment, through the points");

    /* extremes: the largest steps allowed (+-32767) over the shortest and the longest
     * span, and extreme constant gains (sanitizers watch) */
    params_defaults(&p);
    p.SCHED_N = 2;
    for (int span_i = 0; span_i < 2; span_i++) {
        p.WHEEL_ARM = 0;
        p.SCHED1_RPM = span_i == 0 ? SCHED_MIN_SPAN : 9000;
        p.K_ALPHA = -16384, p.SCHED1_KA = 16383;
        p.C_ALPHA = 16383, p.SCHED1_CA = -16384;
        p.K_PHI = INT16_MIN, p.SCHED1_KP = INT16_MIN;
        p.K_PHIDOT = INT16_MAX, p.SCHED1_KPD = INT16_MAX;
        CHECK_EQ_INT(sched_check(&p), SCHED_OK, "span %d rpm is valid", p.SCHED1_RPM);
        sched_configure(&s, &p);
        int ok = 1, prev = INT16_MIN, prev_c = INT16_MAX;
        for (int r = 0; r <= p.SCHED1_RPM; r++) {
            struct ctl_gains g = at(&s, r);
            double exact = -16384.0 + 32767.0 * r / p.SCHED1_RPM;
            double tol = 0.5 + 32767.0 * 36.0 / 65536.0;
            if (fabs(g.k_alpha - exact) > tol || fabs(g.c_alpha + exact + 1.0) > tol || g.k_alpha < prev ||
                g.c_alpha > prev_c || g.k_phi != INT16_MIN || g.k_phidot != INT16_MAX)
                ok = 0;
            prev = g.k_alpha;
            prev_c = g.c_alpha;
        }
        CHECK(ok, "steps of +-32767 over %d rpm: within the bound, monotonic, constant gains exact",
              p.SCHED1_RPM);
    }
    p.SCHED1_KA = 16384;     /* a step of 32768 */
    CHECK_EQ_INT(sched_check(&p), SCHED_E_STEP, "a gain step beyond int16 refused");
    sched_configure(&s, &p);
    CHECK_EQ_INT(s.n, 1, "and configures as one point");
    p.SCHED1_KA = 16383;
    p.SCHED1_KPD = 0;        /* k_phidot: 32767 -> 0, a step of -32767 */
    CHECK_EQ_INT(sched_check(&p), SCHED_OK, "step -32767 accepted");
    p.K_PHIDOT = INT16_MIN + 1, p.SCHED1_KPD = 0;
    CHECK_EQ_INT(sched_check(&p), SCHED_OK, "step +32767 accepted");
    p.K_PHIDOT = INT16_MIN;
    CHECK_EQ_INT(sched_check(&p), SCHED_E_STEP, "step +32768 refused");
}

static void test_validation(void)
{
    struct params p;
    params_defaults(&p);
    struct sched s;
    CHECK_EQ_INT(p.SCHED_N, 1, "default: one point");
    CHECK_EQ_INT(sched_check(&p), SCHED_OK, "the defaults are a valid table");
    sched_configure(&s, &p);
    struct ctl_gains base = {p.K_ALPHA, p.C_ALPHA, p.K_PHI, p.K_PHIDOT};
    int same = 1;
    for (int r = -100; r <= 9100; r += 7)
        same &= same_gains(at(&s, r), base);
    CHECK(s.n == 1 && same, "one-point table: the single gain set at every speed");

    p = three_points();
    p.SCHED_N = 0;
    CHECK_EQ_INT(sched_check(&p), SCHED_E_COUNT, "sched_n = 0 refused");
    p.SCHED_N = 5;
    CHECK_EQ_INT(sched_check(&p), SCHED_E_COUNT, "sched_n = 5 refused");
    sched_configure(&s, &p);
    CHECK_EQ_INT(s.n, 1, "an invalid table falls back to point 0");
    p = three_points();
    p.SCHED1_RPM = 2000 + SCHED_MIN_SPAN - 1;
    CHECK_EQ_INT(sched_check(&p), SCHED_E_ORDER, "points closer than %d rpm refused", SCHED_MIN_SPAN);
    p.SCHED1_RPM = 2000 + SCHED_MIN_SPAN;
    CHECK_EQ_INT(sched_check(&p), SCHED_OK, "points exactly %d rpm apart accepted", SCHED_MIN_SPAN);
    p = three_points();
    p.SCHED2_RPM = 2500;
    CHECK_EQ_INT(sched_check(&p), SCHED_E_ORDER, "a decreasing speed refused");
    p.SCHED_N = 2;
    CHECK_EQ_INT(sched_check(&p), SCHED_OK, "unused points are not checked");
    p = three_points();
    p.WHEEL_ARM = 3000;
    CHECK_EQ_INT(sched_check(&p), SCHED_E_ORDER, "wheel_arm (point 0) at point 1's speed refused");
}

static struct sup_input balancing_at(int rpm)
{
    struct sup_input in;
    memset(&in, 0, sizeof in);
    in.index_seen = 1;
    in.wheel_valid = 1;
    in.wheel_rpm = (int16_t)rpm;
    return in;
}

static void test_supervisor_sag(void)
{
    struct sup_config c;
    struct supervisor s;
    struct sup_output o;
    supervisor_configure(&c, 300, 1000, 10, 2000);
    CHECK_EQ_INT(c.wheel_floor, 2000 - SUP_WHEEL_HYST_RPM, "no sag configured: the floor is the hysteresis below wheel_arm");
    supervisor_set_sag(&c, 250);
    CHECK_EQ_INT(c.wheel_floor, 1750, "floor = wheel_arm - wheel_sag");

    supervisor_boot(&s, SUP_BALANCING, 0, 0);
    struct sup_input in = balancing_at(2000);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_BALANCING && o.fault == 0, "at the arming speed: balancing, no flag");
    in = balancing_at(1900);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_BALANCING && o.fault == SUP_F_WHEEL_LOW && s.fault == 0 && o.gimbal == GIMBAL_DRIVE,
          "below wheel_arm, above the floor: still balancing, WHEEL_LOW warning (not latched)");
    in = balancing_at(1750);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_BALANCING && o.fault == SUP_F_WHEEL_LOW, "at the floor: still balancing");
    in = balancing_at(2100);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_BALANCING && o.fault == 0, "speed back: the warning goes");
    in = balancing_at(1900);
    supervisor_step(&s, &c, &in, &o);
    in = balancing_at(1749);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_FAULT && (o.fault & SUP_F_WHEEL_SLOW) && !(o.fault & SUP_F_WHEEL_LOW) &&
          o.gimbal == GIMBAL_BRAKE && o.wheel == WHEEL_COAST,
          "below the floor: FAULT WHEEL_SLOW, gimbal braked, flywheel coasting");

    /* a sag narrower than the hysteresis (the parameter's range starts at it; the
     * configuration does not trust that): the hysteresis below wheel_arm */
    supervisor_configure(&c, 300, 1000, 10, 2000);
    supervisor_set_sag(&c, 0);
    CHECK_EQ_INT(c.wheel_floor, 2000 - SUP_WHEEL_HYST_RPM, "wheel_sag 0: the hysteresis");
    supervisor_set_sag(&c, SUP_WHEEL_HYST_RPM - 1);
    CHECK_EQ_INT(c.wheel_floor, 2000 - SUP_WHEEL_HYST_RPM, "a sag below the hysteresis: the hysteresis");
    supervisor_boot(&s, SUP_BALANCING, 0, 0);
    in = balancing_at(2000 - SUP_WHEEL_HYST_RPM);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_BALANCING && o.fault == SUP_F_WHEEL_LOW, "wheel_sag 0: at the floor, still balancing");
    in = balancing_at(2000 - SUP_WHEEL_HYST_RPM - 1);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.state == SUP_FAULT && o.fault == SUP_F_WHEEL_SLOW, "wheel_sag 0: fault below the hysteresis");

    /* a sag larger than wheel_arm: floor 0 */
    supervisor_set_sag(&c, 9000);
    CHECK_EQ_INT(c.wheel_floor, 0, "sag beyond wheel_arm: floor 0");

    /* arming is refused below wheel_arm whatever the sag */
    supervisor_set_sag(&c, 500);
    supervisor_boot(&s, SUP_READY, 0, 0);
    in = balancing_at(1990);
    in.cmd = SUP_CMD_ARM;
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.result == SUP_R_WHEEL_SLOW && o.state != SUP_BALANCING, "ARM below the lowest point refused");
    supervisor_boot(&s, SUP_READY, 0, 0);
    in = balancing_at(2000);
    in.cmd = SUP_CMD_ARM;
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.result == SUP_R_OK && o.state == SUP_BALANCING, "ARM at the lowest point accepted");
    /* the warning is for balancing only */
    supervisor_boot(&s, SUP_SPINUP, 0, 0);
    in = balancing_at(1900);
    supervisor_step(&s, &c, &in, &o);
    CHECK(o.fault == 0, "no WHEEL_LOW outside BALANCING");
}

/* The tick (cart.c) uses the schedule's gains at the measured speed, and
 * recomputes them when the speed or the configuration changes. */
static void test_cart_tick_uses_schedule(void)
{
    struct params p = three_points();
    struct cart_config cfg;
    struct cart c;
    struct cart_in in;
    memset(&in, 0, sizeof in);
    cart_configure(&cfg, &p);
    cart_init(&c, &cfg, &in);
    c.fw.rpm = 2500;
    cart_tick(&c, &cfg, &in);
    CHECK(c.gains.k_alpha == -200 && c.gains.k_phi == 4500 && c.gains_rpm == 2500,
          "tick at 2500 rpm: the interpolated gains");
    c.fw.rpm = 5000;
    cart_tick(&c, &cfg, &in);
    CHECK(c.gains.k_alpha == -244 && c.gains.k_phi == 8843, "speed changed: recomputed (point 2)");
    p.SCHED2_KP = 9000;
    cart_configure(&cfg, &p);   /* in place: a new generation */
    c.fw.rpm = 5000;
    cart_tick(&c, &cfg, &in);
    CHECK_EQ_INT(c.gains.k_phi, 9000, "configuration changed at the same speed: recomputed");
    struct params d;
    params_defaults(&d);
    cart_configure(&cfg, &d);
    c.fw.rpm = 3000;
    cart_tick(&c, &cfg, &in);
    CHECK(c.gains.k_alpha == d.K_ALPHA && c.gains.c_alpha == d.C_ALPHA && c.gains.k_phi == d.K_PHI,
          "defaults: the single gain set");
}

int main(void)
{
    test_known_answers();
    test_bound_and_monotonic();
    test_validation();
    test_supervisor_sag();
    test_cart_tick_uses_schedule();
    return check_done();
}
