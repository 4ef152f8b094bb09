/*
 * The bring-up motor test (logic/motortest.c) on the composed tick: where it
 * may start and where it is refused, the bounds, that it drives the gimbal
 * at the asked duty with gmotor_sign applied, that it ends by itself after
 * its ticks, when the state leaves INIT/SPINUP/READY (ARM, fault) and when
 * |alpha| reaches alpha_limit, and that a stop ends it at once.
 */
#include "check.h"
#include "config.h"
#include "logic/motortest.h"

static struct params p;
static struct cart_config cfg;
static struct cart cart;
static struct cart_in in;
static struct cart_out out;
static struct motortest mt;

/* One tick as app.c runs it: cart_tick, then the motor test over its output. */
static void tick(uint8_t cmd)
{
    in.cmd = cmd;
    cart_tick(&cart, &cfg, &in);
    motortest_tick(&mt, &cfg, &cart.last);
    out = cart.last;
    in.cmd = SUP_CMD_NONE;
}

static void boot(int16_t gmotor_sign)
{
    params_defaults(&p);
    p.GMOTOR_SIGN = gmotor_sign;
    cart_configure(&cfg, &p);
    in = (struct cart_in){0};
    cart_init(&cart, &cfg, &in);
    motortest_init(&mt);
}

static void test_runs_and_ends(void)
{
    boot(1);
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_BRAKE, "INIT: gimbal braked before the test");
    CHECK_EQ_INT(motortest_start(&mt, out.state, 120, 50), SUP_R_OK, "start in INIT");
    int driven = 0, duty_ok = 1;
    for (int i = 0; i < 80; i++) {
        tick(SUP_CMD_NONE);
        if (out.gimbal_mode == GIMBAL_DRIVE) {
            driven++;
            duty_ok &= out.gimbal_duty == 120;
        }
    }
    CHECK_EQ_INT(driven, 50, "driven for exactly its 50 ticks");
    CHECK(duty_ok, "at the asked duty");
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_BRAKE, "braked again afterwards");
    CHECK_EQ_INT(mt.end, MT_END_TIME, "ended by time");
    CHECK_EQ_INT(out.state, SUP_INIT, "the state is untouched");
}

static void test_motor_sign(void)
{
    boot(-1);
    tick(SUP_CMD_NONE);
    motortest_start(&mt, out.state, 100, 5);
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.gimbal_duty, -100, "gmotor_sign -1 reverses the bridge duty (law sense kept)");
}

static void test_refusals(void)
{
    boot(1);
    CHECK_EQ_INT(motortest_start(&mt, SUP_BALANCING, 50, 10), SUP_R_BAD_STATE, "refused while balancing");
    CHECK_EQ_INT(motortest_start(&mt, SUP_FALLEN, 50, 10), SUP_R_BAD_STATE, "refused when fallen");
    CHECK_EQ_INT(motortest_start(&mt, SUP_FAULT, 50, 10), SUP_R_FAULT_ACTIVE, "refused in FAULT");
    CHECK_EQ_INT(motortest_start(&mt, SUP_SPINUP, 50, 10), SUP_R_OK, "allowed in SPINUP");
    CHECK_EQ_INT(motortest_start(&mt, SUP_READY, 50, 10), SUP_R_OK, "allowed in READY");
    CHECK_EQ_INT(motortest_start(&mt, SUP_INIT, (int16_t)MT_DUTY_MAX + 1, 10), SUP_R_BAD_CMD, "duty above the bound");
    CHECK_EQ_INT(motortest_start(&mt, SUP_INIT, -(int16_t)MT_DUTY_MAX - 1, 10), SUP_R_BAD_CMD, "duty below the bound");
    CHECK_EQ_INT(motortest_start(&mt, SUP_INIT, 10, 0), SUP_R_BAD_CMD, "no ticks");
    CHECK_EQ_INT(motortest_start(&mt, SUP_INIT, 10, MT_TICKS_MAX + 1u), SUP_R_BAD_CMD, "too many ticks");
    CHECK(mt.ticks_left == 10 && mt.duty == 50, "a refused start leaves the running test as it was");
    CHECK_EQ_INT(motortest_start(&mt, SUP_BALANCING, 0, 0), SUP_R_OK, "a stop is accepted in any state");
    CHECK(mt.ticks_left == 0 && mt.end == MT_END_STOPPED, "stopped");
}

static void test_ends_on_state_change(void)
{
    boot(1);
    tick(SUP_CMD_NONE);
    motortest_start(&mt, out.state, 80, 500);
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_DRIVE, "running in INIT");
    in.thermal = SUP_TH_GIMBAL;               /* the bridge overheats: FAULT, once debounced */
    for (unsigned k = 1; k < THERMAL_DEBOUNCE_TICKS; k++)
        tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_DRIVE, "still running while the flag is debounced");
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.state, SUP_FAULT, "thermal flag: FAULT");
    CHECK(out.gimbal_mode != GIMBAL_DRIVE, "the fault ends the test in the same tick");
    CHECK_EQ_INT(mt.end, MT_END_STATE, "ended by the state");
    in.thermal = 0;
    tick(SUP_CMD_NONE);
    CHECK(out.gimbal_mode != GIMBAL_DRIVE, "and it does not come back");
}

static void test_ends_at_alpha_limit(void)
{
    boot(1);
    tick(SUP_CMD_NONE);
    motortest_start(&mt, out.state, 80, 500);
    in.gimbal_raw = (int16_t)(p.ALPHA_LIMIT - 1);
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.gimbal_mode, GIMBAL_DRIVE, "below alpha_limit: still driving");
    in.gimbal_raw = (int16_t)-p.ALPHA_LIMIT;
    tick(SUP_CMD_NONE);
    CHECK(out.gimbal_mode != GIMBAL_DRIVE, "|alpha| at alpha_limit: stopped");
    CHECK_EQ_INT(mt.end, MT_END_ALPHA, "ended by the gimbal angle");

    /* the most negative angle is beyond every limit too (its negation overflows int16) */
    in.gimbal_raw = 0;
    tick(SUP_CMD_NONE);
    motortest_start(&mt, out.state, 80, 500);
    in.gimbal_raw = INT16_MIN;
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.alpha, INT16_MIN, "alpha at INT16_MIN");
    CHECK(out.gimbal_mode != GIMBAL_DRIVE && mt.end == MT_END_ALPHA, "alpha INT16_MIN: stopped");
}

static void test_stop_and_restart(void)
{
    boot(1);
    tick(SUP_CMD_NONE);
    motortest_start(&mt, out.state, 60, 500);
    tick(SUP_CMD_NONE);
    motortest_start(&mt, out.state, 0, 0);
    tick(SUP_CMD_NONE);
    CHECK(out.gimbal_mode != GIMBAL_DRIVE, "a stop ends the test at the next tick");
    motortest_start(&mt, out.state, -60, 3);
    CHECK_EQ_INT(mt.end, MT_END_NONE, "a new test starts afresh");
    tick(SUP_CMD_NONE);
    CHECK_EQ_INT(out.gimbal_duty, -60, "at its own duty");
}

int main(void)
{
    test_runs_and_ends();
    test_motor_sign();
    test_refusals();
    test_ends_on_state_change();
    test_ends_at_alpha_limit();
    test_stop_and_restart();
    return check_done();
}
