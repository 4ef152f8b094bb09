#include <avr/io.h>
#include <util/atomic.h>

#include "board.h"
#include "motors.h"

enum { M_DRIVE, M_BRAKE, M_COAST };

/* A command as the registers will take it, planned when it is given, so
 * that motors_commit() - at its fixed instant in the tick - only copies. */
#define P_LEVEL 0x01u   /* PWM pin level while OC1x is disconnected */
#define P_DIR   0x02u   /* DIRECTION high */
#define P_BRAKE 0x04u   /* BRAKE high */

struct motor_cmd {
    uint16_t ocr;     /* OCR1x: the magnitude, 0..MOTOR_DUTY_MAX */
    uint8_t com;      /* this channel's TCCR1A COM bits: non-inverting PWM or 0 */
    uint8_t pins;     /* P_* */
};

static struct motor_cmd cmd_gimbal, cmd_wheel;

static void set_cmd(struct motor_cmd *c, uint8_t com_on, uint8_t mode, int16_t duty)
{
    uint16_t mag;
    uint8_t pins = duty > 0 ? P_DIR : 0u;
    if (duty < 0)
        mag = (duty < -MOTOR_DUTY_MAX) ? MOTOR_DUTY_MAX : (uint16_t)(-duty);
    else
        mag = (duty > MOTOR_DUTY_MAX) ? MOTOR_DUTY_MAX : (uint16_t)duty;
    /* LMD18201: BRAKE with PWM high shorts the motor, with PWM low all
     * switches are off; driving: PWM from the timer, or low for duty 0. */
    uint8_t com = 0;
    if (mode == M_BRAKE)
        pins |= P_BRAKE | P_LEVEL;
    else if (mode == M_COAST)
        pins |= P_BRAKE;
    else if (mag)
        com = com_on;
    /* The tick may interrupt a main-loop caller: keep the record consistent. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        c->ocr = mag;
        c->com = com;
        c->pins = pins;
    }
}

#define COM_A (1 << COM1A1)
#define COM_B (1 << COM1B1)

void gimbal_drive(int16_t duty)   { set_cmd(&cmd_gimbal, COM_A, M_DRIVE, duty); }
void gimbal_brake(void)           { set_cmd(&cmd_gimbal, COM_A, M_BRAKE, 0); }
void gimbal_coast(void)           { set_cmd(&cmd_gimbal, COM_A, M_COAST, 0); }
void flywheel_drive(int16_t duty) { set_cmd(&cmd_wheel, COM_B, M_DRIVE, duty); }
void flywheel_brake(void)         { set_cmd(&cmd_wheel, COM_B, M_BRAKE, 0); }
void flywheel_coast(void)         { set_cmd(&cmd_wheel, COM_B, M_COAST, 0); }

/* PIN_SET(PIN_X, level): p arrives expanded as "LETTER, BIT", so forward it
 * to a three-argument helper. */
#define PIN_SET(p, on) PIN_SET_(on, p)
#define PIN_SET_(on, l, b) do { \
        if (on) BOARD_PORT_(l, b) |= (uint8_t)(1u << (b)); \
        else BOARD_PORT_(l, b) &= (uint8_t)~(1u << (b)); \
    } while (0)

void motors_commit(void)
{
    /* Called from the tick only, after which app_tick() gives the next
     * commands: nothing else writes the records meanwhile. */
    uint8_t pg = cmd_gimbal.pins, pw = cmd_wheel.pins;

    /* 16-bit timer registers go through the shared TEMP byte: no other
     * code may touch a 16-bit register of Timer1/3 in between. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        OCR1A = cmd_gimbal.ocr;
        OCR1B = cmd_wheel.ocr;
    }
    /* Pin levels for the disconnected state first, then the COM bits, so a
     * hand-over from timer to PORT never glitches to the wrong level. */
    PIN_SET(PIN_GIMBAL_PWM, pg & P_LEVEL);
    PIN_SET(PIN_WHEEL_PWM, pw & P_LEVEL);
    TCCR1A = (uint8_t)((TCCR1A & (uint8_t)~((1 << COM1A1) | (1 << COM1A0) | (1 << COM1B1) | (1 << COM1B0)))
                       | cmd_gimbal.com | cmd_wheel.com);
    PIN_SET(PIN_GIMBAL_DIR, pg & P_DIR);
    PIN_SET(PIN_GIMBAL_BRAKE, pg & P_BRAKE);
    PIN_SET(PIN_WHEEL_DIR, pw & P_DIR);
    PIN_SET(PIN_WHEEL_BRAKE, pw & P_BRAKE);
}

void motors_init(void)
{
    /* Outputs low before they become outputs: bridges braked-low from the start. */
    PIN_SET(PIN_GIMBAL_PWM, 0);
    PIN_SET(PIN_WHEEL_PWM, 0);
    PIN_SET(PIN_GIMBAL_DIR, 0);
    PIN_SET(PIN_GIMBAL_BRAKE, 0);
    PIN_SET(PIN_WHEEL_DIR, 0);
    PIN_SET(PIN_WHEEL_BRAKE, 0);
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
    motors_commit();
}

#if BOARD_F_CPU_HZ / (MOTOR_PWM_TOP + 1) != BOARD_PWM_HZ
#error "MOTOR_PWM_TOP does not give BOARD_PWM_HZ at BOARD_F_CPU_HZ"
#endif
