/*
 * test_closed_loop.c - the fixed-point controller and the supervisor in a
 * loop with the linearized single-gyro cart (docs/model.md's linear model
 * with psidot = 0):
 *     J  phi''   = k7 g phi - H alpha'
 *     k5 alpha'' = H phi' + M_u,        M_u = kd * duty
 * with the parameter table's default gains and the unit conversions of
 * docs/control.md (kd = 3e-3 N m per duty step, 7200 tilt counts/rev,
 * 8000 gimbal counts/rev).  It checks that the defaults balance the model
 * from a tilt, through quantized encoders, the 40 Hz rate filters and the
 * 1 kHz tick, and that a destabilized loop ends in FALLEN with the gimbal
 * braked.  The plant (J = 0.05, k5 = 1e-3, H = 0.276, k7 g = 3.7) is the
 * estimate the defaults were chosen for; it is not a model of the real cart.
 */
#include <math.h>
#include <stdint.h>

#include "check.h"
#include "config.h"
#include "logic/angles.h"
#include "logic/control.h"
#include "logic/recovery.h"
#include "logic/supervisor.h"

#define PI 3.14159265358979323846
#define J_ROLL 0.05
#define K5 1e-3
#define H 0.276
#define GRAV 3.7
#define KD 3e-3
#define TILT_CPR 7200.0
#define GIMBAL_CPR 8000.0
#define SUBSTEPS 20

struct cart {
    double phi, phid, alpha, alphad;
};

/* one tick of the plant, the torque held; braked: the shorted winding
 * damps the gimbal (a strong viscous term) instead of the PWM torque */
static void plant(struct cart *x, double torque, int braked)
{
    double dt = 1.0 / CONTROL_HZ / SUBSTEPS;
    for (int i = 0; i < SUBSTEPS; i++) {
        double m = braked ? -0.5 * x->alphad : torque;
        double phidd = (GRAV * x->phi - H * x->alphad) / J_ROLL;
        double alphadd = (H * x->phid + m) / K5;
        x->phid += phidd * dt;
        x->alphad += alphadd * dt;
        x->phi += x->phid * dt;
        x->alpha += x->alphad * dt;
        /* the tilt stop at 15 degrees */
        if (fabs(x->phi) > 15.0 * PI / 180.0) {
            x->phi = copysign(15.0 * PI / 180.0, x->phi);
            x->phid = 0;
        }
    }
}

static int16_t counts(double angle, double cpr)
{
    return (int16_t)(uint16_t)(uint32_t)(int64_t)floor(angle * cpr / (2.0 * PI));
}

struct run_result {
    uint8_t state;
    uint16_t fault;
    double max_phi, final_phi, final_alpha, max_alpha;
    int fallen_at, sat_ticks;
};

static struct run_result run(int16_t k_alpha, int16_t c_alpha, int16_t k_phi, double phi0_deg, int ticks)
{
    struct ctl_config cc;
    struct ctl_state cs;
    struct ctl_output co;
    struct sup_config sc;
    struct supervisor sv;
    struct sup_output so;
    struct angle_config ac;
    struct tilt tl;
    control_configure(&cc, k_alpha, c_alpha, k_phi, 0, 0, 40, 600, 1);
    supervisor_configure(&sc, 300, 1000, 10, 4000);
    angles_configure(&ac, 1, 0, 1);
    struct cart x = {phi0_deg * PI / 180.0, 0, 0, 0};
    /* power-up at the current position; the index (upright) is at -phi0 */
    int16_t raw_t = 0;
    tilt_init(&tl, raw_t);
    tilt_index(&tl, &ac, (int16_t)-counts(x.phi, TILT_CPR), 0);
    struct ctl_input in = {tilt_phi(&tl, &ac, raw_t), 0};
    control_reset(&cs, &in);
    supervisor_boot(&sv, SUP_READY, 0, 0);
    struct sup_input si = {0, 0, 1, 0, 0, 0, 0, 5000, 1, 0, SUP_CMD_ARM};
    struct run_result r = {0, 0, 0, 0, 0, 0, -1, 0};
    int16_t pending = 0;
    uint8_t gmode = GIMBAL_BRAKE;
    double phi_zero = x.phi;   /* raw tilt count 0 is the start position */
    for (int t = 0; t < ticks; t++) {
        /* 1. output decided last tick; 2. plant runs through the tick */
        plant(&x, KD * pending, gmode != GIMBAL_DRIVE);
        /* 3. sample */
        raw_t = counts(x.phi - phi_zero, TILT_CPR);
        in.phi = tilt_phi(&tl, &ac, raw_t);
        in.alpha = gimbal_alpha(&ac, counts(x.alpha, GIMBAL_CPR), 0);
        control_tick(&cc, &cs, &in, &co);
        si.phi = in.phi;
        si.alpha = in.alpha;
        supervisor_step(&sv, &sc, &si, &so);
        si.cmd = SUP_CMD_NONE;
        gmode = so.gimbal;
        pending = so.gimbal == GIMBAL_DRIVE ? co.duty : 0;
        if (co.saturated)
            r.sat_ticks++;
        if (fabs(x.phi) > r.max_phi) r.max_phi = fabs(x.phi);
        if (fabs(x.alpha) > r.max_alpha) r.max_alpha = fabs(x.alpha);
        if (so.state == SUP_FALLEN && r.fallen_at < 0)
            r.fallen_at = t;
    }
    r.state = so.state;
    r.fault = so.fault;
    r.final_phi = x.phi * 180.0 / PI;
    r.final_alpha = x.alpha * 180.0 / PI;
    r.max_phi *= 180.0 / PI;
    r.max_alpha *= 180.0 / PI;
    return r;
}

