#include <avr/io.h>
#include <util/atomic.h>

#include "board.h"
#include "motors.h"

enum { M_DRIVE, M_BRAKE, M_COAST };

struct motor_cmd {
    uint8_t mode;
    uint8_t dir;      /* 1: DIRECTION high */
    uint16_t mag;     /* 0..MOTOR_DUTY_MAX */
};

static struct motor_cmd cmd_gimbal, cmd_wheel;

static void set_cmd(struct motor_cmd *c, uint8_t mode, int16_t duty)
{
    uint16_t mag;
    uint8_t dir = duty > 0;
    if (duty < 0)
        mag = (duty < -MOTOR_DUTY_MAX) ? MOTOR_DUTY_MAX : (uint16_t)(-duty);
    else
        mag = (duty > MOTOR_DUTY_MAX) ? MOTOR_DUTY_MAX : (uint16_t)duty;
    /* The tick may interrupt a main-loop caller: keep the triple consistent. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        c->mode = mode;
        c->dir = dir;
        c->mag = mag;
    }
}

void gimbal_drive(int16_t duty) { set_cmd(&cmd_gimbal, M_DRIVE, duty); }
void gimbal_brake(void)         { set_cmd(&cmd_gimbal, M_BRAKE, 0); }
void gimbal_coast(void)         { set_cmd(&cmd_gimbal, M_COAST, 0); }
void flywheel_drive(int16_t duty) { set_cmd(&cmd_wheel, M_DRIVE, duty); }
void flywheel_brake(void)         { set_cmd(&cmd_wheel, M_BRAKE, 0); }
void flywheel_coast(void)         { set_cmd(&cmd_wheel, M_COAST, 0); }

/* PIN_SET(PIN_X, level): p arrives expanded as "LETTER, BIT", so forward it
 * to a three-argument helper. */
#define PIN_SET(p, on) PIN_SET_(on, p)
#define PIN_SET_(on, l, b) do { \
        if (on) BOARD_PORT_(l, b) |= (uint8_t)(1u << (b)); \
        else BOARD_PORT_(l, b) &= (uint8_t)~(1u << (b)); \
    } while (0)

/* What one command means for the pins: returns the COM bits to use (0 or
 * non-inverting), sets *ocr, *pwm_level (pin level when disconnected),
 * *brake and *dir. */
static uint8_t plan(const struct motor_cmd *c, uint16_t *ocr, uint8_t *pwm_level,
                    uint8_t *brake, uint8_t *dir)
{
    *dir = c->dir;
    *ocr = c->mag;
    switch (c->mode) {
    case M_BRAKE:
        *brake = 1; *pwm_level = 1; return 0;
    case M_COAST:
        *brake = 1; *pwm_level = 0; return 0;
    default:
        *brake = 0; *pwm_level = 0;
        return c->mag ? 1u : 0u;
    }
}

void motors_commit(void)
{
    uint16_t ocr_g, ocr_w;
    uint8_t lvl_g, lvl_w, brk_g, brk_w, dir_g, dir_w;
    uint8_t on_g = plan(&cmd_gimbal, &ocr_g, &lvl_g, &brk_g, &dir_g);
    uint8_t on_w = plan(&cmd_wheel, &ocr_w, &lvl_w, &brk_w, &dir_w);

    /* 16-bit timer registers go through the shared TEMP byte: no other
     * code may touch a 16-bit register of Timer1/3 in between. */
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        OCR1A = ocr_g;
        OCR1B = ocr_w;
    }
    /* Pin levels for the disconnected state first, then the COM bits, so a
     * hand-over from timer to PORT never glitches to the wrong level. */
    PIN_SET(PIN_GIMBAL_PWM, lvl_g);
    PIN_SET(PIN_WHEEL_PWM, lvl_w);
    uint8_t a = TCCR1A & (uint8_t)~((1 << COM1A1) | (1 << COM1A0) | (1 << COM1B1) | (1 << COM1B0));
    if (on_g) a |= (1 << COM1A1);
    if (on_w) a |= (1 << COM1B1);
    TCCR1A = a;
    PIN_SET(PIN_GIMBAL_DIR, dir_g);
    PIN_SET(PIN_GIMBAL_BRAKE, brk_g);
    PIN_SET(PIN_WHEEL_DIR, dir_w);
    PIN_SET(PIN_WHEEL_BRAKE, brk_w);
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
