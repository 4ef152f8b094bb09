/*
 * test_supervisor.c - every transition of the supervisor state machine
 * (firmware/logic/supervisor.c) and the reset-recovery rules (recovery.c).
 * Each case starts from a state set with supervisor_boot(), applies one tick
 * of input, and checks the new state, the latched reasons, the command
 * result and the motor modes.
 */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "logic/quadrature.h"
#include "logic/recovery.h"
#include "logic/supervisor.h"

static const char *const state_name[] = {"INIT", "SPINUP", "READY", "BALANCING", "FALLEN", "FAULT"};

static struct sup_config cfg;

/* A healthy tick: upright, index seen, flywheel at set speed, no flags. */
static struct sup_input healthy(void)
{
    struct sup_input in;
    memset(&in, 0, sizeof in);
    in.phi = 0;
    in.alpha = 0;
    in.index_seen = 1;
    in.wheel_rpm = 5000;
    in.wheel_valid = 1;
    in.cmd = SUP_CMD_NONE;
    return in;
}

struct tcase {
    const char *what;
    uint8_t from;
    uint16_t fault_before;
    void (*setup)(struct sup_input *);
    uint8_t cmd;
    uint8_t to;
    uint16_t fault_after;
    uint8_t result;
};

static void none(struct sup_input *in) { (void)in; }
static void no_index(struct sup_input *in) { in->index_seen = 0; }
static void wheel_slow(struct sup_input *in) { in->wheel_rpm = 3999; }
static void wheel_at_arm(struct sup_input *in) { in->wheel_rpm = 4000; }
static void wheel_at_slow(struct sup_input *in) { in->wheel_rpm = 4000 - SUP_WHEEL_HYST_RPM; }
static void wheel_below_slow(struct sup_input *in) { in->wheel_rpm = 4000 - SUP_WHEEL_HYST_RPM - 1; }
static void wheel_invalid(struct sup_input *in) { in->wheel_valid = 0; in->wheel_rpm = 0; }
static void wheel_invalid_fast(struct sup_input *in) { in->wheel_valid = 0; in->wheel_rpm = 5000; }
static void tilt_at_limit(struct sup_input *in) { in->phi = 300; }
static void tilt_neg_limit(struct sup_input *in) { in->phi = -300; }
static void tilt_below(struct sup_input *in) { in->phi = 299; }
static void tilt_min(struct sup_input *in) { in->phi = INT16_MIN; }
static void gimbal_over(struct sup_input *in) { in->alpha = 1001; }
static void gimbal_neg_over(struct sup_input *in) { in->alpha = -1001; }
static void gimbal_at(struct sup_input *in) { in->alpha = -1000; }
static void gimbal_min(struct sup_input *in) { in->alpha = INT16_MIN; }
static void th_gimbal(struct sup_input *in) { in->thermal = SUP_TH_GIMBAL; }
static void th_wheel(struct sup_input *in) { in->thermal = SUP_TH_WHEEL; }
static void enc_tilt(struct sup_input *in) { in->tilt_errors = 11; }
static void enc_tilt_at(struct sup_input *in) { in->tilt_errors = 10; }
static void enc_gimbal(struct sup_input *in) { in->gimbal_errors = 11; }
static void deadline(struct sup_input *in) { in->deadline_missed = 1; }
static void stalled(struct sup_input *in) { in->wheel_stalled = 1; }
static void fall_and_slow(struct sup_input *in) { in->phi = 400; in->wheel_rpm = 100; }

