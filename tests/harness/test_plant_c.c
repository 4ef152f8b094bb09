/* Host test of the plant step in C (hil/plant) under AddressSanitizer and
 * UndefinedBehaviorSanitizer: the inputs the Python comparison cannot make (NaN, counts
 * beyond int64, more edges than a buffer holds).  The values against the Python Plant are
 * tests/gyrocart/model/test_plant_c.py's. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "plant_c.h"

static plant_params cart(void)
{
    /* a scaled single-gyro cart, round numbers (only plausibility matters here) */
    plant_params p;
    memset(&p, 0, sizeof p);
    p.m_B = 2.0; p.I_B11 = 0.02; p.I_B22 = 0.02; p.I_B33 = 0.01; p.d1 = 0.1;
    p.m_C = 0.3; p.I_C11 = 1e-3; p.I_C22 = 1.2e-3; p.I_C33 = 1e-3;
    p.m_G = 0.5; p.I_G11 = 5e-4; p.I_G33 = 1e-3; p.d2 = 0.15; p.g = 9.81;
    p.double_gyro = 0; p.n_wheel_motors = 1.0;
    plant_motor m = { 2.0, 0.02, 0.02, 1e-6, 1e-3, 1.0, 1e-6, 30.0 };
    p.gimbal = m;
    m.N = 1.0;
    p.wheel = m;
    plant_bridge b = { 12.0, 0.3, 0.9, 6.0 };
    p.bridge = b;
    p.tilt_wc = 2.0 * 3.141592653589793 * 80.0;
    p.tilt_cpr = 4000; p.gimbal_cpr = 2000; p.tach_cpr = 8;
    p.substeps = 1;
    return p;
}

int main(void)
{
    plant_params p = cart();
    plant_state a, b;

    CHECK(plant_count(NAN, 4000, 0.0) == INT64_MIN, "NaN angle: INT64_MIN, no undefined cast");
    CHECK(plant_count(1e300, 4000, 0.0) == INT64_MAX, "huge angle saturates up");
    CHECK(plant_count(-1e300, 4000, 0.0) == INT64_MIN, "huge negative angle saturates down");
    CHECK(plant_count(INFINITY, 4000, 0.0) == INT64_MAX, "infinite angle saturates");
    CHECK(plant_count(-1e-12, 4000, 0.0) == -1 && plant_count(0.0, 4000, 0.0) == 0,
          "floor, not truncation, about zero");

    /* a NaN duty is clipped to 1, as Python's max(-1.0, min(1.0, nan)) gives */
    plant_init(&a, &p, 0.05, 0.3, 0.0, 0.0, 500.0);
    b = a;
    plant_step(&a, &p, NAN, 0, NAN, 0, 0.0, 1e-3);
    plant_step(&b, &p, 1.0, 0, 1.0, 0, 0.0, 1e-3);
    CHECK(a.phi == b.phi && a.alpha == b.alpha && a.phidot == b.phidot && a.alphadot == b.alphadot
          && a.Omega == b.Omega && a.theta == b.theta && a.tilt == b.tilt && a.M_u == b.M_u
          && a.M_w == b.M_w && a.i_gimbal == b.i_gimbal && a.i_wheel == b.i_wheel,
          "NaN duty steps as duty 1");

    /* edges: an invalid channel, a buffer too small, and counts beyond int64 */
    double frac[4];
    int64_t cnt[4];
    CHECK_EQ_INT(plant_edges(&a, &p, 7, frac, cnt, 4), -1, "unknown channel refused");
    int k = plant_edges(&a, &p, PLANT_TACH, frac, cnt, 0);
    CHECK(k == -1 || k == 0, "no room: -1 unless there is nothing to write");
    plant_init(&a, &p, 0.0, 0.0, 0.0, 0.0, 0.0);
    a.p0[2] = -1e300;
    a.p1[2] = 1e300;
    a.dt = 1e-3;
    CHECK_EQ_INT(plant_edges(&a, &p, PLANT_TACH, frac, cnt, 4), -1,
                 "the whole int64 range of counts does not fit");

    /* the brake's coast law, several substeps, the double gyro: defined and finite */
    p.substeps = 3;
    p.double_gyro = 1;
    p.n_wheel_motors = 2.0;
    plant_init(&a, &p, 0.05, 0.3, 0.1, -0.2, 3000.0);
    for (int i = 0; i < 200; i++)
        plant_step(&a, &p, 0.3, 1, -0.5, 1, 0.5, 1e-3);
    CHECK(isfinite(a.phi) && isfinite(a.alpha) && isfinite(a.Omega) && isfinite(a.i_wheel),
          "200 braked steps stay finite");
    CHECK(fabs(a.t - 0.2) < 1e-12, "time advanced by the steps");
    return check_done();
}
