#include "flywheel.h"

#include "config.h"

#if FW_NRING & (FW_NRING - 1)
#error "FW_NRING must be a power of two"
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
    uint32_t ki = wheel_ki > 32767u ? 32767u : wheel_ki;
    c->ki_p = (int32_t)((ki * 256u * FW_PERIOD + CONTROL_HZ / 2u) / CONTROL_HZ);
    c->duty_max = (int16_t)(wheel_duty > 799u ? 799u : wheel_duty);
    c->enc_sign = (int8_t)(wheel_sign < 0 ? -1 : 1);
    c->motor_sign = (int8_t)(wmotor_sign < 0 ? -1 : 1);
    c->stall_rpm = (int16_t)(wheel_stall > 32767u ? 32767u : wheel_stall);
    uint32_t sp = ((uint32_t)wheel_stall_ms * CONTROL_HZ / 1000u) / FW_PERIOD;
    c->stall_periods = (uint16_t)(sp > 65535u ? 65535u : (sp ? sp : 1u));
}

static void stop(struct flywheel *w)
{
    w->mode = FW_OFF;
    w->stalled = 0;
    w->stall_cnt = 0;
    w->integ = 0;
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
    w->phase = 0;
    w->valid = 0;
    w->rpm = 0;
    w->sp_q8 = 0;
    stop(w);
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
    w->rpm = rpm;
    w->mode = FW_RAMP;
    w->sp_q8 = (int32_t)(rpm > 0 ? rpm : 0) * 256;
    if (duty < 0) duty = 0;
    if (duty > c->duty_max) duty = c->duty_max;
    w->u = duty;
    w->integ = (int32_t)duty * 65536;
}

static int16_t window_rpm(const struct flywheel *w, const struct fw_config *c)
{
    int32_t n = 0;
    for (int i = 0; i < FW_NRING; i++)
        n += w->ring[i];
    if (n > c->cmax)
        return 32767;
    if (n < -c->cmax)
        return -32767;
    return (int16_t)((n * (int32_t)c->k_rpm) >> 16);
}

static void speed_loop(struct flywheel *w, const struct fw_config *c)
{
    /* the set point ramps toward the target, either way */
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

    /* PI; |err| <= 10000 keeps kp*err < 2^29 and ki_p*err < 2^31 */
    int32_t err = (w->sp_q8 >> 8) - w->rpm;
    if (err > 10000) err = 10000;
    if (err < -10000) err = -10000;
    int32_t imax = (int32_t)c->duty_max * 65536;
    w->integ += c->ki_p * err;
    if (w->integ > imax) w->integ = imax;
    if (w->integ < 0) w->integ = 0;
    int32_t u = (((int32_t)c->kp * err) >> 8) + (w->integ >> 16);
    if (u > c->duty_max) u = c->duty_max;
    if (u < 0) u = 0;
    w->u = (int16_t)u;

    /* stall: too slow for too long while driven */
    if (!w->valid || w->rpm < c->stall_rpm) {
        if (w->stall_cnt < 0xFFFFu)
            w->stall_cnt++;
        if (w->stall_cnt >= c->stall_periods)
            w->stalled = 1;
    } else {
        w->stall_cnt = 0;
    }
    if (w->stalled)
        w->u = 0;
}

int16_t flywheel_tick(struct flywheel *w, const struct fw_config *c, int16_t count_now,
                      uint8_t run)
{
    int16_t d = (int16_t)(uint16_t)((uint16_t)count_now - (uint16_t)w->last);
    w->last = count_now;
    /* |d| per tick is far below 2048 at any real speed, so a block of 16 fits */
    w->acc = (int16_t)(w->acc + (c->enc_sign < 0 ? -d : d));

    if (++w->phase >= FW_PERIOD) {
        /* block complete: measure (phase 0) */
        w->phase = 0;
        w->ring[w->ri] = w->acc;
        w->acc = 0;
        w->ri = (uint8_t)((w->ri + 1u) & (FW_NRING - 1u));
        if (w->filled < FW_NRING && ++w->filled == FW_NRING)
            w->valid = 1;
        if (w->valid)
            w->rpm = window_rpm(w, c);
    } else if (w->phase == 1 && run) {
        /* control one tick later, so the two 32-bit steps share no tick */
        if (w->mode == FW_OFF) {
            w->mode = FW_RAMP;
            w->sp_q8 = w->valid && w->rpm > 0 ? (int32_t)w->rpm * 256 : 0;
        }
        speed_loop(w, c);
    }
    if (!run)
        stop(w);
    return c->motor_sign < 0 ? (int16_t)-w->u : w->u;
}
