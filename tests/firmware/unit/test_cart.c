/*
 * The composed tick (logic/cart.c): parameters -> configuration, the path
 * INIT -> SPINUP -> READY -> BALANCING driven by commands and sensors, what
 * the motors are told in each state, the index re-referencing the tilt, a
 * fall, and the reset policy applied through cart_recover().
 */
#include "check.h"
#include "config.h"
#include "logic/cart.h"

static struct params p;
static struct cart_config cfg;
static struct cart cart;
static struct cart_in in;
static struct cart_out out;

static void tick(uint8_t cmd)
{
    in.cmd = cmd;
    cart_tick(&cart, &cfg, &in);
    out = cart.last;
    in.cmd = SUP_CMD_NONE;
}

static void ticks(int n)
{
    for (int i = 0; i < n; i++)
        tick(SUP_CMD_NONE);
}

static void boot(void)
{
    params_defaults(&p);
    cart_configure(&cfg, &p);
    in = (struct cart_in){0};
    cart_init(&cart, &cfg, &in);
}

/* Bring the wheel to ~5400 rpm with 100 counts/rev: 9 tach edges per 1 ms tick. */
static void spin_to_ready(void)
{
    tick(SUP_CMD_SPIN);
    CHECK_EQ_INT(out.state, SUP_SPINUP, "SPIN from INIT starts the flywheel");
    CHECK_EQ_INT(out.wheel_mode, WHEEL_RUN, "flywheel driven in SPINUP");
    in.wheel_edges = 9;
    int n = 0;
    while (out.state == SUP_SPINUP && n < 2000) {
        tick(SUP_CMD_NONE);
        n++;
    }
    CHECK_EQ_INT(out.state, SUP_READY, "READY once the wheel is above wheel_arm (after %d ticks)", n);
    CHECK(out.wheel_rpm > p.WHEEL_ARM, "measured %d rpm", out.wheel_rpm);
}