#define F_ALL_STANDING 0
static const struct tcase cases[] = {
    /* INIT */
    {"INIT SPIN", SUP_INIT, 0, none, SUP_CMD_SPIN, SUP_SPINUP, 0, SUP_R_OK},
    {"INIT SPIN with the flywheel still fast goes on to READY", SUP_INIT, 0, none, SUP_CMD_SPIN, SUP_READY, 0, SUP_R_OK},
    {"INIT SPIN on a cart tilted to phi_limit refused, flywheel left off", SUP_INIT, 0, tilt_at_limit, SUP_CMD_SPIN, SUP_INIT, 0, SUP_R_TILT},
    {"INIT SPIN at -phi_limit refused", SUP_INIT, 0, tilt_neg_limit, SUP_CMD_SPIN, SUP_INIT, 0, SUP_R_TILT},
    {"INIT SPIN at INT16_MIN tilt refused", SUP_INIT, 0, tilt_min, SUP_CMD_SPIN, SUP_INIT, 0, SUP_R_TILT},
    {"INIT SPIN just inside phi_limit spins up", SUP_INIT, 0, tilt_below, SUP_CMD_SPIN, SUP_SPINUP, 0, SUP_R_OK},
    {"INIT ARM refused: flywheel not running", SUP_INIT, 0, none, SUP_CMD_ARM, SUP_INIT, 0, SUP_R_WHEEL_SLOW},
    {"INIT DISARM refused", SUP_INIT, 0, none, SUP_CMD_DISARM, SUP_INIT, 0, SUP_R_BAD_STATE},
    {"INIT STOP is a no-op", SUP_INIT, 0, none, SUP_CMD_STOP, SUP_INIT, 0, SUP_R_OK},
    {"INIT CLEAR is a no-op", SUP_INIT, 0, none, SUP_CMD_CLEAR, SUP_INIT, 0, SUP_R_OK},
    {"INIT unknown command", SUP_INIT, 0, none, 99, SUP_INIT, 0, SUP_R_BAD_CMD},
    {"INIT no command", SUP_INIT, 0, none, SUP_CMD_NONE, SUP_INIT, 0, SUP_R_NONE},
    {"INIT thermal gimbal", SUP_INIT, 0, th_gimbal, SUP_CMD_NONE, SUP_FAULT, SUP_F_THERMAL_GIMBAL, SUP_R_NONE},
    {"INIT thermal wheel pre-empts SPIN", SUP_INIT, 0, th_wheel, SUP_CMD_SPIN, SUP_FAULT, SUP_F_THERMAL_WHEEL, SUP_R_FAULT_ACTIVE},
    {"INIT tilt encoder errors > max", SUP_INIT, 0, enc_tilt, SUP_CMD_NONE, SUP_FAULT, SUP_F_ENC_TILT, SUP_R_NONE},
    {"INIT tilt encoder errors == max is no fault", SUP_INIT, 0, enc_tilt_at, SUP_CMD_NONE, SUP_INIT, 0, SUP_R_NONE},
    {"INIT gimbal encoder errors > max", SUP_INIT, 0, enc_gimbal, SUP_CMD_NONE, SUP_FAULT, SUP_F_ENC_GIMBAL, SUP_R_NONE},
    {"INIT deadline miss", SUP_INIT, 0, deadline, SUP_CMD_NONE, SUP_FAULT, SUP_F_DEADLINE, SUP_R_NONE},
    {"INIT flywheel stall", SUP_INIT, 0, stalled, SUP_CMD_NONE, SUP_FAULT, SUP_F_WHEEL_STALL, SUP_R_NONE},
    {"INIT gimbal beyond limit is no fault (not driven)", SUP_INIT, 0, gimbal_over, SUP_CMD_NONE, SUP_INIT, 0, SUP_R_NONE},
    /* SPINUP */
    {"SPINUP reaches wheel_arm", SUP_SPINUP, 0, wheel_at_arm, SUP_CMD_NONE, SUP_READY, 0, SUP_R_NONE},
    {"SPINUP below wheel_arm stays", SUP_SPINUP, 0, wheel_slow, SUP_CMD_NONE, SUP_SPINUP, 0, SUP_R_NONE},
    {"SPINUP speed not yet valid stays", SUP_SPINUP, 0, wheel_invalid_fast, SUP_CMD_NONE, SUP_SPINUP, 0, SUP_R_NONE},
    {"SPINUP STOP", SUP_SPINUP, 0, wheel_slow, SUP_CMD_STOP, SUP_INIT, 0, SUP_R_OK},
    {"SPINUP ARM refused", SUP_SPINUP, 0, wheel_slow, SUP_CMD_ARM, SUP_SPINUP, 0, SUP_R_WHEEL_SLOW},
    {"SPINUP SPIN no-op", SUP_SPINUP, 0, wheel_slow, SUP_CMD_SPIN, SUP_SPINUP, 0, SUP_R_OK},
    {"SPINUP DISARM refused", SUP_SPINUP, 0, wheel_slow, SUP_CMD_DISARM, SUP_SPINUP, 0, SUP_R_BAD_STATE},
    {"SPINUP CLEAR is a no-op (nothing latched)", SUP_SPINUP, 0, wheel_slow, SUP_CMD_CLEAR, SUP_SPINUP, 0, SUP_R_OK},
    {"SPINUP stall", SUP_SPINUP, 0, stalled, SUP_CMD_NONE, SUP_FAULT, SUP_F_WHEEL_STALL, SUP_R_NONE},
    {"SPINUP thermal", SUP_SPINUP, 0, th_wheel, SUP_CMD_NONE, SUP_FAULT, SUP_F_THERMAL_WHEEL, SUP_R_NONE},
    /* READY */
    {"READY ARM", SUP_READY, 0, none, SUP_CMD_ARM, SUP_BALANCING, 0, SUP_R_OK},
    {"READY ARM without index", SUP_READY, 0, no_index, SUP_CMD_ARM, SUP_READY, 0, SUP_R_NO_INDEX},
    {"READY ARM at |phi| = limit", SUP_READY, 0, tilt_at_limit, SUP_CMD_ARM, SUP_READY, 0, SUP_R_TILT},
    {"READY ARM at phi = INT16_MIN", SUP_READY, 0, tilt_min, SUP_CMD_ARM, SUP_READY, 0, SUP_R_TILT},
    {"READY ARM at phi = limit - 1", SUP_READY, 0, tilt_below, SUP_CMD_ARM, SUP_BALANCING, 0, SUP_R_OK},
    {"READY ARM with gimbal beyond limit", SUP_READY, 0, gimbal_neg_over, SUP_CMD_ARM, SUP_READY, 0, SUP_R_GIMBAL},
    {"READY ARM with gimbal at the limit", SUP_READY, 0, gimbal_at, SUP_CMD_ARM, SUP_BALANCING, 0, SUP_R_OK},
    {"READY flywheel below arm drops to SPINUP", SUP_READY, 0, wheel_slow, SUP_CMD_NONE, SUP_SPINUP, 0, SUP_R_NONE},
    {"READY ARM with slow flywheel refused, to SPINUP", SUP_READY, 0, wheel_slow, SUP_CMD_ARM, SUP_SPINUP, 0, SUP_R_WHEEL_SLOW},
    {"READY speed invalid drops to SPINUP", SUP_READY, 0, wheel_invalid, SUP_CMD_NONE, SUP_SPINUP, 0, SUP_R_NONE},
    {"READY STOP", SUP_READY, 0, none, SUP_CMD_STOP, SUP_INIT, 0, SUP_R_OK},
    {"READY SPIN no-op", SUP_READY, 0, none, SUP_CMD_SPIN, SUP_READY, 0, SUP_R_OK},
    {"READY DISARM no-op", SUP_READY, 0, none, SUP_CMD_DISARM, SUP_READY, 0, SUP_R_OK},
    {"READY CLEAR is a no-op (nothing latched)", SUP_READY, 0, none, SUP_CMD_CLEAR, SUP_READY, 0, SUP_R_OK},
    {"READY deadline", SUP_READY, 0, deadline, SUP_CMD_ARM, SUP_FAULT, SUP_F_DEADLINE, SUP_R_FAULT_ACTIVE},
    /* BALANCING */
    {"BALANCING stays", SUP_BALANCING, 0, tilt_below, SUP_CMD_NONE, SUP_BALANCING, 0, SUP_R_NONE},
    {"BALANCING phi = +limit: FALLEN", SUP_BALANCING, 0, tilt_at_limit, SUP_CMD_NONE, SUP_FALLEN, SUP_F_FALLEN, SUP_R_NONE},
    {"BALANCING phi = -limit: FALLEN", SUP_BALANCING, 0, tilt_neg_limit, SUP_CMD_NONE, SUP_FALLEN, SUP_F_FALLEN, SUP_R_NONE},
    {"BALANCING phi = INT16_MIN: FALLEN", SUP_BALANCING, 0, tilt_min, SUP_CMD_NONE, SUP_FALLEN, SUP_F_FALLEN, SUP_R_NONE},
    {"BALANCING fall beats DISARM", SUP_BALANCING, 0, tilt_at_limit, SUP_CMD_DISARM, SUP_FALLEN, SUP_F_FALLEN, SUP_R_BAD_STATE},
    {"BALANCING gimbal beyond limit", SUP_BALANCING, 0, gimbal_over, SUP_CMD_NONE, SUP_FAULT, SUP_F_GIMBAL_LIMIT, SUP_R_NONE},
    {"BALANCING gimbal = INT16_MIN", SUP_BALANCING, 0, gimbal_min, SUP_CMD_NONE, SUP_FAULT, SUP_F_GIMBAL_LIMIT, SUP_R_NONE},
    {"BALANCING gimbal at limit stays", SUP_BALANCING, 0, gimbal_at, SUP_CMD_NONE, SUP_BALANCING, 0, SUP_R_NONE},
    {"BALANCING flywheel below arm - hysteresis", SUP_BALANCING, 0, wheel_below_slow, SUP_CMD_NONE, SUP_FAULT, SUP_F_WHEEL_SLOW, SUP_R_NONE},
    {"BALANCING flywheel just below arm: within the hysteresis", SUP_BALANCING, 0, wheel_slow, SUP_CMD_NONE, SUP_BALANCING, SUP_F_WHEEL_LOW, SUP_R_NONE},
    {"BALANCING flywheel at arm - hysteresis", SUP_BALANCING, 0, wheel_at_slow, SUP_CMD_NONE, SUP_BALANCING, SUP_F_WHEEL_LOW, SUP_R_NONE},
    {"BALANCING flywheel speed not valid (after recovery) stays", SUP_BALANCING, 0, wheel_invalid, SUP_CMD_NONE, SUP_BALANCING, 0, SUP_R_NONE},
    {"BALANCING fault beats fall", SUP_BALANCING, 0, fall_and_slow, SUP_CMD_NONE, SUP_FAULT, SUP_F_WHEEL_SLOW, SUP_R_NONE},
    {"BALANCING thermal gimbal", SUP_BALANCING, 0, th_gimbal, SUP_CMD_NONE, SUP_FAULT, SUP_F_THERMAL_GIMBAL, SUP_R_NONE},
    {"BALANCING encoder", SUP_BALANCING, 0, enc_tilt, SUP_CMD_NONE, SUP_FAULT, SUP_F_ENC_TILT, SUP_R_NONE},
    {"BALANCING deadline", SUP_BALANCING, 0, deadline, SUP_CMD_NONE, SUP_FAULT, SUP_F_DEADLINE, SUP_R_NONE},
    {"BALANCING stall", SUP_BALANCING, 0, stalled, SUP_CMD_NONE, SUP_FAULT, SUP_F_WHEEL_STALL, SUP_R_NONE},
    {"BALANCING DISARM", SUP_BALANCING, 0, none, SUP_CMD_DISARM, SUP_READY, 0, SUP_R_OK},
    {"BALANCING STOP", SUP_BALANCING, 0, none, SUP_CMD_STOP, SUP_INIT, 0, SUP_R_OK},
    {"BALANCING ARM no-op", SUP_BALANCING, 0, none, SUP_CMD_ARM, SUP_BALANCING, 0, SUP_R_OK},
    {"BALANCING SPIN no-op", SUP_BALANCING, 0, none, SUP_CMD_SPIN, SUP_BALANCING, 0, SUP_R_OK},
    {"BALANCING CLEAR is a no-op (nothing latched)", SUP_BALANCING, 0, none, SUP_CMD_CLEAR, SUP_BALANCING, 0, SUP_R_OK},
    /* FALLEN */
    {"FALLEN stays (even upright again)", SUP_FALLEN, SUP_F_FALLEN, none, SUP_CMD_NONE, SUP_FALLEN, SUP_F_FALLEN, SUP_R_NONE},
    {"FALLEN CLEAR", SUP_FALLEN, SUP_F_FALLEN, tilt_at_limit, SUP_CMD_CLEAR, SUP_READY, 0, SUP_R_OK},
    {"FALLEN CLEAR with slow flywheel", SUP_FALLEN, SUP_F_FALLEN, wheel_slow, SUP_CMD_CLEAR, SUP_SPINUP, 0, SUP_R_OK},
    {"FALLEN STOP", SUP_FALLEN, SUP_F_FALLEN, none, SUP_CMD_STOP, SUP_INIT, 0, SUP_R_OK},
    {"FALLEN ARM refused", SUP_FALLEN, SUP_F_FALLEN, none, SUP_CMD_ARM, SUP_FALLEN, SUP_F_FALLEN, SUP_R_BAD_STATE},
    {"FALLEN DISARM refused", SUP_FALLEN, SUP_F_FALLEN, none, SUP_CMD_DISARM, SUP_FALLEN, SUP_F_FALLEN, SUP_R_BAD_STATE},
    {"FALLEN SPIN refused", SUP_FALLEN, SUP_F_FALLEN, none, SUP_CMD_SPIN, SUP_FALLEN, SUP_F_FALLEN, SUP_R_BAD_STATE},
    {"FALLEN fault keeps the fall latched", SUP_FALLEN, SUP_F_FALLEN, th_gimbal, SUP_CMD_NONE, SUP_FAULT, SUP_F_FALLEN | SUP_F_THERMAL_GIMBAL, SUP_R_NONE},
    {"FALLEN gimbal beyond limit is no fault (braked)", SUP_FALLEN, SUP_F_FALLEN, gimbal_over, SUP_CMD_NONE, SUP_FALLEN, SUP_F_FALLEN, SUP_R_NONE},
    {"FALLEN slow flywheel is no fault", SUP_FALLEN, SUP_F_FALLEN, wheel_slow, SUP_CMD_NONE, SUP_FALLEN, SUP_F_FALLEN, SUP_R_NONE},
    /* FAULT */
    {"FAULT stays without CLEAR", SUP_FAULT, SUP_F_DEADLINE, none, SUP_CMD_NONE, SUP_FAULT, SUP_F_DEADLINE, SUP_R_NONE},
    {"FAULT CLEAR, conditions gone", SUP_FAULT, SUP_F_DEADLINE | SUP_F_GIMBAL_LIMIT, none, SUP_CMD_CLEAR, SUP_INIT, 0, SUP_R_OK},
    {"FAULT CLEAR refused while thermal", SUP_FAULT, SUP_F_THERMAL_GIMBAL, th_gimbal, SUP_CMD_CLEAR, SUP_FAULT, SUP_F_THERMAL_GIMBAL, SUP_R_FAULT_ACTIVE},
    {"FAULT CLEAR refused while stalled", SUP_FAULT, SUP_F_WHEEL_STALL, stalled, SUP_CMD_CLEAR, SUP_FAULT, SUP_F_WHEEL_STALL, SUP_R_FAULT_ACTIVE},
    {"FAULT CLEAR refused on a new deadline miss, which is latched", SUP_FAULT, SUP_F_RESET, deadline, SUP_CMD_CLEAR, SUP_FAULT, SUP_F_RESET | SUP_F_DEADLINE, SUP_R_FAULT_ACTIVE},
    {"FAULT new reason is OR-ed in", SUP_FAULT, SUP_F_DEADLINE, th_wheel, SUP_CMD_NONE, SUP_FAULT, SUP_F_DEADLINE | SUP_F_THERMAL_WHEEL, SUP_R_NONE},
    {"FAULT ARM refused", SUP_FAULT, SUP_F_DEADLINE, none, SUP_CMD_ARM, SUP_FAULT, SUP_F_DEADLINE, SUP_R_BAD_STATE},
    {"FAULT SPIN refused", SUP_FAULT, SUP_F_DEADLINE, none, SUP_CMD_SPIN, SUP_FAULT, SUP_F_DEADLINE, SUP_R_BAD_STATE},
    {"FAULT STOP refused", SUP_FAULT, SUP_F_DEADLINE, none, SUP_CMD_STOP, SUP_FAULT, SUP_F_DEADLINE, SUP_R_BAD_STATE},
    {"FAULT DISARM refused", SUP_FAULT, SUP_F_DEADLINE, none, SUP_CMD_DISARM, SUP_FAULT, SUP_F_DEADLINE, SUP_R_BAD_STATE},
    {"FAULT unknown command", SUP_FAULT, SUP_F_DEADLINE, none, 200, SUP_FAULT, SUP_F_DEADLINE, SUP_R_BAD_CMD},
};

