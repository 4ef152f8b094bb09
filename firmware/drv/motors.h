/*
 * motors.h - the two LMD18201 H-bridges (gimbal on OC1A, flywheel on OC1B),
 * sign-magnitude drive.
 *
 * Timer1 runs fast PWM mode 14: TOP = ICR1 = 799, 16 MHz / 800 = 20 kHz.
 * The bridge's PWM input carries the magnitude, DIRECTION the sign, and
 * BRAKE selects the off states (LMD18201 truth table):
 *     PWM  BRAKE   bridge
 *      H    L      drive in DIRECTION
 *      L    L      both upper switches on: motor shorted (braking recirculation)
 *      H    H      motor shorted (brake)
 *      L    H      all switches off (coast)
 * So a duty d gives d/800 of the period driving and the rest recirculating.
 *
 * Duty units: 0..MOTOR_DUTY_MAX (799 = 100 %, param_table's "duty").  A
 * non-zero duty d sets OCR1x = d: the output is high for counts 0..d, i.e.
 * (d+1)/800 of each period, and d = 799 = TOP is constantly high.  Duty 0
 * disconnects OC1x and holds the pin low (no 1-count spike).
 *
 * Timing: motor_*_drive/brake/coast only record the command (already as
 * register bits); tick.c calls motors_commit() at one fixed point of every
 * tick, before it re-enables interrupts, which writes OCR1A/B, COM bits and
 * the DIR/BRAKE pins together.  In mode 14 the OCR1x registers
 * are double-buffered and copied at BOTTOM, so a new duty takes effect at
 * the start of the next 50 us PWM period, never mid-pulse; the COM/DIR/BRAKE
 * changes are immediate (only on zero crossings, brake and coast).
 *
 * Bridge timing (LMD18200 family: 1 us between a DIRECTION/BRAKE change and
 * a PWM change): motors_commit() writes DIR/BRAKE of the channels the timer
 * drives next, then (>= 1 us later) the PWM levels and COM bits, then
 * (>= 1 us later) all DIR/BRAKE; a channel the timer keeps driving never
 * changes DIR/BRAKE, because a reversal is committed as one tick with the
 * PWM disconnected (low) in the old direction first.  So no edge of the
 * timer's PWM meets a DIR/BRAKE change either.  Cost: 1 ms of zero drive
 * at each change of sign.
 */
#ifndef GYROCART_MOTORS_H
#define GYROCART_MOTORS_H

#include <stdint.h>

#define MOTOR_PWM_TOP   799
#define MOTOR_DUTY_MAX  799

void motors_init(void);          /* both coasting (PWM low, BRAKE high) and committed */

/* duty in -MOTOR_DUTY_MAX..MOTOR_DUTY_MAX (clamped); sign -> DIRECTION pin high for > 0. */
uint8_t gimbal_drive(int16_t duty);   /* 1: held disconnected for a reversal (see above) */
void gimbal_brake(void);         /* PWM high, BRAKE high: shorted */
void gimbal_coast(void);         /* PWM low, BRAKE high: all off */
void flywheel_drive(int16_t duty);
void flywheel_brake(void);
void flywheel_coast(void);

/* Write the recorded commands to the hardware: called by the tick with
 * interrupts still off, so it runs at a fixed offset from the tick's entry,
 * the same number of cycles for any command (HIL: test_hil_outputs). */
void motors_commit(void);

#endif
