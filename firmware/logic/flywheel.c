#include "logic/flywheel.h"

#include "config.h"
#include "logic/mul16.h"
#include "logic/saturate.h"

#if FW_NRING != 4 || (FW_PERIOD & (FW_PERIOD - 1)) || FW_PERIOD < 8
#error "flywheel_tick assumes 4 blocks of a power-of-two period >= 8 ticks"
#endif

void flywheel_configure(struct fw_config *c, uint16_t wheel_cpr, int16_t wheel_sign,
                        uint16_t wheel_rpm, uint16_t wheel_ramp, uint16_t wheel_kp,
                        uint16_t wheel_ki, uint16_t wheel_duty, int16_t wmotor_sign,
                        uint16_t wheel_stall, uint16_t wheel_stall_ms)
{
    uint32_t cpr = wheel_cpr ? wheel_cpr : 1u;
    /* rpm = counts * 60 * CONTROL_HZ / (cpr * FW_WINDOW); 60000 * 2^16 < 2^32 */
    c->k_rpm = (60UL * CONTROL_HZ * 65536UL + cpr * FW_WINDOW / 2u) / (cpr * FW_WINDOW);
    if (c->k_rpm == 0)
        c->k_rpm = 1;
    c->cmax = (int32_t)(0x7FFFFFFFUL / c->k_rpm);
    c->target_rpm = (int16_t)(wheel_rpm > 32767u ? 32767u : wheel_rpm);
    uint32_t r = ((uint32_t)wheel_ramp * 256u * FW_PERIOD + CONTROL_HZ / 2u) / CONTROL_HZ;
    c->ramp_q8 = (uint16_t)(r > 65535u ? 65535u : (r ? r : 1u));
    c->kp = (int16_t)(wheel_kp > 32767u ? 32767u : wheel_kp);
    /* ki_p must fit int16 for the 16x16 multiply: wheel_ki <= 7999 */
    uint32_t ki = wheel_ki > FW_KI_MAX ? FW_KI_MAX : wheel_ki;
    c->ki_p = (int16_t)((ki * 256u * FW_PERIOD + CONTROL_HZ / 2u) / CONTROL_HZ);
    c->duty_max = (int16_t)(wheel_duty > 799u ? 799u : wheel_duty);
    /* duty_max * 2^16 / target <= 799 * 2^16: fits; min(rpm, target) * ff <= that too */
    c->ff_q16 = c->target_rpm > 0 ? (int32_t)(((uint32_t)c->duty_max << 16) / (uint32_t)c->target_rpm) : 0;
    c->enc_sign = (int8_t)(wheel_sign < 0 ? -1 : 1);
    c->motor_sign = (int8_t)(wmotor_sign < 0 ? -1 : 1);
    c->stall_rpm = (int16_t)(wheel_stall > 32767u ? 32767u : wheel_stall);
    uint32_t sp = ((uint32_t)wheel_stall_ms * CONTROL_HZ / 1000u) / FW_PERIOD;
    c->stall_periods = (uint16_t)(sp > 65535u ? 65535u : (sp ? sp : 1u));
}

void flywheel_stop(struct flywheel *w)
{
    w->mode = FW_OFF;
    w->stalled = 0;
    w->stall_cnt = 0;
    w->integ = 0;
    w->err = 0;
    w->u = 0;
}

void flywheel_init(struct flywheel *w, int16_t count_now)
{
    w->last = count_now;
    w->acc = 0;
    for (int i = 0; i < FW_NRING; i++)
        w->ring[i] = 0;
    w->ri = 0;
    w->filled = 0;
    w->phase = 1;   /* the first block closes after FW_PERIOD ticks */
    w->valid = 0;
    w->window = 0;
    w->rpm = 0;
    w->sp_q8 = 0;
    flywheel_stop(w);
}

void flywheel_resume(struct flywheel *w, const struct fw_config *c, uint16_t wheel_cpr,
                     int16_t count_now, int16_t rpm, int16_t duty)
{
    flywheel_init(w, count_now);
    /* counts per block at this speed, in the encoder's own sign */
    int32_t per = ((int32_t)rpm * (int32_t)(wheel_cpr ? wheel_cpr : 1u) * FW_PERIOD) /
                  (60 * (int32_t)CONTROL_HZ);
    if (per > 32767) per = 32767;
    if (per < -32767) per = -32767;
    for (int i = 0; i < FW_NRING; i++)
        w->ring[i] = (int16_t)per;
    w->filled = FW_NRING;
    w->valid = 1;
    w->window = per * FW_NRING;
    w->rpm = rpm;
    w->mode = FW_RAMP;
    w->sp_q8 = (int32_t)(rpm > 0 ? rpm : 0) * 256;
    if (duty < 0) duty = 0;
    if (duty > c->duty_max) duty = c->duty_max;
    w->u = duty;
    w->integ = (int32_t)duty * 65536;
}

