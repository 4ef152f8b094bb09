/*
 * main.c - gyrocart firmware for the Robostix (ATmega128, 16 MHz).
 *
 * Start-up order matters: the reset cause is read (and MCUCSR cleared)
 * before the watchdog is touched, then the watchdog is enabled and stays on
 * for the life of the program.  Outputs are set safe (bridges braked-low)
 * before anything else runs.  Everything time-critical runs in interrupts;
 * the main loop sleeps between them.
 *
 * The watchdog is kicked only when the control tick has advanced since the
 * last kick, so a stuck main loop and a dead tick both end in a reset.
 *
 * Until the control and protocol glue lands, app_tick() keeps both bridges
 * at duty 0 (commands set once by motors_init) and blinks the LED at 1 Hz,
 * and the main loop echoes every byte received on the host UART.
 *
 * Watchdog and brown-out resets are counted in the last two EEPROM bytes
 * (EE_WDT_RESETS, little-endian, 0xFFFF = erased = 0), written byte by byte
 * from the main loop so the 8.5 ms EEPROM writes never hold anything up.
 * Normal power-ups write nothing.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "board.h"
#include "drv/adc.h"
#include "drv/cycles.h"
#include "drv/eeprom_io.h"
#include "drv/encoders.h"
#include "drv/motors.h"
#include "drv/reset.h"
#include "drv/status.h"
#include "drv/tach.h"
#include "drv/tick.h"
#include "drv/uart.h"

/* Placeholder control step: heartbeat only (a countdown, not tick % 500:
 * a 32-bit division costs ~600 cycles). */
void app_tick(const struct tick_sensors *s)
{
    static uint16_t blink = 500u;
    (void)s;
    if (--blink == 0u) {
        blink = 500u;
        led_toggle();
    }
}

#define EE_WDT_RESETS (EE_SIZE - 2u)

/* Pending update of the reset counter: bytes still to write (0 = none). */
static uint8_t resetlog_left;
static uint16_t resetlog_value;

static void resetlog_begin(void)
{
    uint8_t lo, hi;
    if (!(reset_cause() & (RESET_WDRF | RESET_BORF)))
        return;
    if (!ee_read_byte(EE_WDT_RESETS, &lo) || !ee_read_byte(EE_WDT_RESETS + 1u, &hi))
        return;
    uint16_t n = (uint16_t)(lo | (hi << 8));
    if (n == 0xFFFFu)
        n = 0;
    if (n < 0xFFFEu)
        n++;
    resetlog_value = n;
    resetlog_left = 2;
}

static void resetlog_poll(void)
{
    if (!resetlog_left)
        return;
    uint8_t i = (uint8_t)(2u - resetlog_left);
    if (ee_write_byte(EE_WDT_RESETS + i, (uint8_t)(resetlog_value >> (8u * i))))
        resetlog_left--;
}

static void echo_uart(void)
{
    while (uart_tx_space()) {
        int16_t b = uart_getc();
        if (b < 0)
            break;
        uart_putc((uint8_t)b);
    }
}

int main(void)
{
    reset_init();
    motors_init();
    status_init();
    enc_init();
    tach_init();
    adc_init();
    uart_init();
    cycles_init();
    tick_init();
    resetlog_begin();
    sei();

    uint32_t kicked_at = tick_count();
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;) {
        uint32_t now = tick_count();
        if (now != kicked_at) {
            reset_wdt_kick();
            kicked_at = now;
        }
        echo_uart();
        resetlog_poll();
        sleep_mode();
    }
}
