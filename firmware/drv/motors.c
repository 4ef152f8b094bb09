#include <avr/io.h>
#include <util/atomic.h>

#include "board.h"
#include "motors.h"

/* Cycles between a DIR/BRAKE write and a PWM change (pin level or COM
 * bits): the LMD18200-family data sheets ask for 1 us. */
#define BRIDGE_GAP_CYCLES (BOARD_F_CPU_HZ / 1000000UL)

/* The second gap of motors_commit() (its TCCR1A write to its last DIR/BRAKE
 * write) holds MOTOR_GAP2_WORK_CYCLES of its own work - the DIR/BRAKE mask
 * and the PORT read-modify-write - counted on its disassembly; padding fills
 * it up to BRIDGE_GAP_CYCLES (none at 16 MHz).  The first gap is filled by
 * the OCR writes.  tests/firmware/avr/test_motor_commit_timing.py counts the work on the
 * ELF (it must be this number) and checks every gap. */
#define MOTOR_GAP2_WORK_CYCLES 22UL
#define MOTOR_GAP2_PAD (BRIDGE_GAP_CYCLES > MOTOR_GAP2_WORK_CYCLES ? BRIDGE_GAP_CYCLES - MOTOR_GAP2_WORK_CYCLES : 0UL)
_Static_assert(MOTOR_GAP2_WORK_CYCLES + MOTOR_GAP2_PAD >= BRIDGE_GAP_CYCLES, "second gap shorter than 1 us");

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
    uint8_t early;    /* DIR/BRAKE masks to set before the PWM changes (connected after) */
    uint8_t early_bits; /* their levels: dir | brake, within early */
};

static struct motor_cmd cmd_gimbal, cmd_wheel;

/* Inlined into each wrapper below, so the pin masks are constants.  Returns 1
 * if it held the channel disconnected for a reversal (the same command given
 * again then connects it). */
static inline __attribute__((always_inline))
uint8_t set_cmd(struct motor_cmd *c, uint8_t com_on, uint8_t pwm_bit, uint8_t dir_bit,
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
    uint8_t held = 0;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        /* A reversal while the timer drives the pin would flip DIRECTION at
         * an instant unrelated to the timer's edges: go through one tick
         * disconnected (PWM low, the old direction) first; the next call
         * then connects with the new direction (motors_commit's order). */
        if (com && c->com && c->dir != dir) {
            com = 0;
            dir = c->dir;
            held = 1;
        }
        c->ocr = mag;
        c->com = com;
        c->pwm = pwm;
        c->dir = dir;
        c->brake = brake;
        c->early = com ? (uint8_t)(dir_bit | brake_bit) : 0u;
        c->early_bits = com ? (uint8_t)(dir | brake) : 0u;
    }
    return held;
}

#define GIMBAL_BITS (1 << COM1A1), BOARD_MASK(PIN_GIMBAL_PWM), BOARD_MASK(PIN_GIMBAL_DIR), \
                    BOARD_MASK(PIN_GIMBAL_BRAKE)
#define WHEEL_BITS  (1 << COM1B1), BOARD_MASK(PIN_WHEEL_PWM), BOARD_MASK(PIN_WHEEL_DIR), \
                    BOARD_MASK(PIN_WHEEL_BRAKE)

/* The flywheel's command as last given: its duty changes once per speed-loop
 * period (16 ticks), so the tick mostly gives the same command again, whose
 * record is planned already.  M_NONE: plan the next one (start-up, or a
 * reversal held the channel disconnected).  The flywheel's commands come
 * from one context at a time (start-up, then the tick): no lock. */
#define M_NONE 0xFFu
static int16_t wheel_duty_given;
static uint8_t wheel_mode_given = M_NONE;

static inline __attribute__((always_inline)) void wheel_cmd(uint8_t mode, int16_t duty)
{
    if (mode == wheel_mode_given && duty == wheel_duty_given)
        return;
    wheel_duty_given = duty;
    wheel_mode_given = set_cmd(&cmd_wheel, WHEEL_BITS, mode, duty) ? M_NONE : mode;
}

uint8_t gimbal_drive(int16_t duty) { return set_cmd(&cmd_gimbal, GIMBAL_BITS, M_DRIVE, duty); }
void gimbal_brake(void)           { set_cmd(&cmd_gimbal, GIMBAL_BITS, M_BRAKE, 0); }
void gimbal_coast(void)           { set_cmd(&cmd_gimbal, GIMBAL_BITS, M_COAST, 0); }
void flywheel_drive(int16_t duty) { wheel_cmd(M_DRIVE, duty); }
void flywheel_brake(void)         { wheel_cmd(M_BRAKE, 0); }
void flywheel_coast(void)         { wheel_cmd(M_COAST, 0); }

/* PIN_PUT(PIN_X, bit): the pin's PORT bit from `bit` (its mask or 0), by a
 * read-modify-write of the whole PORT: the same cycles for either level. */
#define PIN_PUT(p, bit) \
    (BOARD_PORT(p) = (uint8_t)((BOARD_PORT(p) & (uint8_t)~BOARD_MASK(p)) | (bit)))

/* Pins that share a PORT are written in one read-modify-write (the board
 * has both PWM pins on PORTB and DIR/BRAKE on PORTC); the test is on
 * constants, so only one branch is compiled in. */