static void test_table(void)
{
    struct supervisor s;
    struct sup_output out;
    int seen[SUP_NSTATES][SUP_NSTATES];
    memset(seen, 0, sizeof seen);
    for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const struct tcase *t = &cases[i];
        struct sup_input in = healthy();
        if (t->from == SUP_INIT && t->cmd == SUP_CMD_ARM)
            in.wheel_rpm = 0;
        if (t->from == SUP_INIT && t->cmd == SUP_CMD_SPIN && t->to == SUP_SPINUP)
            in.wheel_rpm = 0;
        t->setup(&in);
        in.cmd = t->cmd;
        supervisor_boot(&s, t->from, t->fault_before, 0);
        supervisor_step(&s, &cfg, &in, &out);
        int ok = out.state == t->to && out.fault == t->fault_after && out.result == t->result &&
                 out.gimbal == supervisor_gimbal_mode(t->to) && out.wheel == supervisor_wheel_mode(t->to);
        CHECK(ok, "%s: %s -> %s", t->what, state_name[t->from], state_name[t->to]);
        if (!ok)
            printf("#   got state %u fault 0x%04x result %u\n", out.state, out.fault, out.result);
        seen[t->from][t->to] = 1;
    }
    /* every edge of the diagram is among the cases */
    static const uint8_t edges[][2] = {
        {SUP_INIT, SUP_SPINUP}, {SUP_INIT, SUP_FAULT}, {SUP_SPINUP, SUP_READY}, {SUP_SPINUP, SUP_INIT},
        {SUP_SPINUP, SUP_FAULT}, {SUP_READY, SUP_BALANCING}, {SUP_READY, SUP_SPINUP}, {SUP_READY, SUP_INIT},
        {SUP_READY, SUP_FAULT}, {SUP_BALANCING, SUP_FALLEN}, {SUP_BALANCING, SUP_FAULT},
        {SUP_BALANCING, SUP_READY}, {SUP_BALANCING, SUP_INIT}, {SUP_FALLEN, SUP_READY},
        {SUP_FALLEN, SUP_SPINUP}, {SUP_FALLEN, SUP_INIT}, {SUP_FALLEN, SUP_FAULT}, {SUP_FAULT, SUP_INIT},
    };
    int missing = 0;
    for (unsigned i = 0; i < sizeof edges / sizeof edges[0]; i++)
        if (!seen[edges[i][0]][edges[i][1]])
            missing++;
    CHECK(missing == 0, "all %u edges of the state diagram are exercised", (unsigned)(sizeof edges / sizeof edges[0]));
}