int main(void)
{
    boot();
    CHECK_EQ_INT(cfg.sup.phi_limit, p.PHI_LIMIT, "supervisor limit from the parameters");
    CHECK_EQ_INT(cfg.ctl.g.k_phi, p.K_PHI, "law gain from the parameters");
    CHECK_EQ_INT(cfg.ctl.duty_max, p.DUTY_MAX, "duty limit from the parameters");
    CHECK_EQ_INT(cfg.wheel_cpr, p.WHEEL_CPR, "wheel counts per revolution");

    ticks(5);
    CHECK_EQ_INT(out.state, SUP_INIT, "powers up in INIT");
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_BRAKE, "gimbal braked in INIT");
    CHECK_EQ_INT(out.gimbal_duty, 0, "no gimbal duty in INIT");
    CHECK_EQ_INT(out.wheel_mode, WHEEL_COAST, "flywheel coasts in INIT");
    CHECK_EQ_INT(out.tilt_ref, TILT_REF_NONE, "no absolute tilt before the index");

    /* THERMAL FLAG: one low sample, or a run shorter than THERMAL_DEBOUNCE_TICKS,
     * is noise; that many in a row is a hot bridge. */
    in.thermal = SUP_TH_GIMBAL;
    tick(SUP_CMD_NONE);
    in.thermal = 0;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.state, SUP_INIT, "one low THERMAL sample: no fault");
    in.thermal = SUP_TH_WHEEL;
    ticks(THERMAL_DEBOUNCE_TICKS - 1);
    in.thermal = 0;
    tick(SUP_CMD_NONE);
    in.thermal = SUP_TH_WHEEL;
    ticks(THERMAL_DEBOUNCE_TICKS - 1);
    in.thermal = 0;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.state, SUP_INIT, "two runs of %u low samples, broken by one high: no fault",
                 THERMAL_DEBOUNCE_TICKS - 1);
    in.thermal = SUP_TH_GIMBAL;
    ticks(THERMAL_DEBOUNCE_TICKS - 1);
    CHECK_EQ_INT(out.state, SUP_INIT, "%u low: not yet", THERMAL_DEBOUNCE_TICKS - 1);
    tick(SUP_CMD_NONE);
    CHECK(out.state == SUP_FAULT && out.fault == SUP_F_THERMAL_GIMBAL, "%u in a row: FAULT, gimbal thermal (0x%x)",
          THERMAL_DEBOUNCE_TICKS, out.fault);
    in.thermal = 0;
    ticks(2);
    tick(SUP_CMD_CLEAR);
    CHECK_EQ_INT(out.state, SUP_INIT, "cleared once the flag is high again");

    spin_to_ready();
    tick(SUP_CMD_ARM);
    CHECK_EQ_INT(out.state, SUP_READY, "ARM refused without the index");
    CHECK_EQ_INT(out.result, SUP_R_NO_INDEX, "and says why");

    /* The cart is lifted upright: the tilt encoder passes the index. */
    in.tilt_raw = 40;
    in.tilt_at_index = 40;
    in.index_count = 1;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.tilt_ref, TILT_REF_INDEX, "index seen: absolute tilt");
    CHECK_EQ_INT(out.phi, p.TILT_TRIM, "phi is zero (plus trim) at the index");
    in.tilt_raw = 45;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.phi, 5 * p.TILT_SIGN + p.TILT_TRIM, "phi counts from the index");

    /* The default compensation is the disturbance observer alone (160 Hz, its estimate
     * limited to 155.75 duty; no dither, no Coulomb or viscous part). */
    CHECK(p.OBS_HZ == 160 && p.OBS_MAX > 0 && p.DITHER == 0 && p.FF_COULOMB == 0 && p.FF_VISCOUS == 0,
          "the default compensation is the observer");
    /* The dither's sequence, checked with the dither set explicitly (the observer off, so
     * that u - law is the dither alone): 155.75 duty, 10 ticks per half period. */
    p.DITHER = 2492;
    p.DITHER_TICKS = 10;
    p.OBS_HZ = 0;
    cart_configure(&cfg, &p);
    ticks(50);
    tick(SUP_CMD_ARM);
    CHECK_EQ_INT(out.state, SUP_BALANCING, "ARM from READY with the index: balancing");
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_DRIVE, "gimbal driven while balancing");
    /* The dither rides on the law from the first driven tick, with s = +1 there: u - law
     * is +dither on ticks 0..9, -dither on 10..19. */
    int dfail = 0;
    for (int k = 0; k < 25; k++) {
        if (k)
            tick(SUP_CMD_NONE);
        int16_t law = control_law(&cfg.ctl, out.phi, out.alpha, out.phi_rate, out.alpha_rate, 0);
        int d = out.u - law, want = (k / p.DITHER_TICKS) % 2 == 0 ? 1 : -1;
        int lo = want * p.DITHER / 16, hi = want * (p.DITHER + 15) / 16;
        if (!(d >= (lo < hi ? lo : hi) && d <= (lo < hi ? hi : lo)))
            dfail++;
    }
    CHECK(dfail == 0, "u = law + dither s(k), s = +1 on the first balancing tick, %d ticks per half",
          p.DITHER_TICKS);
    ticks(25);
    /* Positive phi, K_phi > 0: the law pushes positive (times the motor sign). */
    int16_t law = control_law(&cfg.ctl, out.phi, out.alpha, out.phi_rate, out.alpha_rate, 0);
    CHECK(law > 0 && out.gimbal_duty == out.u * p.GMOTOR_SIGN, "law %d, u = %d, duty = %d for phi = %d", law,
          out.u, out.gimbal_duty, out.phi);
    CHECK(out.u <= p.DUTY_MAX, "saturated to duty_max");

    /* The index counter wraps after 256 passes: a pass still re-references the tilt. */
    for (int k = 2; k <= 256; k++) {
        in.index_count = (uint8_t)k;
        tick(SUP_CMD_NONE);
    }
    CHECK_EQ_INT(in.index_count, 0, "index counter wrapped");
    in.tilt_at_index = 43;          /* the index now latches 3 counts further on: lost counts, */
    in.tilt_errors++;               /* which come with an illegal transition */
    in.index_count = 1;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.phi, 2 * p.TILT_SIGN + p.TILT_TRIM, "re-referenced after the counter wrapped");
    in.tilt_at_index = 40;
    in.tilt_errors++;
    in.index_count = 2;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.phi, 5 * p.TILT_SIGN + p.TILT_TRIM, "and back");

    /* It falls over: past phi_limit. */
    in.tilt_raw = (int16_t)(40 + p.PHI_LIMIT + 5);
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.state, SUP_FALLEN, "past phi_limit: FALLEN");
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_BRAKE, "gimbal braked once fallen");
    CHECK_EQ_INT(out.gimbal_duty, 0, "and no duty");
    CHECK(out.fault & SUP_F_FALLEN, "fall latched: 0x%x", out.fault);

    /* A watchdog reset while balancing, with a fresh record: the policy re-arms. */
    boot();
    spin_to_ready();
    in.tilt_raw = 10;
    in.tilt_at_index = 10;
    in.index_count = 1;
    ticks(10);
    tick(SUP_CMD_ARM);
    CHECK_EQ_INT(out.state, SUP_BALANCING, "balancing before the reset");
    struct recovery_record rec;
    cart_record(&cart, &rec);
    CHECK_EQ_INT(rec.state, SUP_BALANCING, "record keeps the state");
    CHECK_EQ_INT(rec.ref_abs, 1, "and that the tilt was referenced");
    boot();
    uint8_t rule = cart_recover(&cart, &cfg, &in, RC_WDRF, &rec);
    CHECK_EQ_INT(cart.last.state, SUP_BALANCING, "watchdog reset mid-balance: balancing again (rule %u)", rule);
    CHECK_EQ_INT(cart.last.gimbal_mode, GIMBAL_DRIVE, "gimbal driven at once");
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.tilt_ref, TILT_REF_RESTORED, "tilt estimated from the record until the next index");
    CHECK_EQ_INT(out.phi, rec.phi, "phi restored from the record");

    /* The same with a power-on reset: INIT, nothing restored. */
    boot();
    cart_recover(&cart, &cfg, &in, RC_PORF, &rec);
    CHECK_EQ_INT(cart.last.state, SUP_INIT, "power-on reset: INIT");
    CHECK_EQ_INT(cart.last.gimbal_mode, GIMBAL_BRAKE, "gimbal braked");
    /* No record at all. */
    boot();
    cart_recover(&cart, &cfg, &in, RC_WDRF, 0);
    CHECK_EQ_INT(cart.last.state, SUP_INIT, "no valid record: INIT");
    return check_done();
}
