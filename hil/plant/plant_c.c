/*
 * plant_c.c - the plant step (plant_c.h): the hand-written motor, bridge, friction and
 * sensor pieces, the 3 x 3 solve of the generated equations of motion (plant_eom.c) and
 * the RK4 step.  Each piece is a line-for-line transcription of its Python reference
 * (gyrocart/model/motor.py, plant.py, sensors.py), operation for operation in the same
 * order, so that it gives the same doubles: tests/gyrocart/model/test_plant_c.py compares them on
 * random inputs.  Build without -ffast-math and with -ffp-contract=off (hil/plant/plant.mk):
 * a fused multiply-add rounds differently from Python's two operations.
 */
#include <math.h>
#include <stddef.h>

#include "plant_c.h"
#include "plant_eom.h"

static const double TWO_PI = 2.0 * 3.141592653589793;   /* sensors.TWO_PI = 2.0 * math.pi */

/* max(-1.0, min(1.0, d)), as Python evaluates it (NaN gives 1.0) */
static double clip(double d)
{
    double u = d < 1.0 ? d : 1.0;
    return u > -1.0 ? u : -1.0;
}

/* ---- motor.py ---- */

double plant_winding_current(double duty, int brake, double emf, const plant_motor *m,
                             const plant_bridge *b)
{
    double Rt = m->R + 2.0 * b->R_ds_on;
    if (!brake)
        return (duty * b->V_s - emf) / Rt;
    double d = fabs(duty);
    double shrt = -emf / Rt;
    double excess = fabs(emf) - b->V_s - 2.0 * b->V_diode;
    /* coasting conducts through the body diodes only above V_s + 2 V_diode */
    double coast = excess <= 0.0 ? 0.0 : -copysign(excess / m->R, emf);
    return d * shrt + (1.0 - d) * coast;
}

double plant_output_torque(double duty, int brake, double omega, const plant_motor *m,
                           const plant_bridge *b, double *i)
{
    double N = m->N;
    double wm = N * omega;
    double cur = plant_winding_current(duty, brake, m->K_e * wm, m, b);
    if (i)
        *i = cur;
    return N * (m->K_t * cur - m->b_m * wm - m->tau_c * tanh(wm / m->omega_c));
}

/* ---- plant.py: Plant._torque_law and the torque inside Plant.step's f ---- */

typedef struct {
    double A, B;        /* torque = A + B speed - tc tanh(speed / wc) [+ Kt i(ke speed)] */
    double tc, wc, ke, Kt, d;
    int exact;          /* BRAKE with |d| < 1: the coast law's current */
    const plant_motor *m;
    const plant_bridge *b;
} torque_law;

static void law_init(torque_law *L, double duty, int brake, const plant_motor *m,
                     double n_motors, double ratio, const plant_bridge *b)
{
    double Rt = m->R + 2.0 * b->R_ds_on;
    double Kt = m->K_t * ratio * n_motors;
    double visc = m->b_m * ratio * ratio * n_motors;
    double emf_per_speed = m->K_e * ratio;
    double d = clip(duty);
    L->m = m;
    L->b = b;
    L->Kt = Kt;
    L->d = d;
    L->exact = 0;
    /* Plant.step: gimbal tau_c*N, omega_c/N (one motor); wheel tau_c*n, omega_c (ratio 1) */
    L->tc = m->tau_c * ratio * n_motors;
    L->wc = m->omega_c / ratio;
    L->ke = emf_per_speed;
    if (!brake) {
        L->A = Kt * d * b->V_s / Rt;
        L->B = -Kt * emf_per_speed / Rt - visc;
    } else if (fabs(d) >= 1.0) {
        L->A = 0.0;
        L->B = -Kt * emf_per_speed / Rt - visc;
    } else {
        L->A = 0.0;
        L->B = -visc;
        L->exact = 1;
    }
}

static double law_torque(const torque_law *L, double speed)
{
    double M = L->A + L->B * speed - L->tc * tanh(speed / L->wc);
    if (L->exact)
        M = M + L->Kt * plant_winding_current(L->d, 1, L->ke * speed, L->m, L->b);
    return M;
}

double plant_step_torque(double duty, int brake, double speed, const plant_motor *m,
                         double n_motors, double ratio, const plant_bridge *b)
{
    torque_law L;
    law_init(&L, duty, brake, m, n_motors, ratio, b);
    return law_torque(&L, speed);
}

/* ---- sensors.py ---- */

int64_t plant_count(double angle, int32_t cpr, double offset)
{
    double n = floor((angle + offset) * (double)cpr / TWO_PI);
    /* Python's count is unbounded (and raises on NaN); a C cast out of range is undefined */
    if (n >= 9223372036854775808.0)
        return INT64_MAX;
    if (!(n >= -9223372036854775808.0))
        return INT64_MIN;
    return (int64_t)n;
}

/* ---- the equations of motion: the generated M qdd = F, solved (M is symmetric
 * positive definite: LDL^T without pivoting) ---- */

