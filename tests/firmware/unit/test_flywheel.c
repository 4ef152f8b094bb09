/*
 * test_flywheel.c - flywheel measurement, ramp, speed loop and stall
 * detection (firmware/logic/flywheel.c) on a simulated motor: first-order,
 * speed -> K * duty with time constant TAU, encoder counts from the integral.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "config.h"
#include "logic/flywheel.h"

#define K_RPM_PER_DUTY (9000.0 / 799.0)
#define TAU 1.5

struct motor {
    double rpm;       /* true speed */
    double pos;       /* counts, real */
    int jammed;
    int enc_sign;     /* the wiring: +1 or -1 */
    double load;      /* rpm/s of extra drag */
};

static int16_t motor_step(struct motor *m, int16_t duty, unsigned cpr)
{
    double dt = 1.0 / CONTROL_HZ;
    if (m->jammed) {
        m->rpm = 0;
    } else {
        m->rpm += dt * ((K_RPM_PER_DUTY * duty - m->rpm) / TAU - m->load);
    }
    m->pos += m->enc_sign * m->rpm / 60.0 * cpr * dt;
    return (int16_t)(uint16_t)(uint32_t)(int64_t)floor(m->pos);
}

static struct fw_config cfg;

static void defaults(void)
{
    /* the table's defaults: cpr 100, 5000 rpm, 800 rpm/s, kp 0.25, ki 0.125, duty 700 */
    flywheel_configure(&cfg, 100, 1, 5000, 800, 64, 32, 700, 1, 300, 2000);
}

static void test_configure(void)
{
    defaults();
    CHECK_EQ_INT(cfg.k_rpm, 614400, "cpr 100: 9.375 rpm per window count (Q16 614400)");
    CHECK_EQ_INT(cfg.ramp_q8, 3277, "800 rpm/s = 12.8 rpm per 16-tick period (Q8 3277)");
    CHECK_EQ_INT(cfg.ki_p, 131, "ki 0.125 duty/rpm/s = Q16 131 per period");
    CHECK_EQ_INT(cfg.stall_periods, 125, "2000 ms = 125 periods");
    struct fw_config c2;
    flywheel_configure(&c2, 0, 0, 60000, 0, 60000, 60000, 5000, 0, 60000, 0);
    CHECK(c2.k_rpm > 0 && c2.target_rpm == 32767 && c2.ramp_q8 >= 1 && c2.kp == 32767 &&
          c2.duty_max == 799 && c2.enc_sign == 1 && c2.motor_sign == 1 && c2.stall_periods >= 1,
          "out-of-range parameters are clamped");
}

