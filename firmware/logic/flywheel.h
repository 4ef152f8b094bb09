/*
 * flywheel.h - flywheel speed measurement, spin-up ramp, speed loop, stall
 * detection.  Pure C99; flywheel_tick() runs every control tick and does no
 * division (conversion factors come from flywheel_configure()).
 *
 * Speed: encoder counts summed over a sliding window of FW_WINDOW ticks
 * (FW_NRING blocks of FW_PERIOD ticks), converted to rpm with a Q16 factor,
 * updated once per block; the block's work is spread over five ticks so no
 * tick carries more than one heavy step.
 * With wheel_cpr = 100 one count in the window is 9.4 rpm.
 * Drive: when told to run, a set point starts at the measured speed and
 * ramps at wheel_ramp rpm/s to wheel_rpm (FW_RAMP), then holds it (FW_LOOP);
 * the loop takes over a wheel that is still spinning without a bump: its
 * integral starts at wheel_duty * rpm / wheel_rpm (the drive's duty grows
 * with the back-EMF, and wheel_duty is the cap that just holds wheel_rpm),
 * because a duty below the back-EMF's would brake the wheel through the
 * bridge - a coasting wheel taken over at duty 0 loses ~50 rpm in 40 ms, and
 * the supervisor, READY at once above wheel_arm, faults WHEEL_SLOW if armed;
 * a PI loop (wheel_kp, wheel_ki) follows the set point with duty in
 * 0..wheel_duty (the flywheel is driven one way only, never braked: its
 * energy would go into the bridge).  Anti-windup: the integral is clamped
 * to the same range.
 * Stall: running and the measured speed below wheel_stall for wheel_stall_t
 * ms (a jammed wheel, a dead motor or encoder, or a reversed encoder sign,
 * which reads as negative speed): `stalled` is set and the duty drops to 0
 * until the wheel is told to stop.  A healthy spin-up must pass wheel_stall
 * within wheel_stall_t: wheel_ramp * wheel_stall_t / 1000 > wheel_stall.
 */
#ifndef GYROCART_FLYWHEEL_H
#define GYROCART_FLYWHEEL_H

#include <stdint.h>

#include "logic/mul16.h"   /* TICK_INLINE */

#define FW_PERIOD  16   /* ticks per speed update and PI step */
#define FW_NRING   4    /* blocks in the window */
#define FW_WINDOW  (FW_PERIOD * FW_NRING)   /* 64 ticks */
#define FW_KI_MAX  7999u /* wheel_ki limit (Q8): keeps the per-period gain in int16 */

enum fw_mode { FW_OFF = 0, FW_RAMP = 1, FW_LOOP = 2 };

struct fw_config {
    uint32_t k_rpm;       /* rpm per window count, Q16 */
    int32_t cmax;         /* |window counts| beyond which rpm saturates */
    int16_t target_rpm;   /* wheel_rpm */
    uint16_t ramp_q8;     /* set-point step per period, rpm Q8 */
    int16_t kp;           /* duty/rpm Q8 */
    int16_t ki_p;         /* duty per rpm per period, Q16 */
    int16_t duty_max;     /* wheel_duty, 0..799 */
    int32_t ff_q16;       /* take-over duty per rpm, Q16: wheel_duty / wheel_rpm */
    int8_t enc_sign;      /* wheel_sign */
    int8_t motor_sign;    /* wmotor_sign */
    int16_t stall_rpm;
    uint16_t stall_periods;
};

struct flywheel {
    int16_t last;         /* count at the previous tick */
    int16_t acc;          /* counts in the current block */
    int16_t ring[FW_NRING];
    uint8_t ri;           /* next ring slot */
    uint8_t filled;       /* blocks in the ring so far */
    uint8_t phase;        /* tick within the block */
    uint8_t valid;        /* the window is full: rpm is a measurement */
    int32_t window;       /* counts in the window (sum of the ring) */
    int16_t rpm;          /* measured speed (sign applied), saturating at +-32767 */
    uint8_t mode;         /* enum fw_mode */
    uint8_t stalled;
    uint16_t stall_cnt;   /* periods below stall_rpm */
    int32_t sp_q8;        /* set point, rpm Q8 */
    int32_t integ;        /* integral term, duty Q16 */
    int16_t err;          /* last speed error, rpm (clamped to +-10000) */
    int16_t u;            /* duty 0..duty_max, before the motor sign */
};

void flywheel_configure(struct fw_config *c, uint16_t wheel_cpr, int16_t wheel_sign,
                        uint16_t wheel_rpm, uint16_t wheel_ramp, uint16_t wheel_kp,
                        uint16_t wheel_ki, uint16_t wheel_duty, int16_t wmotor_sign,
                        uint16_t wheel_stall, uint16_t wheel_stall_ms);

/* Power-up: stopped, no measurement yet. */
void flywheel_init(struct flywheel *w, int16_t count_now);

/* Reset recovery: take `rpm` and `duty` (from the record: last measured
 * speed and last duty before the motor sign) as the measurement and the
 * loop's integral, filling the window consistently, and keep running from
 * there.  Uses a division: call it at start-up, not in the tick. */
void flywheel_resume(struct flywheel *w, const struct fw_config *c, uint16_t wheel_cpr,
                     int16_t count_now, int16_t rpm, int16_t duty);

/* One tick: new encoder count, run (1) or coast (0).  Returns the signed
 * duty for the flywheel PWM (motor sign applied); 0 when coasting. */
int16_t flywheel_tick(struct flywheel *w, const struct fw_config *c, int16_t count_now,
                      uint8_t run);

/* The steps of a tick that are not every tick's, out of line (flywheel.c):
 * the hand-over to the drive, one of the block's steps, the stop. */
void flywheel_take_over(struct flywheel *w, const struct fw_config *c);
void flywheel_block_step(struct flywheel *w, const struct fw_config *c, uint8_t run);
void flywheel_stop(struct flywheel *w);

/* flywheel_tick() inline, for the control tick (one implementation: the
 * function calls this; the call and its register saves cost the tick more
 * than the work of most ticks). */
TICK_INLINE int16_t flywheel_tick_step(struct flywheel *w, const struct fw_config *c, int16_t count_now,
                                       uint8_t run)
{
    int16_t d = (int16_t)(uint16_t)((uint16_t)count_now - (uint16_t)w->last);
    w->last = count_now;
    /* |d| per tick is far below 2048 at any real speed, so a block of 16 fits */
    w->acc = (int16_t)(c->enc_sign < 0 ? w->acc - d : w->acc + d);
    if (run && w->mode == FW_OFF)
        flywheel_take_over(w, c);
    uint8_t ph = w->phase;
    if (ph < 5u)
        flywheel_block_step(w, c, run);   /* phase 0 closes the block: acc was added first */
    w->phase = (uint8_t)((ph + 1u) & (FW_PERIOD - 1u));
    if (!run && w->mode != FW_OFF)
        flywheel_stop(w);
    return c->motor_sign < 0 ? (int16_t)-w->u : w->u;
}

/* 1 after a tick whose block phase was 5 mod 8: a tick with no block step
 * (the steps run at phases 0..4, flywheel_tick), one in 8.  The glue
 * refreshes its reset record on these ticks, so that the record (about 470
 * cycles: assembled, copied, its CRC) never adds to a block step in the same tick. */
static inline uint8_t flywheel_idle_tick(const struct flywheel *w)
{
    return (w->phase & 7u) == 6u;   /* phase is already the next tick's */
}

#endif