static void test_motor_modes(void)
{
    static const uint8_t g[] = {GIMBAL_BRAKE, GIMBAL_BRAKE, GIMBAL_BRAKE, GIMBAL_DRIVE, GIMBAL_BRAKE, GIMBAL_BRAKE};
    static const uint8_t w[] = {WHEEL_COAST, WHEEL_RUN, WHEEL_RUN, WHEEL_RUN, WHEEL_RUN, WHEEL_COAST};
    int ok = 1;
    for (uint8_t st = 0; st < SUP_NSTATES; st++)
        if (supervisor_gimbal_mode(st) != g[st] || supervisor_wheel_mode(st) != w[st])
            ok = 0;
    CHECK(ok, "gimbal driven only in BALANCING, braked otherwise; flywheel coasts in INIT and FAULT only");
    CHECK(supervisor_gimbal_mode(77) == GIMBAL_BRAKE && supervisor_wheel_mode(77) == WHEEL_COAST,
          "an out-of-range state brakes the gimbal and coasts the flywheel");
}

/* A whole session through commands only, from power-up. */
static void test_session(void)
{
    struct supervisor s;
    struct sup_output out;
    struct sup_input in = healthy();
    supervisor_init(&s);
    in.wheel_rpm = 0;
    in.wheel_valid = 0;
    in.index_seen = 0;
    in.cmd = SUP_CMD_SPIN;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_SPINUP && out.result == SUP_R_OK && out.wheel == WHEEL_RUN, "power-up, SPIN: SPINUP");
    in.cmd = SUP_CMD_NONE;
    in.wheel_valid = 1;
    for (int rpm = 0; rpm < 4000; rpm += 100) {
        in.wheel_rpm = (int16_t)rpm;
        supervisor_step(&s, &cfg, &in, &out);
    }
    CHECK_EQ_INT(out.state, SUP_SPINUP, "below wheel_arm throughout the ramp");
    in.wheel_rpm = 4100;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK_EQ_INT(out.state, SUP_READY, "READY at wheel_arm");
    in.cmd = SUP_CMD_ARM;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_READY && out.result == SUP_R_NO_INDEX, "ARM before the index: refused, NO_INDEX");
    in.index_seen = 1;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_BALANCING && out.result == SUP_R_OK && out.gimbal == GIMBAL_DRIVE,
          "index seen, ARM: BALANCING, gimbal driven");
    in.cmd = SUP_CMD_NONE;
    in.phi = -305;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_FALLEN && out.fault == SUP_F_FALLEN && out.gimbal == GIMBAL_BRAKE &&
          out.wheel == WHEEL_RUN, "fall: FALLEN latched, gimbal braked, flywheel keeps running");
    in.phi = 0;
    in.cmd = SUP_CMD_CLEAR;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_READY && out.fault == 0, "CLEAR: READY again");
    in.cmd = SUP_CMD_ARM;
    supervisor_step(&s, &cfg, &in, &out);
    in.cmd = SUP_CMD_NONE;
    in.tilt_errors = 4;
    supervisor_step(&s, &cfg, &in, &out);
    in.tilt_errors = 9;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK_EQ_INT(out.state, SUP_BALANCING, "9 tilt encoder errors (max 10): still balancing");
    in.tilt_errors = 11;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_FAULT && out.fault == SUP_F_ENC_TILT && out.gimbal == GIMBAL_BRAKE &&
          out.wheel == WHEEL_COAST, "11 errors: FAULT, gimbal braked, flywheel coasts");
    in.cmd = SUP_CMD_CLEAR;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK(out.state == SUP_INIT && out.fault == 0, "CLEAR resets the error count: INIT");
    in.cmd = SUP_CMD_NONE;
    in.tilt_errors = 20;   /* 9 more since the clear */
    supervisor_step(&s, &cfg, &in, &out);
    CHECK_EQ_INT(out.state, SUP_INIT, "errors are counted from the CLEAR on (9 new: no fault)");
    in.tilt_errors = 22;
    supervisor_step(&s, &cfg, &in, &out);
    CHECK_EQ_INT(out.state, SUP_FAULT, "11 new since the CLEAR: FAULT");
}