static void test_measure(void)
{
    static const unsigned cprs[] = {1, 100, 2048, 10000};
    static const double speeds[] = {300, 5000, 9000, -2000};
    defaults();
    for (unsigned i = 0; i < 4; i++) {
        struct fw_config c;
        flywheel_configure(&c, (uint16_t)cprs[i], 1, 5000, 800, 64, 32, 700, 1, 300, 2000);
        for (unsigned j = 0; j < 4; j++) {
            struct flywheel w;
            struct motor m = {speeds[j], 0.3, 1, 1, 0};
            flywheel_init(&w, 0);
            double worst = 0;
            int valid_at = -1;
            for (int t = 0; t < 500; t++) {
                m.jammed = 0;
                /* constant speed: advance the position by hand */
                m.pos += m.rpm / 60.0 * cprs[i] / CONTROL_HZ;
                flywheel_tick(&w, &c, (int16_t)(uint16_t)(uint32_t)(int64_t)floor(m.pos), 0);
                if (w.valid && valid_at < 0)
                    valid_at = t + 1;
                if (w.valid && fabs(w.rpm - m.rpm) > worst)
                    worst = fabs(w.rpm - m.rpm);
            }
            /* one count of quantization in the window, plus the Q16 rounding */
            double res = 60.0 * CONTROL_HZ / (cprs[i] * FW_WINDOW) + 1.0;
            CHECK(valid_at == FW_WINDOW + 1 && worst <= res,
                  "cpr %u at %.0f rpm: valid after %d ticks (window + 1), error %.2f <= %.2f rpm", cprs[i], speeds[j],
                  valid_at, worst, res);
        }
    }
    /* far beyond any real speed: saturates, no overflow */
    struct fw_config c;
    struct flywheel w;
    flywheel_configure(&c, 10000, 1, 5000, 800, 64, 32, 700, 1, 300, 2000);
    flywheel_init(&w, 0);
    int16_t cnt = 0;
    for (int t = 0; t < 200; t++) {
        cnt = (int16_t)(uint16_t)((uint16_t)cnt + 2000u);
        flywheel_tick(&w, &c, cnt, 0);
    }
    CHECK_EQ_INT(w.rpm, 12000, "2000 counts/tick at cpr 10000 (window 128000 counts) reads 12000 rpm");
    flywheel_configure(&c, 100, 1, 5000, 800, 64, 32, 700, 1, 300, 2000);
    flywheel_init(&w, 0);
    for (int t = 0; t < 200; t++) {
        cnt = (int16_t)(uint16_t)((uint16_t)cnt + 60u);
        flywheel_tick(&w, &c, cnt, 0);
    }
    CHECK_EQ_INT(w.rpm, 32767, "60 counts/tick at cpr 100 (36000 rpm) saturates at 32767, no overflow");
    for (int t = 0; t < 200; t++) {
        cnt = (int16_t)(uint16_t)((uint16_t)cnt - 60u);
        flywheel_tick(&w, &c, cnt, 0);
    }
    CHECK_EQ_INT(w.rpm, -32767, "and backwards at -32767");
}

static void test_spinup(void)
{
    defaults();
    struct flywheel w;
    struct motor m = {0, 0, 0, 1, 0};
    flywheel_init(&w, 0);
    int16_t count = 0, duty = 0;
    int bad_duty = 0, loop_at = -1;
    double at2s = 0, at5s = 0, worst_track = 0, overshoot = 0;
    for (int t = 0; t < 20000; t++) {
        count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, 1);
        if (duty < 0 || duty > 700)
            bad_duty++;
        if (t == 2000)
            at2s = m.rpm;
        if (t == 5000)
            at5s = m.rpm;
        if (m.rpm - w.sp_q8 / 256.0 > overshoot)
            overshoot = m.rpm - w.sp_q8 / 256.0;
        if (w.mode == FW_LOOP && loop_at < 0)
            loop_at = t;
        if (t > 500 && t < 6000 && fabs((w.sp_q8 / 256.0) - m.rpm) > worst_track)
            worst_track = fabs((w.sp_q8 / 256.0) - m.rpm);
    }
    CHECK(bad_duty == 0, "duty stays in 0..wheel_duty throughout");
    CHECK(loop_at > 6100 && loop_at < 6400, "set point reaches 5000 rpm after 5000/800 s = 6.25 s (%d ms)", loop_at);
    CHECK(fabs((at5s - at2s) / 3.0 - 800.0) < 80.0, "the wheel accelerates at the ramp rate: %.0f rpm/s from 2 s to 5 s (800)",
          (at5s - at2s) / 3.0);
    CHECK(worst_track < 700, "it lags the set point by < 700 rpm during the ramp (%.0f)", worst_track);
    CHECK(overshoot < 50, "and never runs ahead of it by more than 50 rpm (%.0f)", overshoot);
    CHECK(fabs(m.rpm - 5000) < 20 && abs(w.rpm - 5000) < 20, "speed loop holds 5000 rpm: true %.1f, measured %d", m.rpm,
          w.rpm);
    CHECK(!w.stalled, "no stall on a healthy spin-up");

    /* load: the loop absorbs it, the integral does not wind up past duty_max */
    m.load = 4000;   /* 700 duty then holds only ~1900 rpm */
    for (int t = 0; t < 20000; t++) {
        count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, 1);
    }
    CHECK(duty == 700 && w.integ <= 700L * 65536, "under an impossible load: duty at wheel_duty, integral clamped");
    m.load = 0;
    for (int t = 0; t < 20000; t++) {
        count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, 1);
    }
    CHECK(fabs(m.rpm - 5000) < 20, "load gone: back to 5000 rpm (%.1f), no windup left", m.rpm);

    /* coast: immediate */
    duty = flywheel_tick(&w, &cfg, count, 0);
    CHECK(duty == 0 && w.mode == FW_OFF && w.integ == 0, "run = 0: duty 0 on the same tick, loop reset");
    /* re-run while still spinning: the ramp starts at the measured speed */
    for (int t = 0; t < 100; t++) {
        count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, t >= 50);
    }
    CHECK(w.sp_q8 / 256 > 4500, "re-run at speed: the set point starts at the measured speed (%ld)", (long)(w.sp_q8 / 256));
}

