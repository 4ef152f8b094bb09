/*
 * hil_pwm.c - the PWM probe: Timer1's two outputs (the bridges' PWM inputs)
 * as the chip would make them, read from its registers, and, every
 * --duty-sample cycles, their high times summed for the step's average.
 */
#include <sim_avr.h>
#include <sim_cycle_timers.h>

#include "hil_parts.h"
#include "m128_regs.h"

struct duty duty;

static uint16_t reg16(uint16_t lo, uint16_t hi)
{
    return (uint16_t)(avr->data[lo] | (avr->data[hi] << 8));
}

static uint16_t pwm_top(void)
{
    uint8_t a = avr->data[m128.tccr1a], b = avr->data[m128.tccr1b];
    unsigned wgm = ((a >> m128.wgm10) & 1u) | (((a >> m128.wgm11) & 1u) << 1) |
                   (((b >> m128.wgm12) & 1u) << 2) | (((b >> m128.wgm13) & 1u) << 3);
    unsigned cs = (b >> m128.cs10) & 7u;
    if (wgm != 14 || cs == 0)
        return 0;
    return reg16(m128.icr1l, m128.icr1h);
}

static uint16_t channel_high(uint16_t top, unsigned com, uint16_t ocr, const struct outpin *pin)
{
    if (!port_is_output(pin->port, pin->bit) || top == 0 || com == 0 || com == 1)
        /* not a PWM output: the PORT level, or the pull while the pin is an input */
        return pin_level(pin) ? (uint16_t)(top + 1u) : 0;
    uint16_t on = ocr >= top ? (uint16_t)(top + 1u) : (uint16_t)(ocr + 1u);
    return com == 2 ? on : (uint16_t)(top + 1u - on);
}

void read_pwm(uint16_t *top, uint16_t *ha, uint16_t *hb)
{
    uint8_t a = avr->data[m128.tccr1a];
    unsigned com_a = (((a >> m128.com1a1) & 1u) << 1) | ((a >> m128.com1a0) & 1u);
    unsigned com_b = (((a >> m128.com1b1) & 1u) << 1) | ((a >> m128.com1b0) & 1u);
    *top = pwm_top();
    *ha = channel_high(*top, com_a, reg16(m128.ocr1al, m128.ocr1ah), &pwm_a);
    *hb = channel_high(*top, com_b, reg16(m128.ocr1bl, m128.ocr1bh), &pwm_b);
}

static avr_cycle_count_t duty_cb(avr_t *a, avr_cycle_count_t when, void *param)
{
    uint16_t top, ha, hb;
    (void)a; (void)param;
    read_pwm(&top, &ha, &hb);
    duty.sum[0] += ha;
    duty.sum[1] += hb;
    duty.n++;
    return when + opt.duty_sample;
}

void pwm_arm(void)
{
    avr_cycle_timer_cancel(avr, duty_cb, NULL);
    if (opt.duty_sample)
        avr_cycle_timer_register(avr, opt.duty_sample, duty_cb, NULL);
}

void pwm_init(avr_t *a)
{
    (void)a;
    pwm_arm();
}