/* The error totals saturate at 65535, and so does their sum (STATUS encoder_errors). */
static void test_error_totals_saturate(void)
{
    struct supervisor s;
    struct sup_output out;
    struct sup_input in = healthy();
    struct sup_config big;
    supervisor_configure(&big, 300, 1000, 254, 4000);
    supervisor_init(&s);
    s.state = SUP_FAULT;                /* the totals go on counting in FAULT */
    s.tilt_err_total = 0xFFF0u;
    for (int i = 1; i <= 3; i++) {
        in.tilt_errors = (uint8_t)(100 * i);
        supervisor_step(&s, &big, &in, &out);
    }
    CHECK_EQ_INT(s.tilt_err_total, 0xFFFF, "tilt error total stops at 65535");
    s.tilt_err_total = 0xFFF0u;
    s.gimbal_err_total = 0x0020u;
    CHECK_EQ_INT(supervisor_encoder_errors(&s), 0xFFFF, "tilt + gimbal totals: 65535, not wrapped to 16");
    s.tilt_err_total = 0x0100u;
    CHECK_EQ_INT(supervisor_encoder_errors(&s), 0x0120, "below the top: the plain sum");
}

static void test_counters_and_rearm(void)
{
    struct supervisor s;
    struct sup_output out;
    struct sup_input in = healthy();
    struct sup_config big;
    supervisor_configure(&big, 300, 1000, 1000, 4000);
    supervisor_init(&s);
    /* the counter is followed exactly past 255 */
    uint16_t c = 0;
    for (int i = 0; i < 99; i++) {
        c = (uint16_t)(c + 10);
        in.gimbal_errors = c;
        supervisor_step(&s, &big, &in, &out);
    }
    CHECK(out.state == SUP_INIT && s.gimbal_err_total == 990, "990 errors in steps of 10 (got %u)",
          s.gimbal_err_total);
    in.gimbal_errors = (uint16_t)(c + 11);
    supervisor_step(&s, &big, &in, &out);
    CHECK(out.state == SUP_FAULT && (out.fault & SUP_F_ENC_GIMBAL), "1001 > 1000: FAULT");

    /* the raw counter wraps (quadrature.h): 65535 errors since start-up are a
     * fault that CLEAR lifts like any other, and the deltas stay exact across
     * the wrap */
    supervisor_init(&s);
    in.gimbal_errors = 0;
    supervisor_step(&s, &big, &in, &out);
    in.gimbal_errors = 0xFFFFu;
    supervisor_step(&s, &big, &in, &out);
    CHECK(out.state == SUP_FAULT && (out.fault & SUP_F_ENC_GIMBAL) && s.gimbal_err_total == 0xFFFFu,
          "65535 gimbal errors: FAULT");
    in.cmd = SUP_CMD_CLEAR;
    supervisor_step(&s, &big, &in, &out);
    in.cmd = SUP_CMD_NONE;
    CHECK(out.state == SUP_INIT && out.result == SUP_R_OK && out.fault == 0,
          "CLEAR lifts it: the counter at 65535 is no fault of its own");
    in.gimbal_errors = 999;                 /* 65535 + 1000, wrapped */
    supervisor_step(&s, &big, &in, &out);
    CHECK(out.state == SUP_INIT && s.gimbal_err_total == 1000, "1000 errors across the wrap, counted exactly (got %u)",
          s.gimbal_err_total);
    in.gimbal_errors = 1000;
    supervisor_step(&s, &big, &in, &out);
    CHECK(out.state == SUP_FAULT && (out.fault & SUP_F_ENC_GIMBAL), "the 1001st since the CLEAR: FAULT");
    /* the total since the CLEAR saturates, the sum reported too */
    supervisor_init(&s);
    struct sup_config lax;
    supervisor_configure(&lax, 300, 1000, 0xFFFFu, 4000);
    in.gimbal_errors = in.tilt_errors = 0;
    supervisor_step(&s, &lax, &in, &out);
    for (int i = 1; i <= 3; i++) {
        in.gimbal_errors = (uint16_t)(40000u * (unsigned)i);
        in.tilt_errors = (uint16_t)(in.tilt_errors + 30000u);
        supervisor_step(&s, &lax, &in, &out);
    }
    CHECK(s.gimbal_err_total == 0xFFFFu && s.tilt_err_total == 0xFFFFu && supervisor_encoder_errors(&s) == 0xFFFFu,
          "totals of 120000 and 90000 errors saturate at 65535 (got %u, %u)", s.gimbal_err_total, s.tilt_err_total);

    /* the real quadrature counter through its wrap: a tilt fault cleared after
     * 70000 illegal transitions since start-up, counted again afterwards */
    {
        struct quad q;
        quad_init(&q, 0);
        supervisor_init(&s);
        in = healthy();
        in.tilt_errors = q.errors;
        supervisor_step(&s, &big, &in, &out);
        for (long i = 0; i < 70000; i++) {
            quad_update(&q, (i & 1) ? 0 : 3);
            if (i % 500 == 499) {
                in.tilt_errors = q.errors;
                in.cmd = SUP_CMD_CLEAR;          /* clear as often as it faults */
                supervisor_step(&s, &big, &in, &out);
                in.cmd = SUP_CMD_NONE;
            }
        }
        supervisor_step(&s, &big, &in, &out);
        CHECK(out.state == SUP_INIT && out.fault == 0, "70000 tilt errors since start-up in steps of 500: no fault");
        for (int i = 0; i < 1001; i++)
            quad_update(&q, (i & 1) ? 0 : 3);
        in.tilt_errors = q.errors;
        supervisor_step(&s, &big, &in, &out);
        CHECK(out.state == SUP_FAULT && (out.fault & SUP_F_ENC_TILT), "then 1001 at once: FAULT");
        in.cmd = SUP_CMD_CLEAR;
        supervisor_step(&s, &big, &in, &out);
        in.cmd = SUP_CMD_NONE;
        CHECK(out.state == SUP_INIT, "and CLEAR lifts it");
    }

    /* the re-arm count is cleared after SUP_STABLE_TICKS of balancing */
    supervisor_boot(&s, SUP_BALANCING, 0, 1);
    in = healthy();
    for (unsigned i = 0; i + 1 < SUP_STABLE_TICKS; i++)
        supervisor_step(&s, &cfg, &in, &out);
    CHECK_EQ_INT(s.rearms, 1, "re-arm count kept for the first 1999 ticks");
    supervisor_step(&s, &cfg, &in, &out);
    CHECK_EQ_INT(s.rearms, 0, "cleared at 2000 ticks of balancing");
    supervisor_boot(&s, 42, 0, 0);
    CHECK_EQ_INT(s.state, SUP_FAULT, "booting into an out-of-range state gives FAULT");
    supervisor_configure(&big, 0, -5, 1, 60000);
    CHECK(big.phi_limit == 1 && big.alpha_limit == 1 && big.wheel_arm == INT16_MAX,
          "configure keeps limits positive and wheel_arm in int16");
}

