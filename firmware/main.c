/*
 * main.c - gyrocart firmware for the Robostix (ATmega128, 16 MHz).
 *
 * Start-up order matters: the reset cause is read (and MCUCSR cleared) before
 * the watchdog is touched, then the watchdog is enabled and stays on for the
 * life of the program.  Everything time-critical runs in interrupts; the main
 * loop sleeps between them.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/wdt.h>

#include "board.h"
#include "drv/tick.h"

/* Reset cause as read at start-up (MCUCSR bits: PORF, EXTRF, BORF, WDRF, JTRF). */
uint8_t reset_cause;

int main(void)
{
    reset_cause = MCUCSR;
    /* Clear the flags before touching the watchdog: simavr forces WDE while
     * WDRF is set, and on the chip this is harmless. */
    MCUCSR = 0;
    wdt_enable(WDTO_60MS);

    BOARD_DDR(PIN_STATUS_LED) |= BOARD_MASK(PIN_STATUS_LED);
    tick_init();

    sei();
    for (;;) {
        wdt_reset();
        set_sleep_mode(SLEEP_MODE_IDLE);
        sleep_mode();
    }
}
