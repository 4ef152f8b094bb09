/*
 * motortest.h - the bring-up motor test: drive the gimbal motor at a low,
 * bounded duty for a bounded time, only while the cart is not balancing,
 * ending by itself in the firmware (the host is not trusted to stop it).
 * Pure C99, host-tested (tests/firmware/unit/test_motortest.c); docs/protocol.md,
 * MOTOR_TEST (0x23).
 *
 * Why: to confirm the gimbal motor's direction against the gimbal encoder
 * (gmotor_sign) on the bench, `gyrocart bringup` pulses the motor and
 * watches alpha.  The pulse is in the control law's sense (the duty u of
 * control.h, before gmotor_sign), so with the right gmotor_sign a positive
 * pulse moves alpha the way a positive u does while balancing.
 *
 * Rules, checked when it starts and again every tick while it runs:
 *  - allowed in INIT, SPINUP and READY only (not BALANCING: the law owns
 *    the gimbal; not FALLEN or FAULT: something needs a person first);
 *  - |duty| <= MT_DUTY_MAX, 1 <= ticks <= MT_TICKS_MAX (else refused);
 *  - it ends after its ticks, when the state leaves the allowed set (an ARM,
 *    a fault), when |alpha| reaches alpha_limit (the gimbal is near its
 *    stops), or when a new test / stop (duty 0) replaces it.
 * Afterwards the gimbal is in whatever mode the supervisor chose (braked).
 * No division: motortest_tick() runs in the control interrupt.
 */
#ifndef GYROCART_MOTORTEST_H
#define GYROCART_MOTORTEST_H

#include <stdint.h>

#include "logic/cart.h"

#define MT_DUTY_MAX   200u    /* 25 % of TOP: enough to move the gimbal, not to hurt;
                                 * <= GIMBAL_FREE_DUTY_MAX (config.h, motortest.c) */
#define MT_TICKS_MAX  1000u   /* 1 s at CONTROL_HZ = 1000 */

/* Why the last test ended (reported in STATUS-like form by the host's reads). */
enum mt_end {
    MT_END_NONE = 0,      /* running, or never ran */
    MT_END_TIME = 1,      /* its ticks ran out */
    MT_END_STATE = 2,     /* the state left INIT/SPINUP/READY */
    MT_END_ALPHA = 3,     /* |alpha| reached alpha_limit */
    MT_END_STOPPED = 4    /* replaced by a stop or a new test */
};

struct motortest {
    int16_t duty;         /* law sense (before gmotor_sign) */
    uint16_t ticks_left;  /* 0: not running */
    uint8_t end;          /* enum mt_end of the last test */
};

void motortest_init(struct motortest *m);

/* 1 if a test may run in this supervisor state. */
uint8_t motortest_state_ok(uint8_t state);

/* Start (duty != 0) or stop (duty == 0, ticks ignored) a test in `state`.
 * Returns SUP_R_OK, SUP_R_BAD_STATE (balancing, fallen), SUP_R_FAULT_ACTIVE
 * (FAULT) or SUP_R_BAD_CMD (duty or ticks out of bounds); a refused start
 * leaves a running test as it was.  A stop is always accepted. */
uint8_t motortest_start(struct motortest *m, uint8_t state, int16_t duty, uint16_t ticks);

/* Every tick after cart_tick(): while a test runs, override the gimbal in
 * `out` (mode DRIVE, duty * gmotor_sign), or end the test by the rules above. */
void motortest_tick(struct motortest *m, const struct cart_config *cfg, struct cart_out *out);

#endif