/* The steps below stay out of line: inlined, their register needs would
 * make every tick save and restore a dozen registers. */
#define SLOW_STEP static __attribute__((noinline)) void

/* Phase 1: the window sum to rpm (one 32-bit multiply). */
SLOW_STEP measure(struct flywheel *w, const struct fw_config *c)
{
    int32_t n = w->window;
    if (n > c->cmax)
        w->rpm = 32767;
    else if (n < -c->cmax)
        w->rpm = -32767;
    else
        w->rpm = (int16_t)((n * (int32_t)c->k_rpm) >> 16);
}

/* The tick the wheel is told to run: the set point starts at the measured
 * speed and the drive at the duty that speed needs (flywheel.h), at once -
 * not only at the block's output phase, up to 16 ticks of braking later. */
__attribute__((noinline)) void flywheel_take_over(struct flywheel *w, const struct fw_config *c)
{
    w->mode = FW_RAMP;
    int16_t r = w->valid && w->rpm > 0 ? w->rpm : 0;
    w->sp_q8 = (int32_t)r * 256;
    if (r > c->target_rpm)
        r = c->target_rpm;
    w->integ = (int32_t)r * c->ff_q16;
    w->u = (int16_t)(w->integ >> 16);
}

/* Phase 2: the set point ramps toward the target, either way; stall check. */
SLOW_STEP ramp_and_stall(struct flywheel *w, const struct fw_config *c)
{
    int32_t target = (int32_t)c->target_rpm * 256;
    if (w->sp_q8 < target) {
        w->sp_q8 += c->ramp_q8;
        if (w->sp_q8 > target)
            w->sp_q8 = target;
    } else if (w->sp_q8 > target) {
        w->sp_q8 -= c->ramp_q8;
        if (w->sp_q8 < target)
            w->sp_q8 = target;
    }
    w->mode = w->sp_q8 == target ? FW_LOOP : FW_RAMP;

    /* too slow for too long while driven */
    if (!w->valid || w->rpm < c->stall_rpm) {
        SAT_INC16(w->stall_cnt);
        if (w->stall_cnt >= c->stall_periods)
            w->stalled = 1;
    } else {
        w->stall_cnt = 0;
    }
}

/* Phases 3 and 4: PI with 16x16 products (|err| <= 10000, kp and ki_p <=
 * 32767), split so that each tick carries one multiply. */
SLOW_STEP pi_integrate(struct flywheel *w, const struct fw_config *c)
{
    int32_t e = (w->sp_q8 >> 8) - w->rpm;
    w->err = (int16_t)(e > 10000 ? 10000 : e < -10000 ? -10000 : e);
    int32_t imax = (int32_t)c->duty_max * 65536;
    w->integ += mul_ss16(c->ki_p, w->err);        /* |step| < 2^29 */
    if (w->integ > imax) w->integ = imax;
    if (w->integ < 0) w->integ = 0;
}

SLOW_STEP pi_output(struct flywheel *w, const struct fw_config *c)
{
    int32_t u = (mul_ss16(c->kp, w->err) >> 8) + (w->integ >> 16);
    if (u > c->duty_max) u = c->duty_max;
    if (u < 0 || w->stalled) u = 0;
    w->u = (int16_t)u;
}

__attribute__((noinline)) void flywheel_block_step(struct flywheel *w, const struct fw_config *c, uint8_t run)
{
    switch (w->phase) {
    case 0:
        w->ring[w->ri] = w->acc;
        w->acc = 0;
        w->ri = (uint8_t)((w->ri + 1u) & (FW_NRING - 1u));
        if (w->filled < FW_NRING)
            w->filled++;
        w->window = (int32_t)w->ring[0] + w->ring[1] + w->ring[2] + w->ring[3];
        break;
    case 1:
        if (w->filled == FW_NRING) {
            measure(w, c);
            w->valid = 1;
        }
        break;
    case 2:
        if (run)
            ramp_and_stall(w, c);
        break;
    case 3:
        if (run)
            pi_integrate(w, c);
        break;
    default:
        if (run)
            pi_output(w, c);
        break;
    }
}

int16_t flywheel_tick(struct flywheel *w, const struct fw_config *c, int16_t count_now,
                      uint8_t run)
{
    return flywheel_tick_step(w, c, count_now, run);
}