/* The reset policy: each rule, and the conditions of R4 one by one. */
static struct recovery_in rec_ok(void)
{
    struct recovery_in r;
    memset(&r, 0, sizeof r);
    r.mcucsr = RC_WDRF;
    r.valid = 1;
    r.last_state = SUP_BALANCING;
    r.rearms = 0;
    r.ref_abs = 1;
    r.phi = 40;
    r.wheel_rpm = 5000;
    r.auto_rearm = 1;
    r.phi_limit = 300;
    r.wheel_arm = 4000;
    return r;
}

static void expect_rec(const struct recovery_in *r, uint8_t state, uint16_t fault, uint8_t rearms,
                       uint8_t restore, uint8_t rule, const char *what)
{
    struct recovery_out o;
    recovery_decide(r, &o);
    int ok = o.state == state && o.fault == fault && o.rearms == rearms && o.restore == restore &&
             o.rule == rule;
    CHECK(ok, "reset policy: %s -> %s (rule R%u)", what, state < SUP_NSTATES ? state_name[state] : "?", rule);
    if (!ok)
        printf("#   got state %u fault 0x%x rearms %u restore %u rule %u\n", o.state, o.fault, o.rearms,
               o.restore, o.rule);
}

static void test_recovery(void)
{
    struct recovery_in r = rec_ok();
    expect_rec(&r, SUP_BALANCING, 0, 1, 1, 4, "watchdog reset while balancing, all conditions met");
    r.mcucsr = RC_BORF;
    expect_rec(&r, SUP_BALANCING, 0, 1, 1, 4, "brown-out while balancing");
    r.mcucsr = RC_BORF | RC_PORF;
    expect_rec(&r, SUP_INIT, 0, 0, 0, 1, "power-on flag set");
    r = rec_ok();
    r.valid = 0;
    expect_rec(&r, SUP_INIT, 0, 0, 0, 1, "record invalid");
    r = rec_ok();
    r.mcucsr = RC_EXTRF;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "reset button while balancing");
    r.mcucsr = RC_WDRF | RC_JTRF;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "JTAG reset with watchdog");
    r.mcucsr = 0;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "no cause (jump to 0) while balancing");
    r = rec_ok();
    r.auto_rearm = 0;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "AUTO_REARM = 0");
    r = rec_ok();
    r.rearms = 1;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 1, 0, 5, "second reset before recovering (rearms 1 of 1)");
    r.auto_rearm = 3;
    r.rearms = 2;
    expect_rec(&r, SUP_BALANCING, 0, 3, 1, 4, "third of three allowed re-arms");
    r = rec_ok();
    r.ref_abs = 0;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "tilt reference not absolute");
    r = rec_ok();
    r.wheel_rpm = 3999;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "flywheel below wheel_arm");
    r = rec_ok();
    r.phi = -300;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "already at the tilt limit");
    r.phi = INT16_MIN;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 5, "phi INT16_MIN");
    r.phi = -299;
    expect_rec(&r, SUP_BALANCING, 0, 1, 1, 4, "phi just inside the limit");
    r = rec_ok();
    r.last_state = SUP_FAULT;
    r.last_fault = SUP_F_THERMAL_GIMBAL;
    r.rearms = 1;
    expect_rec(&r, SUP_FAULT, SUP_F_THERMAL_GIMBAL | SUP_F_RESET, 1, 0, 2, "reset in FAULT keeps the reasons");
    r.last_state = SUP_FALLEN;
    r.last_fault = SUP_F_FALLEN;
    expect_rec(&r, SUP_FAULT, SUP_F_FALLEN | SUP_F_RESET, 1, 0, 2, "reset in FALLEN");
    static const uint8_t idle[] = {SUP_INIT, SUP_SPINUP, SUP_READY};
    for (int i = 0; i < 3; i++) {
        r = rec_ok();
        r.last_state = idle[i];
        expect_rec(&r, SUP_INIT, 0, 0, 0, 3, state_name[idle[i]]);
    }
    r = rec_ok();
    r.last_state = 9;
    expect_rec(&r, SUP_FAULT, SUP_F_RESET, 0, 0, 6, "corrupt last state");
}

int main(void)
{
    supervisor_configure(&cfg, 300, 1000, 10, 4000);
    test_table();
    test_motor_modes();
    test_session();
    test_error_totals_saturate();
    test_counters_and_rearm();
    test_recovery();
    return check_done();
}
