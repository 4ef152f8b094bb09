/*
 * hil_pins.c - the board's pins as the harness sees them (firmware/board.h):
 * the inputs it drives (encoders, tachometer, thermal flags, the current-sense
 * ADC channels) and the outputs it reads (the bridges' DIR/BRAKE, the LED),
 * with each bridge input's external pull while the MCU does not drive it.
 */
#include <stdio.h>
#include <string.h>

#include <sim_avr.h>
#include <avr_adc.h>
#include <avr_extint.h>
#include <avr_ioport.h>
#include <avr_timer.h>

#include "hil_parts.h"
#include "hil_proto.h"

struct inpin {
    const char *name;
    char port;
    uint8_t bit;
    uint8_t pulled;        /* has a pull-up in the firmware: drive via SET_EXTERNAL too */
    uint8_t level;
    avr_irq_t *irq;
    uint16_t pin_addr;     /* data address of its PINx register */
};

/* A PIN_x argument arrives here already expanded to "LETTER, BIT" (two
 * arguments), so forward it to helpers taking the letter and bit apart. */
#define INPIN(nm, p, pull) INPIN_(nm, pull, p)
#define INPIN_(nm, pull, l, b) { #nm, BOARD_PORT_CHAR_(l, b), BOARD_BIT_(l, b), pull, 0, NULL, 0 }
static struct inpin inpins[IN_COUNT] = {
    [IN_TILT_A] = INPIN(TILT_A, PIN_TILT_A, 0),
    [IN_TILT_B] = INPIN(TILT_B, PIN_TILT_B, 0),
    [IN_TILT_INDEX] = INPIN(TILT_INDEX, PIN_TILT_INDEX, 0),
    [IN_GIMBAL_A] = INPIN(GIMBAL_A, PIN_GIMBAL_A, 0),
    [IN_GIMBAL_B] = INPIN(GIMBAL_B, PIN_GIMBAL_B, 0),
    [IN_WHEEL_TACH] = INPIN(WHEEL_TACH, PIN_WHEEL_TACH, 0),
    [IN_GIMBAL_THERMAL] = INPIN(GIMBAL_THERMAL, PIN_GIMBAL_THERMAL, 1),
    [IN_WHEEL_THERMAL] = INPIN(WHEEL_THERMAL, PIN_WHEEL_THERMAL, 1),
};

/* The external pull on each bridge input: the pull field of board.h's wiring
 * table (BOARD_WIRING: PULL_GND a pull-down, PULL_5V a pull-up, PULL_NONE
 * none), as a level.  While the MCU does not drive a pin (it is an input: in
 * reset, during the start-up time, before motors_init) the LMD18201 sees the
 * pull's level, or an undefined level that the reply reports as floating. */
#define NO_PULL (-1)
#define PULL_LEVEL_PULL_GND  0
#define PULL_LEVEL_PULL_5V   1
#define PULL_LEVEL_PULL_NONE NO_PULL
struct wiring_row { const char *name; int8_t pull; };
#define WIRING_ROW(nm, device, device_pin, pull, resistor, note) { #nm, PULL_LEVEL_##pull },
static const struct wiring_row wiring_rows[] = { BOARD_WIRING(WIRING_ROW) };
#undef WIRING_ROW

static int8_t pull_of(const char *signal)
{
    for (unsigned i = 0; i < sizeof wiring_rows / sizeof wiring_rows[0]; i++)
        if (strcmp(wiring_rows[i].name, signal) == 0)
            return wiring_rows[i].pull;
    return NO_PULL;
}

#define OUTPIN(nm, p, f, br) OUTPIN_(f, #nm, br, p)
#define OUTPIN_(f, nm, br, l, b) { BOARD_PORT_CHAR_(l, b), BOARD_BIT_(l, b), f, nm, br, NO_PULL }
static struct outpin outpins[] = {
    OUTPIN(GIMBAL_DIR, PIN_GIMBAL_DIR, HIL_PIN_GIMBAL_DIR, 1),
    OUTPIN(GIMBAL_BRAKE, PIN_GIMBAL_BRAKE, HIL_PIN_GIMBAL_BRAKE, 1),
    OUTPIN(WHEEL_DIR, PIN_WHEEL_DIR, HIL_PIN_WHEEL_DIR, 1),
    OUTPIN(WHEEL_BRAKE, PIN_WHEEL_BRAKE, HIL_PIN_WHEEL_BRAKE, 1),
    OUTPIN(STATUS_LED, PIN_STATUS_LED, HIL_PIN_STATUS_LED, 0),
};
struct outpin pwm_a = OUTPIN(GIMBAL_PWM, PIN_GIMBAL_PWM, HIL_PIN_GIMBAL_PWM, 1);
struct outpin pwm_b = OUTPIN(WHEEL_PWM, PIN_WHEEL_PWM, HIL_PIN_WHEEL_PWM, 1);