/* Balance, then a watchdog reset: OUTAGE ms without control (the AVR in
 * reset: the bridge inputs float - free or braked gimbal, per the board's
 * pull resistors), counts lost;
 * recovery_decide() from the record, restore, carry on.  The index (the
 * upright) re-references the tilt when the cart passes it. */
static void test_reset_recovery(double kick, int outage_ms, int braked_outage, uint8_t auto_rearm,
                                uint8_t expect_state)
{
    struct ctl_config cc;
    struct ctl_state cs;
    struct ctl_output co;
    struct sup_config sc;
    struct supervisor sv;
    struct sup_output so;
    struct angle_config ac;
    struct tilt tl;
    control_configure(&cc, -322, 503, 2383, 0, 0, 40, 600, 1);
    supervisor_configure(&sc, 300, 1000, 10, 4000);
    angles_configure(&ac, 1, 0, 1);
    struct cart x = {1.0 * PI / 180.0, 0, 0, 0};
    double phi_zero = x.phi, alpha_zero = 0;   /* true angles at raw count 0 */
    tilt_init(&tl, 0);
    tilt_index(&tl, &ac, (int16_t)-counts(x.phi, TILT_CPR), 0);
    int16_t gzero = 0;
    struct ctl_input in = {tilt_phi(&tl, &ac, 0), 0};
    control_reset(&cs, &in);
    supervisor_boot(&sv, SUP_READY, 0, 0);
    struct sup_input si = {0, 0, 1, 0, 0, 0, 0, 5000, 1, 0, SUP_CMD_ARM};
    struct recovery_record rec = {0};
    int16_t pending = 0;
    uint8_t gmode = GIMBAL_BRAKE;
    double prev_phi = x.phi;
    int up_after = 1;
    struct recovery_out ro = {0, 0, 0, 0, 0};
    for (int t = 0; t < 9000; t++) {
        if (t == 3000) {
            /* the reset: a kick, then the outage with the gimbal free */
            x.phid += kick;
            for (int k = 0; k < outage_ms; k++)
                plant(&x, 0.0, braked_outage);
            /* boot: counters restart at 0 at the current position */
            phi_zero = x.phi;
            alpha_zero = x.alpha;
            struct recovery_in ri = {RC_WDRF, 1, rec.state, rec.fault, rec.rearms, rec.ref_abs, rec.phi,
                                     rec.wheel_rpm, auto_rearm, 300, 4000};
            recovery_decide(&ri, &ro);
            tilt_init(&tl, 0);
            if (ro.restore) {
                tilt_restore(&tl, &ac, 0, rec.phi);
                gzero = gimbal_zero_for(&ac, 0, rec.alpha);
            } else {
                gzero = 0;
            }
            in.phi = tilt_phi(&tl, &ac, 0);
            in.alpha = gimbal_alpha(&ac, 0, gzero);
            control_reset(&cs, &in);
            supervisor_boot(&sv, ro.state, ro.fault, ro.rearms);
            gmode = supervisor_gimbal_mode(ro.state);
            pending = 0;
            prev_phi = x.phi;
            continue;
        }
        plant(&x, KD * pending, gmode != GIMBAL_DRIVE);
        int16_t raw_t = counts(x.phi - phi_zero, TILT_CPR);
        /* the index: the true upright crossed during this tick */
        if ((prev_phi < 0) != (x.phi < 0))
            tilt_index(&tl, &ac, counts(0.0 - phi_zero, TILT_CPR), 0);
        prev_phi = x.phi;
        in.phi = tilt_phi(&tl, &ac, raw_t);
        in.alpha = gimbal_alpha(&ac, counts(x.alpha - alpha_zero, GIMBAL_CPR), gzero);
        control_tick(&cc, &cs, &in, &co);
        si.phi = in.phi;
        si.alpha = in.alpha;
        si.index_seen = tl.ref_state == TILT_REF_INDEX;
        supervisor_step(&sv, &sc, &si, &so);
        si.cmd = SUP_CMD_NONE;
        gmode = so.gimbal;
        pending = so.gimbal == GIMBAL_DRIVE ? co.duty : 0;
        /* the glue's .noinit record, every tick */
        rec.state = so.state;
        rec.fault = so.fault;
        rec.rearms = sv.rearms;
        rec.ref_abs = tl.ref_state == TILT_REF_INDEX;
        rec.phi = in.phi;
        rec.alpha = in.alpha;
        rec.wheel_rpm = 5000;
        if (t > 3000 && so.state != SUP_BALANCING)
            up_after = 0;
    }
    if (expect_state == SUP_BALANCING) {
        CHECK(ro.rule == 4 && up_after && so.state == SUP_BALANCING && fabs(x.phi) < 0.5 * PI / 180 &&
                  tl.ref_state == TILT_REF_INDEX,
              "watchdog reset mid-balance (kick %.2f rad/s, %d ms outage, gimbal %s): re-armed (R4), balancing 6 s "
              "later (phi %.3f deg), index re-referenced, the estimate was off by %d counts",
              kick, outage_ms, braked_outage ? "braked" : "free", x.phi * 180 / PI, tl.last_slip);
        CHECK_EQ_INT(sv.rearms, 0, "re-arm count cleared after 2 s of balancing");
    } else {
        CHECK(ro.rule == 5 && so.state == expect_state && (so.fault & SUP_F_RESET) && gmode == GIMBAL_BRAKE,
              "AUTO_REARM = %u: FAULT with SUP_F_RESET, gimbal braked (final phi %.1f deg: on the stop)", auto_rearm,
              x.phi * 180 / PI);
    }
}