void plant_accel(const plant_params *p, double phi, double alpha, double phid, double alphad,
                 double Omega, double M_u, double F_d, double M_w, double acc[3])
{
    double M[6], F[3];
    if (p->double_gyro)
        plant_eom_double(p, phi, alpha, phid, alphad, Omega, F_d, M_u, M_w, M, F);
    else
        plant_eom_single(p, phi, alpha, phid, alphad, Omega, F_d, M_u, M_w, M, F);
    double a00 = M[0], a01 = M[1], a02 = M[2], a11 = M[3], a12 = M[4], a22 = M[5];
    double l10 = a01 / a00, l20 = a02 / a00;
    double d1 = a11 - l10 * a01;
    double b12 = a12 - l20 * a01;
    double l21 = b12 / d1;
    double d2 = a22 - l20 * a02 - l21 * b12;
    double y0 = F[0], y1 = F[1] - l10 * y0, y2 = F[2] - l20 * y0 - l21 * y1;
    double x2 = y2 / d2;
    double x1 = (y1 - b12 * x2) / d1;
    acc[0] = (y0 - a01 * x1 - a02 * x2) / a00;
    acc[1] = x1;
    acc[2] = x2;
}

/* ---- the step (Plant.step, Plant's properties, _ends) ---- */

static void outputs(plant_state *s, const plant_params *p, double gd, int gb, double wd, int wb,
                    double ad, double Om)
{
    const plant_motor *gm = &p->gimbal, *wm = &p->wheel;
    s->i_gimbal = plant_winding_current(clip(gd), gb, gm->K_e * gm->N * ad, gm, &p->bridge);
    s->i_wheel = plant_winding_current(clip(wd), wb, wm->K_e * Om, wm, &p->bridge);
    s->M_u = plant_output_torque(clip(gd), gb, ad, gm, &p->bridge, NULL);
    s->M_w = p->n_wheel_motors * plant_output_torque(clip(wd), wb, Om, wm, &p->bridge, NULL);
    double ip = p->bridge.I_peak;
    s->overcurrent = fabs(s->i_gimbal) > ip || fabs(s->i_wheel) > ip;
}

static void ends(plant_state *s, const plant_params *p)
{
    s->p1[0] = s->phi; s->p1[1] = s->alpha; s->p1[2] = s->theta; s->p1[3] = s->tilt;
    s->v1[0] = s->phidot; s->v1[1] = s->alphadot; s->v1[2] = s->Omega;
    s->v1[3] = p->tilt_wc * (s->phi - s->tilt);
}

void plant_init(plant_state *s, const plant_params *p, double phi, double alpha,
                double phidot, double alphadot, double Omega)
{
    s->t = 0.0;
    s->phi = phi; s->alpha = alpha; s->phidot = phidot; s->alphadot = alphadot;
    s->Omega = Omega;
    s->theta = 0.0;
    s->tilt = phi;
    s->dt = 0.0;
    outputs(s, p, 0.0, 0, 0.0, 0, alphadot, Omega);
    ends(s, p);
    for (int k = 0; k < 4; k++) {
        s->p0[k] = s->p1[k];
        s->v0[k] = s->v1[k];
    }
}

typedef struct {
    const plant_params *p;
    torque_law g, w;
    double Fd, wc;
} step_ctx;

/* Plant.step's f: (phidd, alphadd, Omegadot, tilt-dot) */
static void f(const step_ctx *c, double phi, double alpha, double phid, double alphad, double Om,
              double tilt, double out[4])
{
    double Mu = law_torque(&c->g, alphad);
    double Mw = law_torque(&c->w, Om);
    plant_accel(c->p, phi, alpha, phid, alphad, Om, Mu, c->Fd, Mw, out);
    out[3] = c->wc * (phi - tilt);
}

void plant_step(plant_state *s, const plant_params *p, double gimbal_duty, int gimbal_brake,
                double wheel_duty, int wheel_brake, double F_d, double dt)
{
    step_ctx c;
    c.p = p;
    c.Fd = F_d;
    c.wc = p->tilt_wc;
    law_init(&c.g, gimbal_duty, gimbal_brake, &p->gimbal, 1.0, p->gimbal.N, &p->bridge);
    law_init(&c.w, wheel_duty, wheel_brake, &p->wheel, p->n_wheel_motors, 1.0, &p->bridge);

    for (int k = 0; k < 4; k++) {
        s->p0[k] = s->p1[k];
        s->v0[k] = s->v1[k];
    }
    double x1 = s->phi, x2 = s->alpha, v1 = s->phidot, v2 = s->alphadot, Om = s->Omega;
    double th = s->theta, ti = s->tilt;
    /* currents and torques at the start of the step */
    outputs(s, p, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, v2, Om);

    int n = p->substeps;
    double h = dt / n;
    double hh = 0.5 * h;
    double h6 = h / 6.0;
    double k1[4], k2[4], k3[4], k4[4];
    for (int i = 0; i < n; i++) {
        f(&c, x1, x2, v1, v2, Om, ti, k1);
        double va = v1 + hh * k1[0], vb = v2 + hh * k1[1], oa = Om + hh * k1[2];
        f(&c, x1 + hh * v1, x2 + hh * v2, va, vb, oa, ti + hh * k1[3], k2);
        double vc = v1 + hh * k2[0], vd = v2 + hh * k2[1], ob = Om + hh * k2[2];
        f(&c, x1 + hh * va, x2 + hh * vb, vc, vd, ob, ti + hh * k2[3], k3);
        double ve = v1 + h * k3[0], vf = v2 + h * k3[1], oc = Om + h * k3[2];
        f(&c, x1 + h * vc, x2 + h * vd, ve, vf, oc, ti + h * k3[3], k4);
        x1 += h6 * (v1 + 2.0 * (va + vc) + ve);
        x2 += h6 * (v2 + 2.0 * (vb + vd) + vf);
        th += h6 * (Om + 2.0 * (oa + ob) + oc);
        v1 += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]);
        v2 += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]);
        Om += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]);
        ti += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]);
    }
    s->phi = x1; s->alpha = x2; s->phidot = v1; s->alphadot = v2; s->Omega = Om;
    s->theta = th; s->tilt = ti;
    s->t += dt;
    s->dt = dt;
    ends(s, p);
}

