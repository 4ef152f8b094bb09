#include <avr/io.h>
#include <util/atomic.h>

#include "board.h"
#include "motors.h"

enum { M_DRIVE, M_BRAKE, M_COAST };

/* A command as the registers will take it, planned when it is given, so
 * that motors_commit() - at its fixed instant in the tick - only copies,
 * in the same number of cycles whatever the command (no branches). */
struct motor_cmd {
    uint16_t ocr;     /* OCR1x: the magnitude, 0..MOTOR_DUTY_MAX */
    uint8_t com;      /* this channel's TCCR1A COM bits: non-inverting PWM or 0 */
    uint8_t pwm;      /* PWM pin level while OC1x is disconnected: its PORT bit or 0 */
    uint8_t dir;      /* DIRECTION: its PORT bit (high) or 0 */
    uint8_t brake;    /* BRAKE: its PORT bit (high) or 0 */
};

static struct motor_cmd cmd_gimbal, cmd_wheel;

/* Inlined into each wrapper below, so the pin masks are constants. */
static inline __attribute__((always_inline))
void set_cmd(struct motor_cmd *c, uint8_t com_on, uint8_t pwm_bit, uint8_t dir_bit,
             uint8_t brake_bit, uint8_t mode, int16_t duty)
{
    uint16_t mag;
    uint8_t dir = duty > 0 ? dir_bit : 0u;
    if (duty < 0)
        mag = (duty < -MOTOR_DUTY_MAX) ? MOTOR_DUTY_MAX : (uint16_t)(-duty);
    else
        mag = (duty > MOTOR_DUTY_MAX) ? MOTOR_DUTY_MAX : (uint16_t)duty;
    /* LMD18201: BRAKE with PWM high shorts the motor, with PWM low all
     * switches are off; driving: PWM from the timer, or low for duty 0. */
    uint8_t com = 0, pwm = 0, brake = 0;
    if (mode == M_BRAKE) {
        brake = brake_bit;
        pwm = pwm_bit;
    } else if (mode == M_COAST) {
        brake = brake_bit;
    } else if (mag) {
        com = com_on;
    }
    /* The tick may interrupt a main-loop caller: keep the record consistent. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        c->ocr = mag;
        c->com = com;
        c->pwm = pwm;
        c->dir = dir;
        c->brake = brake;
    }
}

#define GIMBAL_BITS (1 << COM1A1), BOARD_MASK(PIN_GIMBAL_PWM), BOARD_MASK(PIN_GIMBAL_DIR), \
                    BOARD_MASK(PIN_GIMBAL_BRAKE)
#define WHEEL_BITS  (1 << COM1B1), BOARD_MASK(PIN_WHEEL_PWM), BOARD_MASK(PIN_WHEEL_DIR), \
                    BOARD_MASK(PIN_WHEEL_BRAKE)

void gimbal_drive(int16_t duty)   { set_cmd(&cmd_gimbal, GIMBAL_BITS, M_DRIVE, duty); }
void gimbal_brake(void)           { set_cmd(&cmd_gimbal, GIMBAL_BITS, M_BRAKE, 0); }
void gimbal_coast(void)           { set_cmd(&cmd_gimbal, GIMBAL_BITS, M_COAST, 0); }
void flywheel_drive(int16_t duty) { set_cmd(&cmd_wheel, WHEEL_BITS, M_DRIVE, duty); }
void flywheel_brake(void)         { set_cmd(&cmd_wheel, WHEEL_BITS, M_BRAKE, 0); }
void flywheel_coast(void)         { set_cmd(&cmd_wheel, WHEEL_BITS, M_COAST, 0); }

/* PIN_PUT(PIN_X, bit): the pin's PORT bit from `bit` (its mask or 0), by a
 * read-modify-write of the whole PORT: the same cycles for either level. */
#define PIN_PUT(p, bit) \
    (BOARD_PORT(p) = (uint8_t)((BOARD_PORT(p) & (uint8_t)~BOARD_MASK(p)) | (bit)))

/* Pins that share a PORT are written in one read-modify-write (the board
 * has both PWM pins on PORTB and DIR/BRAKE on PORTC); the test is on
 * constants, so only one branch is compiled in. */
#define SAME_PORT(a, b) (BOARD_PORT_CHAR(a) == BOARD_PORT_CHAR(b))
#define PWM_MASKS ((uint8_t)(BOARD_MASK(PIN_GIMBAL_PWM) | BOARD_MASK(PIN_WHEEL_PWM)))
#define DIR_BRAKE_MASKS ((uint8_t)(BOARD_MASK(PIN_GIMBAL_DIR) | BOARD_MASK(PIN_GIMBAL_BRAKE) | \
                                   BOARD_MASK(PIN_WHEEL_DIR) | BOARD_MASK(PIN_WHEEL_BRAKE)))