int main(void)
{
    /* the table's defaults */
    struct run_result r = run(-322, 503, 2383, 2.0, 8000);
    CHECK(r.state == SUP_BALANCING && fabs(r.final_phi) < 0.1 && fabs(r.final_alpha) < 2.0,
          "defaults, 2 deg initial tilt: still balancing after 8 s, phi %.3f deg, alpha %.2f deg (max phi %.2f, max alpha %.1f)",
          r.final_phi, r.final_alpha, r.max_phi, r.max_alpha);
    CHECK(r.max_phi < 4.0, "the tilt never exceeds 4 deg on the way (%.2f)", r.max_phi);
    r = run(-322, 503, 2383, -5.0, 8000);
    CHECK(r.state == SUP_BALANCING && fabs(r.final_phi) < 0.1,
          "defaults, -5 deg initial tilt: recovered to %.3f deg (%d saturated ticks)", r.final_phi, r.sat_ticks);
    /* K_phi below the stable window (docs/model.md: about 0.51 N m/rad): a growing
     * oscillation (poles +0.41 +- 4.4j in the continuous model) that the
     * supervisor ends, by the fall or by the gimbal limit */
    r = run(-322, 503, 400, 2.0, 15000);
    CHECK((r.state == SUP_FALLEN && r.fault == SUP_F_FALLEN) ||
          (r.state == SUP_FAULT && r.fault == SUP_F_GIMBAL_LIMIT),
          "K_phi = 0.34 N m/rad (below the window): stopped by the supervisor (state %u, fault 0x%x, max phi %.1f, max alpha %.1f deg)",
          r.state, r.fault, r.max_phi, r.max_alpha);
    CHECK(r.max_phi > 5.0 || r.max_alpha > 40.0, "and it did grow (max phi %.1f deg, max alpha %.1f deg)", r.max_phi,
          r.max_alpha);
    /* the wrong sign of the main gain: falls fast */
    r = run(-322, 503, -2383, 1.0, 4000);
    CHECK(r.state == SUP_FALLEN && r.fallen_at > 0 && r.fallen_at < 1500,
          "K_phi reversed (a wiring error): FALLEN after %d ms", r.fallen_at);
    test_reset_recovery(0.0, 125, 0, 1, SUP_BALANCING);
    test_reset_recovery(0.15, 125, 0, 1, SUP_BALANCING);
    test_reset_recovery(0.15, 125, 1, 1, SUP_BALANCING);
    test_reset_recovery(0.15, 125, 0, 0, SUP_FAULT);
    return check_done();
}