/* ---- sensors on the step (Plant.counts, interpolate, edges) ---- */

void plant_counts(const plant_state *s, const plant_params *p, int64_t n[3])
{
    n[PLANT_TILT] = plant_count(s->tilt, p->tilt_cpr, p->tilt_offset);
    n[PLANT_GIMBAL] = plant_count(s->alpha, p->gimbal_cpr, p->gimbal_offset);
    n[PLANT_TACH] = plant_count(s->theta, p->tach_cpr, 0.0);
}

void plant_interpolate(const plant_state *s, double u, double out[4])
{
    double dt = s->dt;
    double s2 = u * u, s3 = u * u * u;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + u, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    for (int k = 0; k < 4; k++)
        out[k] = h00 * s->p0[k] + h10 * dt * s->v0[k] + h01 * s->p1[k] + h11 * dt * s->v1[k];
}

int plant_edges(const plant_state *s, const plant_params *p, int ch, double *frac,
                int64_t *cnt, int max)
{
    int idx;
    int32_t cpr;
    double off;
    switch (ch) {
    case PLANT_TILT: idx = 3; cpr = p->tilt_cpr; off = p->tilt_offset; break;
    case PLANT_GIMBAL: idx = 1; cpr = p->gimbal_cpr; off = p->gimbal_offset; break;
    case PLANT_TACH: idx = 2; cpr = p->tach_cpr; off = 0.0; break;
    default: return -1;
    }
    int64_t n0 = plant_count(s->p0[idx], cpr, off);
    int64_t n1 = plant_count(s->p1[idx], cpr, off);
    if (n0 == n1)
        return 0;
    uint64_t total = n1 > n0 ? (uint64_t)n1 - (uint64_t)n0 : (uint64_t)n0 - (uint64_t)n1;
    if (max < 0 || total > (uint64_t)max)
        return -1;
    double dt = s->dt;
    double p0 = s->p0[idx], v0 = s->v0[idx] * dt, p1 = s->p1[idx], v1 = s->v1[idx] * dt;
    int up = n1 > n0;
    double dp = p1 - p0;
    /* the Hermite cubic in power form: p(s) = c0 + c1 s + c2 s^2 + c3 s^3 */
    double c0 = p0, c1 = v0;
    double c2 = 3.0 * dp - 2.0 * v0 - v1;
    double c3 = -2.0 * dp + v0 + v1;
    int k = 0;
    for (int64_t n = up ? n0 + 1 : n0; up ? n <= n1 : n > n1; n += up ? 1 : -1) {
        /* boundary crossed into count n (up) or out of n (down) */
        double level = (double)n * TWO_PI / (double)cpr - off;
        /* Newton from the linear guess; bisection if it does not settle inside [0, 1]
         * (Plant.edges says why 1e-6 is enough) */
        double u = (level - p0) / dp;
        double step = 1.0;
        for (int it = 0; it < 6; it++) {
            double dr = c1 + u * (2.0 * c2 + 3.0 * c3 * u);
            if (dr == 0.0)
                break;
            step = (c0 + u * (c1 + u * (c2 + u * c3)) - level) / dr;
            u -= step;
            if (-1e-6 < step && step < 1e-6)
                break;
        }
        if (!(0.0 <= u && u <= 1.0) || fabs(step) >= 1e-6) {
            double lo = 0.0, hi = 1.0;
            for (int it = 0; it < 40; it++) {
                u = 0.5 * (lo + hi);
                if ((c0 + u * (c1 + u * (c2 + u * c3)) < level) == up)
                    lo = u;
                else
                    hi = u;
            }
            u = 0.5 * (lo + hi);
        }
        frac[k] = u;
        cnt[k] = up ? n : n - 1;
        k++;
    }
    return k;
}