static void test_stall(void)
{
    defaults();
    struct flywheel w;
    struct motor m = {0, 0, 1, 1, 0};
    flywheel_init(&w, 0);
    int16_t duty = 0;
    int stalled_at = -1;
    for (int t = 0; t < 4000; t++) {
        int16_t count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, 1);
        if (w.stalled && stalled_at < 0)
            stalled_at = t;
    }
    CHECK(stalled_at >= 2000 - FW_PERIOD && stalled_at <= 2000 + FW_PERIOD,
          "jammed wheel: stall after wheel_stall_t = 2000 ms (%d)", stalled_at);
    CHECK_EQ_INT(duty, 0, "stalled: duty 0");
    flywheel_tick(&w, &cfg, 0, 0);
    CHECK(!w.stalled, "run = 0 clears the stall");

    /* reversed encoder wiring: the speed reads negative, the loop pushes
     * harder, and the stall detector catches it */
    struct motor r = {0, 0, 0, -1, 0};
    flywheel_init(&w, 0);
    duty = 0;
    stalled_at = -1;
    for (int t = 0; t < 6000; t++) {
        int16_t count = motor_step(&r, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, 1);
        if (w.stalled && stalled_at < 0)
            stalled_at = t;
    }
    CHECK(stalled_at > 0 && stalled_at <= 2100, "reversed encoder sign: caught as a stall (%d ms)", stalled_at);
    /* fixed by the parameter, not a rebuild */
    struct fw_config fixed;
    flywheel_configure(&fixed, 100, -1, 5000, 800, 64, 32, 700, 1, 300, 2000);
    struct motor r2 = {0, 0, 0, -1, 0};
    flywheel_init(&w, 0);
    duty = 0;
    for (int t = 0; t < 12000; t++) {
        int16_t count = motor_step(&r2, duty, 100);
        duty = flywheel_tick(&w, &fixed, count, 1);
    }
    CHECK(!w.stalled && fabs(r2.rpm - 5000) < 30, "wheel_sign = -1 fixes it: %.0f rpm", r2.rpm);

    /* a slow ramp that cannot pass wheel_stall in time is reported too */
    struct fw_config slow;
    flywheel_configure(&slow, 100, 1, 5000, 10, 64, 32, 700, 1, 300, 2000);
    struct motor s = {0, 0, 0, 1, 0};
    flywheel_init(&w, 0);
    duty = 0;
    for (int t = 0; t < 3000; t++) {
        int16_t count = motor_step(&s, duty, 100);
        duty = flywheel_tick(&w, &slow, count, 1);
    }
    CHECK(w.stalled, "ramp 10 rpm/s with wheel_stall 300 rpm in 2 s: stalled (documented constraint)");
}

