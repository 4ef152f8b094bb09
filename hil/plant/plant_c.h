/*
 * plant_c.h - the cart's plant step in C, for the harness's per-millisecond loop.
 *
 * The same model as the Python reference gyrocart.model.plant.Plant: the equations of
 * motion generated from the symbolic derivation (plant_eom.c, by gyrocart.model.codegen),
 * the motor/bridge/friction/sensor pieces by hand (plant_c.c), one classical RK4 step
 * per substep with the bridge inputs held.  Physics in SI.  The parameters are filled from
 * the Python cart object (gyrocart.model.cplant.params_of).
 *
 *   plant_state s; plant_init(&s, &p, phi, alpha, phidot, alphadot, Omega);
 *   plant_step(&s, &p, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d, 1e-3);
 *   plant_counts(&s, &p, n);     n[PLANT_TILT], n[PLANT_GIMBAL], n[PLANT_TACH]
 */
#ifndef GYROCART_PLANT_C_H
#define GYROCART_PLANT_C_H

#include <stdint.h>

/* A brushed DC motor (gyrocart.model.cart.Motor); speeds after the gear ratio N. */
typedef struct {
    double R, K_t, K_e, b_m, tau_c, omega_c, J_m, N;
} plant_motor;

/* The LMD18201 bridge (gyrocart.model.cart.Bridge). */
typedef struct {
    double V_s, R_ds_on, V_diode, I_peak;
} plant_bridge;

typedef struct {
    /* The symbolic model's parameters, named as its symbols (gyrocart.model.symbolic):
     * I_C22 is the cage's with the gimbal rotor's reflected inertia N^2 J_m lumped in
     * (k5 - I_G11), g is g cos(gamma); psidot and sigma are the track's (or Plant's). */
    double m_B, I_B11, I_B22, I_B33, d1, m_C, I_C11, I_C22, I_C33, m_G, I_G11, I_G33, d2,
           m_L, I_L11, I_L22, I_L33, x_l, y_l, z_l, g, psidot, sigma;
    int double_gyro;            /* 1: two counter-rotating gyros (eq 21-22) */
    double n_wheel_motors;      /* 2.0 for the double gyro (one motor per wheel), else 1.0 */
    plant_motor gimbal, wheel;
    plant_bridge bridge;
    double tilt_wc;             /* the tilt sensor's low-pass corner, rad/s */
    int32_t tilt_cpr, gimbal_cpr, tach_cpr;   /* counts per revolution (x4 decoded) */
    double tilt_offset, gimbal_offset;        /* zero-trim errors, rad */
    int substeps;               /* RK4 steps per plant_step (>= 1) */
} plant_params;

enum { PLANT_TILT = 0, PLANT_GIMBAL = 1, PLANT_TACH = 2 };

typedef struct {
    double t;                                   /* s */
    double phi, alpha, phidot, alphadot, Omega; /* rad, rad/s; Omega: wheel rel. cage */
    double theta;                               /* wheel angle rel. the cage (tachometer), rad */
    double tilt;                                /* tilt sensor's low-pass output, rad */
    /* positions (phi, alpha, theta, tilt) and their rates at both ends of the last step,
     * for the cubic Hermite interpolation of encoder edges; dt of the last step */
    double p0[4], v0[4], p1[4], v1[4], dt;
    /* at the start of the last step (Plant's properties of the same names) */
    double i_gimbal, i_wheel;   /* winding currents, A (i_wheel: each motor) */
    double M_u, M_w;            /* gimbal torque at the cage, torque on the wheel(s), N m */
    int overcurrent;            /* a winding current above the bridge's I_peak */
} plant_state;

/* The state at rest values given (Plant's constructor): tilt = phi, theta = 0, t = 0,
 * and the outputs of a step with zero inputs. */
void plant_init(plant_state *s, const plant_params *p, double phi, double alpha,
                double phidot, double alphadot, double Omega);

/* Advance by dt seconds with the bridge inputs held (Plant.step).  Duties are clipped
 * to [-1, 1]; brake is the BRAKE pin (nonzero = set); F_d (N) is the disturbance at b. */
void plant_step(plant_state *s, const plant_params *p, double gimbal_duty, int gimbal_brake,
                double wheel_duty, int wheel_brake, double F_d, double dt);

/* Encoder counts now (Plant.counts): n[PLANT_TILT], n[PLANT_GIMBAL], n[PLANT_TACH]. */
void plant_counts(const plant_state *s, const plant_params *p, int64_t n[3]);

/* Cubic Hermite (phi, alpha, theta, tilt) at fraction u in [0, 1] of the last step. */
void plant_interpolate(const plant_state *s, double u, double out[4]);

/* The fractions of the last step at which channel ch's count changed and the count from
 * then on (Plant.edges), in time order: returns how many (at most max are written), or
 * -1 if more than max. */
int plant_edges(const plant_state *s, const plant_params *p, int ch, double *frac,
                int64_t *cnt, int max);

/* ---- the pieces, exposed for their tests against the Python model ---- */

/* (phidd, alphadd, Omegadot) of the dynamic-Omega model (dynamics.make_accel). */
void plant_accel(const plant_params *p, double phi, double alpha, double phid, double alphad,
                 double Omega, double M_u, double F_d, double M_w, double acc[3]);

/* motor.winding_current: average winding current (A) at signed duty, back-EMF emf (V). */
double plant_winding_current(double duty, int brake, double emf, const plant_motor *m,
                             const plant_bridge *b);

/* motor.output_torque's torque (N m at the output shaft), current in *i (may be NULL). */
double plant_output_torque(double duty, int brake, double omega, const plant_motor *m,
                           const plant_bridge *b, double *i);

/* The torque Plant.step applies inside the step: its _torque_law (A + B speed - Coulomb
 * [+ the coast law's current]) for n_motors motors of ratio `ratio` at output speed. */
double plant_step_torque(double duty, int brake, double speed, const plant_motor *m,
                         double n_motors, double ratio, const plant_bridge *b);

/* sensors.count: floor((angle + offset) cpr / 2 pi); beyond int64 the nearest end of
 * it, NaN INT64_MIN (where Python's integers keep growing, or it raises). */
int64_t plant_count(double angle, int32_t cpr, double offset);

#endif
