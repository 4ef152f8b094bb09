/*
 * hil_uart.c - USART0, the board's host link: bytes go in at the simulated
 * cycles they were queued for (no earlier than the line is free, and not
 * while the receiver's XOFF holds them), bytes the MCU sends come out with
 * the cycle they were sent at.
 */
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_cycle_timers.h>
#include <avr_uart.h>

#include "hil_parts.h"

/* simavr sends a byte in 11 bit times even for 8N1 */
#define UART_BYTE_CYCLES ((uint32_t)(11u * (F_CPU / BOARD_HOST_BAUD)))

static avr_irq_t *uart_in_irq;
static int uart_xoff;
static struct ubyte *uin;                  /* pending input bytes, in order */
static size_t uin_head, uin_n, uin_cap;
static uint64_t uart_next_free;            /* earliest cycle the line is free */
struct ubyte *uout;
size_t uout_n;
static size_t uout_cap;

static avr_cycle_count_t uart_cb(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when; (void)param;
    if (uin_head < uin_n && !uart_xoff && avr->cycle >= uin[uin_head].cycle &&
        avr->cycle >= uart_next_free) {
        avr_raise_irq(uart_in_irq, uin[uin_head].b);
        uin_head++;
        uart_next_free = avr->cycle + UART_BYTE_CYCLES;
    }
    if (uin_head == uin_n)
        uin_head = uin_n = 0;
    if (uin_head < uin_n && !uart_xoff) {
        uint64_t c = uin[uin_head].cycle;
        return c < uart_next_free ? uart_next_free : c;
    }
    return 0;
}

void uart_arm(void)
{
    avr_cycle_timer_cancel(avr, uart_cb, NULL);
    if (uin_head < uin_n && !uart_xoff) {
        uint64_t c = uin[uin_head].cycle;
        if (c < uart_next_free)
            c = uart_next_free;
        avr_cycle_timer_register(avr, c > avr->cycle ? c - avr->cycle : 0, uart_cb, NULL);
    }
}

static void uart_xon_cb(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (value && uart_xoff) {
        uart_xoff = 0;
        uart_arm();
    }
}

static void uart_xoff_cb(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (value)
        uart_xoff = 1;
}

static void uart_out_cb(avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    if (uout_n == uout_cap) {
        uout_cap = uout_cap ? 2 * uout_cap : 256;
        uout = realloc(uout, uout_cap * sizeof *uout);
        if (!uout)
            die("out of memory");
    }
    uout[uout_n++] = (struct ubyte){ avr->cycle, (uint8_t)value };
}

void uart_init(avr_t *a)
{
    uint32_t uflags = 0;
    avr_ioctl(a, AVR_IOCTL_UART_SET_FLAGS('0'), &uflags);
    uart_in_irq = avr_io_getirq(a, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    if (!uart_in_irq)
        die("the atmega128 core lacks USART0");
    avr_irq_register_notify(avr_io_getirq(a, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_cb, NULL);
    avr_irq_register_notify(avr_io_getirq(a, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), uart_xon_cb, NULL);
    avr_irq_register_notify(avr_io_getirq(a, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), uart_xoff_cb, NULL);
}

void uart_compact(void)
{
    /* keep the pending bytes at the front so the queue cannot creep */
    if (uin_head)
        memmove(uin, uin + uin_head, (uin_n - uin_head) * sizeof *uin);
    uin_n -= uin_head;
    uin_head = 0;
}

void uart_queue(uint64_t cycle, uint8_t b)
{
    if (uin_n == uin_cap) {
        size_t cap = uin_cap ? 2 * uin_cap : 256;
        struct ubyte *p = realloc(uin, cap * sizeof *uin);
        if (!p)
            die("out of memory");
        uin = p;
        uin_cap = cap;
    }
    uin[uin_n++] = (struct ubyte){ cycle, b };
}

void uart_reset(void)
{
    uart_xoff = 0;
}

void uart_out_clear(void)
{
    uout_n = 0;
}