void motors_commit(void)
{
    /* Interrupts are off (motors.h): the 16-bit OCR writes through the
     * shared TEMP byte and the PORT read-modify-writes cannot be split.
     * Pin levels for the disconnected state first, then the COM bits, so a
     * hand-over from timer to PORT never glitches to the wrong level. */
    OCR1A = cmd_gimbal.ocr;
    OCR1B = cmd_wheel.ocr;
    if (SAME_PORT(PIN_GIMBAL_PWM, PIN_WHEEL_PWM)) {
        BOARD_PORT(PIN_GIMBAL_PWM) = (uint8_t)((BOARD_PORT(PIN_GIMBAL_PWM) & (uint8_t)~PWM_MASKS)
                                               | cmd_gimbal.pwm | cmd_wheel.pwm);
    } else {
        PIN_PUT(PIN_GIMBAL_PWM, cmd_gimbal.pwm);
        PIN_PUT(PIN_WHEEL_PWM, cmd_wheel.pwm);
    }
    TCCR1A = (uint8_t)((TCCR1A & (uint8_t)~((1 << COM1A1) | (1 << COM1A0) | (1 << COM1B1) | (1 << COM1B0)))
                       | cmd_gimbal.com | cmd_wheel.com);
    if (SAME_PORT(PIN_GIMBAL_DIR, PIN_GIMBAL_BRAKE) && SAME_PORT(PIN_GIMBAL_DIR, PIN_WHEEL_DIR) &&
        SAME_PORT(PIN_GIMBAL_DIR, PIN_WHEEL_BRAKE)) {
        BOARD_PORT(PIN_GIMBAL_DIR) = (uint8_t)((BOARD_PORT(PIN_GIMBAL_DIR) & (uint8_t)~DIR_BRAKE_MASKS)
                                               | cmd_gimbal.dir | cmd_gimbal.brake
                                               | cmd_wheel.dir | cmd_wheel.brake);
    } else {
        PIN_PUT(PIN_GIMBAL_DIR, cmd_gimbal.dir);
        PIN_PUT(PIN_GIMBAL_BRAKE, cmd_gimbal.brake);
        PIN_PUT(PIN_WHEEL_DIR, cmd_wheel.dir);
        PIN_PUT(PIN_WHEEL_BRAKE, cmd_wheel.brake);
    }
}

void motors_init(void)
{
    /* Outputs low before they become outputs: bridges braked-low from the start. */
    PIN_PUT(PIN_GIMBAL_PWM, 0);
    PIN_PUT(PIN_WHEEL_PWM, 0);
    PIN_PUT(PIN_GIMBAL_DIR, 0);
    PIN_PUT(PIN_GIMBAL_BRAKE, 0);
    PIN_PUT(PIN_WHEEL_DIR, 0);
    PIN_PUT(PIN_WHEEL_BRAKE, 0);
    BOARD_DDR(PIN_GIMBAL_PWM) |= BOARD_MASK(PIN_GIMBAL_PWM);
    BOARD_DDR(PIN_WHEEL_PWM) |= BOARD_MASK(PIN_WHEEL_PWM);
    BOARD_DDR(PIN_GIMBAL_DIR) |= BOARD_MASK(PIN_GIMBAL_DIR);
    BOARD_DDR(PIN_GIMBAL_BRAKE) |= BOARD_MASK(PIN_GIMBAL_BRAKE);
    BOARD_DDR(PIN_WHEEL_DIR) |= BOARD_MASK(PIN_WHEEL_DIR);
    BOARD_DDR(PIN_WHEEL_BRAKE) |= BOARD_MASK(PIN_WHEEL_BRAKE);

    /* Timer1 fast PWM mode 14 (WGM13:10 = 1110), TOP = ICR1, clk/1.  ICR1 is
     * set before the clock starts and the compare values right after (they
     * are double-buffered: they take effect at the first BOTTOM).  The order
     * also suits simavr, which ignores ICR1 writes until TCCR1B or TCNT1 is
     * written and complains about OCR writes before the PWM mode is active. */
    TCCR1B = 0;
    TCCR1A = (1 << WGM11);
    ICR1 = MOTOR_PWM_TOP;
    TCNT1 = 0;
    TCCR1B = (1 << WGM13) | (1 << WGM12) | (1 << CS10);
    OCR1A = 0;
    OCR1B = 0;

    gimbal_drive(0);
    flywheel_drive(0);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { motors_commit(); }
}

#if BOARD_F_CPU_HZ / (MOTOR_PWM_TOP + 1) != BOARD_PWM_HZ
#error "MOTOR_PWM_TOP does not give BOARD_PWM_HZ at BOARD_F_CPU_HZ"
#endif