static void pulls_from_board(void)
{
    for (unsigned i = 0; i < sizeof outpins / sizeof outpins[0]; i++)
        if (outpins[i].bridge)
            outpins[i].pull = pull_of(outpins[i].signal);
    pwm_a.pull = pull_of(pwm_a.signal);
    pwm_b.pull = pull_of(pwm_b.signal);
}

static avr_irq_t *adc_irq[2];
static int extint_dirty = 1;    /* simavr's extint reset turned level polling back on */

static uint16_t find_pin_addr(char letter)
{
    for (avr_io_t *io = avr->io_port; io; io = io->next) {
        if (io->kind && strcmp(io->kind, "port") == 0) {
            avr_ioport_t *p = (avr_ioport_t *)io;
            if (p->name == letter)
                return p->r_pin;
        }
    }
    die("the atmega128 core has no PORT%c (board.h)", letter);
}

static avr_io_t *find_io(const char *kind)
{
    for (avr_io_t *io = avr->io_port; io; io = io->next)
        if (io->kind && strcmp(io->kind, kind) == 0)
            return io;
    return NULL;
}

/* board.h says which INTn and timer input each signal uses; check that the
 * simulated chip routes those to the same pins, so a wiring change that
 * breaks the pairing fails loudly here instead of silently in the tests. */
static void check_board_against_core(void)
{
    avr_extint_t *ext = (avr_extint_t *)find_io("extint");
    if (!ext)
        die("the atmega128 core has no external interrupts");
    const struct { const char *name; unsigned n; char port; uint8_t bit; } ints[] = {
#define EXT_(nm, n, l, b) { nm, n, BOARD_PORT_CHAR_(l, b), BOARD_BIT_(l, b) }
#define EXT(nm, n, p) EXT_(nm, n, p)
        EXT("TILT_A", EXTINT_TILT_A, PIN_TILT_A),
        EXT("TILT_B", EXTINT_TILT_B, PIN_TILT_B),
        EXT("TILT_INDEX", EXTINT_TILT_INDEX, PIN_TILT_INDEX),
        EXT("GIMBAL_A", EXTINT_GIMBAL_A, PIN_GIMBAL_A),
        EXT("GIMBAL_B", EXTINT_GIMBAL_B, PIN_GIMBAL_B),
#undef EXT
#undef EXT_
    };
    for (unsigned i = 0; i < sizeof ints / sizeof ints[0]; i++) {
        unsigned n = ints[i].n;
        if (n >= EXTINT_COUNT || !ext->eint[n].port_ioctl ||
            (char)(ext->eint[n].port_ioctl & 0xFF) != ints[i].port || ext->eint[n].port_pin != ints[i].bit)
            die("board.h: %s is on P%c%u but INT%u is not on that pin", ints[i].name,
                ints[i].port, ints[i].bit, n);
    }
    /* the tach input must be Timer2's external clock pin */
    const struct inpin *tach = &inpins[IN_WHEEL_TACH];
    for (avr_io_t *io = avr->io_port; io; io = io->next) {
        if (!io->kind || strcmp(io->kind, "timer") != 0)
            continue;
        avr_timer_t *t = (avr_timer_t *)io;
        if (t->name != '2')
            continue;
        uint16_t port_addr = 0;
        for (avr_io_t *q = avr->io_port; q; q = q->next)
            if (q->kind && strcmp(q->kind, "port") == 0 && ((avr_ioport_t *)q)->name == tach->port)
                port_addr = ((avr_ioport_t *)q)->r_port;
        if (t->ext_clock_pin.reg != port_addr || t->ext_clock_pin.bit != tach->bit)
            die("board.h: WHEEL_TACH is on P%c%u, not on Timer2's T2 pin", tach->port, tach->bit);
        return;
    }
    die("the atmega128 core has no Timer2");
}

static void update_external(char port)
{
    avr_ioport_external_t ext = { .name = port, .mask = 0, .value = 0 };
    for (unsigned i = 0; i < IN_COUNT; i++) {
        if (inpins[i].pulled && inpins[i].port == port) {
            ext.mask |= 1u << inpins[i].bit;
            if (inpins[i].level)
                ext.value |= 1u << inpins[i].bit;
        }
    }
    avr_ioctl(avr, AVR_IOCTL_IOPORT_SET_EXTERNAL(port), &ext);
}

static void pins_no_polling(void)
{
    /* A low pin with a level-sensed INT (the reset default) would make simavr
     * poll every cycle; the firmware uses edges only. */
    for (uint8_t n = 0; n < 8; n++)
        avr_extint_set_strict_lvl_trig(avr, n, 0);
    extint_dirty = 0;
}