#define SAME_PORT(a, b) (BOARD_PORT_CHAR(a) == BOARD_PORT_CHAR(b))
#define PWM_MASKS ((uint8_t)(BOARD_MASK(PIN_GIMBAL_PWM) | BOARD_MASK(PIN_WHEEL_PWM)))
/* motors_commit() writes DIR/BRAKE of both bridges in one PORT write, twice. */
_Static_assert(SAME_PORT(PIN_GIMBAL_DIR, PIN_GIMBAL_BRAKE) && SAME_PORT(PIN_GIMBAL_DIR, PIN_WHEEL_DIR) &&
               SAME_PORT(PIN_GIMBAL_DIR, PIN_WHEEL_BRAKE), "DIR/BRAKE pins must share one port");
#define DIR_BRAKE_MASKS ((uint8_t)(BOARD_MASK(PIN_GIMBAL_DIR) | BOARD_MASK(PIN_GIMBAL_BRAKE) | \
                                   BOARD_MASK(PIN_WHEEL_DIR) | BOARD_MASK(PIN_WHEEL_BRAKE)))

void motors_commit(void)
{
    /* Interrupts are off (motors.h): the 16-bit OCR writes through the
     * shared TEMP byte and the PORT read-modify-writes cannot be split.
     * Three writes, each at least 1 us from the next (BRIDGE_GAP_CYCLES):
     *  1. DIR/BRAKE of the channels the timer drives after this commit, so
     *     that they are in place before the PWM is connected;
     *  2. the PWM: pin levels for the disconnected state first, then the
     *     COM bits, so a hand-over from timer to PORT never glitches to the
     *     wrong level;
     *  3. DIR/BRAKE of every channel (the ones left to the PORT change only
     *     now, after their PWM has stopped).
     * A channel that stays connected never changes DIR/BRAKE (set_cmd()
     * goes through a disconnected tick to reverse), so no timer edge of a
     * connected PWM meets a DIR/BRAKE change either.  The OCR writes
     * (double-buffered: they take effect at BOTTOM) fill the first gap. */
    BOARD_PORT(PIN_GIMBAL_DIR) = (uint8_t)((BOARD_PORT(PIN_GIMBAL_DIR) & (uint8_t)~(cmd_gimbal.early | cmd_wheel.early))
                                           | cmd_gimbal.early_bits | cmd_wheel.early_bits);
    OCR1A = cmd_gimbal.ocr;
    OCR1B = cmd_wheel.ocr;
    uint8_t com = (uint8_t)(cmd_gimbal.com | cmd_wheel.com);
    uint8_t pwm = (uint8_t)(cmd_gimbal.pwm | cmd_wheel.pwm);
    if (SAME_PORT(PIN_GIMBAL_PWM, PIN_WHEEL_PWM)) {
        BOARD_PORT(PIN_GIMBAL_PWM) = (uint8_t)((BOARD_PORT(PIN_GIMBAL_PWM) & (uint8_t)~PWM_MASKS) | pwm);
    } else {
        PIN_PUT(PIN_GIMBAL_PWM, cmd_gimbal.pwm);
        PIN_PUT(PIN_WHEEL_PWM, cmd_wheel.pwm);
    }
    TCCR1A = (uint8_t)((TCCR1A & (uint8_t)~((1 << COM1A1) | (1 << COM1A0) | (1 << COM1B1) | (1 << COM1B0)))
                       | com);
    /* the second gap: this work, then the padding */
    uint8_t db = (uint8_t)(cmd_gimbal.dir | cmd_gimbal.brake | cmd_wheel.dir | cmd_wheel.brake);
    __asm__ volatile("" ::: "memory");
    __builtin_avr_delay_cycles(MOTOR_GAP2_PAD);
    BOARD_PORT(PIN_GIMBAL_DIR) = (uint8_t)((BOARD_PORT(PIN_GIMBAL_DIR) & (uint8_t)~DIR_BRAKE_MASKS) | db);
}

void motors_init(void)
{
    /* Levels before the pins become outputs: both bridges coast (PWM low,
     * BRAKE high: every switch off).  PWM low with BRAKE low would short both
     * windings - after a watchdog reset with the flywheel at speed, a brake
     * of K_e w / R, beyond the bridge's rating.  Braking is only ever
     * commanded on purpose, by the first tick on. */
    PIN_PUT(PIN_GIMBAL_PWM, 0);
    PIN_PUT(PIN_WHEEL_PWM, 0);
    PIN_PUT(PIN_GIMBAL_DIR, 0);
    PIN_PUT(PIN_GIMBAL_BRAKE, BOARD_MASK(PIN_GIMBAL_BRAKE));
    PIN_PUT(PIN_WHEEL_DIR, 0);
    PIN_PUT(PIN_WHEEL_BRAKE, BOARD_MASK(PIN_WHEEL_BRAKE));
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

    gimbal_coast();
    flywheel_coast();
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { motors_commit(); }
}

#if BOARD_F_CPU_HZ / (MOTOR_PWM_TOP + 1) != BOARD_PWM_HZ
#error "MOTOR_PWM_TOP does not give BOARD_PWM_HZ at BOARD_F_CPU_HZ"
#endif