static void test_signs_and_resume(void)
{
    struct fw_config c;
    flywheel_configure(&c, 100, 1, 5000, 800, 64, 32, 700, -1, 300, 2000);
    struct flywheel w;
    flywheel_init(&w, 0);
    int16_t d = 0;
    for (int t = 0; t < 100; t++)
        d = flywheel_tick(&w, &c, 0, 1);
    CHECK(d < 0 && d == -w.u, "wmotor_sign -1: the PWM gets the negated duty (%d)", d);

    defaults();
    int16_t hold = (int16_t)lround(4800 / K_RPM_PER_DUTY);   /* the duty that held 4800 rpm */
    flywheel_resume(&w, &cfg, 100, 1234, 4800, hold);
    CHECK(w.valid && w.rpm == 4800 && w.mode == FW_RAMP && w.sp_q8 == 4800L * 256 &&
          w.integ == (int32_t)hold * 65536,
          "resume at 4800 rpm: measurement valid at once, ramp from 4800, integral at the recorded duty");
    struct motor m = {4800, 1234.0, 0, 1, 0};
    int16_t duty = hold;
    int minrpm = 32767;
    for (int t = 0; t < 300; t++) {
        int16_t count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &cfg, count, 1);
        if (w.rpm < minrpm)
            minrpm = w.rpm;
    }
    CHECK(minrpm > 4700, "after resume the measurement continues without a dip (min %d rpm)", minrpm);
    /* counter wrap */
    flywheel_init(&w, 32000);
    int16_t cnt = 32000;
    for (int t = 0; t < 200; t++) {
        cnt = (int16_t)(uint16_t)((uint16_t)cnt + 8u);
        flywheel_tick(&w, &cfg, cnt, 0);
    }
    CHECK_EQ_INT(w.rpm, 4800, "8 counts/tick across the int16 wrap reads 4800 rpm");
}

/* Told to run while still coasting fast (a re-arm after a disarm, a wheel
 * spinning at power-up): no dip.  The supervisor goes READY at once when the
 * speed is above wheel_arm and faults WHEEL_SLOW while balancing below it, so
 * a take-over that brakes the wheel (duty 0, or the P term alone, below the
 * back-EMF's) would drop it under wheel_arm just after an ARM. */
static void test_take_over_coasting(void)
{
    struct fw_config c;   /* the firmware's defaults: wheel_duty 799, kp 10, ki 3.125 */
    flywheel_configure(&c, 100, 1, 5000, 800, 2560, 800, 799, 1, 300, 2000);
    CHECK_EQ_INT(c.ff_q16, 799L * 65536 / 5000, "take-over duty per rpm: wheel_duty / wheel_rpm, Q16");
    struct flywheel w;
    flywheel_init(&w, 0);
    struct motor m = {4300, 0, 0, 1, 0};
    int16_t count = 0, duty = 0;
    int t = 0;
    for (; t < 5000 && !(w.valid && w.rpm <= 4060); t++) {   /* coasting down, not driven */
        count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &c, count, 0);
    }
    CHECK(w.valid && w.rpm <= 4060 && w.rpm > 4000, "coasted to just above 4000 rpm (%d)", w.rpm);
    /* the true speed from the first driven tick on (the measurement lags it
     * by half a window; the step before it still had the coasting duty) */
    int start = w.rpm, first = -1;
    double true_start = 0, true_min = 1e9;
    for (int k = 0; k < 500; k++) {
        count = motor_step(&m, duty, 100);
        duty = flywheel_tick(&w, &c, count, 1);
        if (k == 0) {
            first = duty;
            true_start = m.rpm;
        }
        if (m.rpm < true_min)
            true_min = m.rpm;
    }
    CHECK(first == (int16_t)(((int32_t)start * c.ff_q16) >> 16),
          "the first driven tick already has the take-over duty (%d)", first);
    CHECK(true_min >= true_start - 1.0, "no dip after the take-over: min %.0f rpm from %.0f", true_min, true_start);
    CHECK(w.rpm > start + 200, "and it ramps up from there (%d)", w.rpm);
    /* above the target: the take-over duty is the target's, the ramp goes down */
    flywheel_configure(&c, 100, 1, 3000, 800, 2560, 800, 799, 1, 300, 2000);
    w.mode = FW_OFF;
    duty = flywheel_tick(&w, &c, count, 1);
    CHECK(duty >= 798 && duty <= 799, "above wheel_rpm: wheel_duty (Q16 floor: %d)", duty);
}

int main(void)
{
    test_take_over_coasting();
    test_configure();
    test_measure();
    test_spinup();
    test_stall();
    test_signs_and_resume();
    return check_done();
}