void pins_no_polling_if_reset(void)
{
    if (extint_dirty)
        pins_no_polling();
}

void pins_drive(enum hil_in pin, uint8_t level)
{
    struct inpin *p = &inpins[pin];
    level = level ? 1 : 0;
    if (extint_dirty)
        pins_no_polling();
    if (p->level == level && p->irq->value == level)
        return;
    p->level = level;
    if (p->pulled)
        update_external(p->port);
    avr_raise_irq(p->irq, level);
}

void pins_adc(uint16_t gimbal_mv, uint16_t wheel_mv)
{
    avr_raise_irq(adc_irq[0], gimbal_mv);
    avr_raise_irq(adc_irq[1], wheel_mv);
}

/* After a reset simavr has zeroed the PIN registers while its pin IRQs keep
 * their values (so raising them again changes nothing): put the driven
 * levels back into PINx directly. */
void pins_restore(void)
{
    for (unsigned i = 0; i < IN_COUNT; i++) {
        struct inpin *p = &inpins[i];
        uint8_t m = (uint8_t)(1u << p->bit);
        avr->data[p->pin_addr] = (uint8_t)((avr->data[p->pin_addr] & ~m) | (p->level ? m : 0));
    }
}

void pins_reset(void)
{
    pins_restore();
    /* simavr's extint reset runs after the reset hook and sets strict level
     * triggering again: undo it before the next pin change. */
    extint_dirty = 1;
}

void pins_init(avr_t *a)
{
    (void)a;
    adc_irq[0] = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ADC_GIMBAL_CURRENT);
    adc_irq[1] = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0 + ADC_WHEEL_CURRENT);
    if (!adc_irq[0] || !adc_irq[1])
        die("the atmega128 core lacks the ADC");
    for (unsigned i = 0; i < IN_COUNT; i++) {
        struct inpin *p = &inpins[i];
        p->irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ(p->port), p->bit);
        if (!p->irq)
            die("no IRQ for %s (P%c%u)", p->name, p->port, p->bit);
        p->pin_addr = find_pin_addr(p->port);
    }
    pins_no_polling();
    /* Power-up levels: thermal flags inactive (high); the encoders set theirs next. */
    struct inpin *tg = &inpins[IN_GIMBAL_THERMAL], *tw = &inpins[IN_WHEEL_THERMAL];
    tg->level = tw->level = 1;
    update_external(tg->port);
    update_external(tw->port);
    avr_raise_irq(tg->irq, 1);
    avr_raise_irq(tw->irq, 1);
}

void pins_power_up(void)
{
    /* raise once even where the level equals the IRQ's initial value */
    for (unsigned i = 0; i < IN_COUNT; i++)
        avr_raise_irq(inpins[i].irq, inpins[i].level);
    pins_restore();
    check_board_against_core();
    pulls_from_board();
}

/* Level of an output pin from PORTx and DDRx (0 while it is an input). */
static uint8_t port_out_level(char port, uint8_t bit)
{
    avr_ioport_state_t st;
    if (avr_ioctl(avr, AVR_IOCTL_IOPORT_GETSTATE(port), &st) != 0)
        return 0;
    return (uint8_t)(((st.port & st.ddr) >> bit) & 1u);
}

uint8_t port_is_output(char port, uint8_t bit)
{
    avr_ioport_state_t st;
    if (avr_ioctl(avr, AVR_IOCTL_IOPORT_GETSTATE(port), &st) != 0)
        return 0;
    return (uint8_t)((st.ddr >> bit) & 1u);
}

/* The level an output pin puts on the wire: PORT while it is an output,
 * else its external pull (0 when it has none: reported as floating). */
uint8_t pin_level(const struct outpin *p)
{
    if (port_is_output(p->port, p->bit))
        return port_out_level(p->port, p->bit);
    return p->pull == 1;
}

uint8_t out_pins(void)
{
    uint8_t f = 0;
    for (unsigned i = 0; i < sizeof outpins / sizeof outpins[0]; i++)
        if (outpins[i].bridge ? pin_level(&outpins[i]) : port_out_level(outpins[i].port, outpins[i].bit))
            f |= outpins[i].flag;
    return f;
}

/* Bridge inputs the MCU does not drive; with `no_pull`, only those without a pull. */
uint8_t undriven_pins(int no_pull)
{
    const struct outpin *all[] = { &outpins[0], &outpins[1], &outpins[2], &outpins[3], &pwm_a, &pwm_b };
    uint8_t f = 0;
    for (unsigned i = 0; i < sizeof all / sizeof all[0]; i++)
        if (!port_is_output(all[i]->port, all[i]->bit) && (!no_pull || all[i]->pull == NO_PULL))
            f |= all[i]->flag;
    return f;
}
