/*
 * main.c - gyrocart firmware for the Robostix (ATmega128, 16 MHz).
 *
 * Start-up order matters: the reset cause is read (and MCUCSR cleared)
 * before the watchdog is touched, then the watchdog is enabled and stays on
 * for the life of the program.  Outputs are set safe (bridges coasting)
 * before anything else runs.  Everything time-critical runs in interrupts;
 * the main loop runs the protocol and sleeps between interrupts.
 *
 * The watchdog is kicked only when the control tick has advanced since the
 * last kick, so a stuck main loop and a dead tick both end in a reset.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "app.h"
#include "board.h"
#include "drv/adc.h"
#include "drv/cycles.h"
#include "drv/encoders.h"
#include "drv/motors.h"
#include "drv/reset.h"
#include "drv/status.h"
#include "drv/tach.h"
#include "drv/tick.h"
#include "drv/uart.h"
#include "hal.h"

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
    app_init();
    tick_init(app_tick);
    sei();

    uint32_t kicked_at = hal_ticks();
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;) {
        uint32_t now = hal_ticks();
        if (now != kicked_at) {
            reset_wdt_kick();
            kicked_at = now;
        }
        app_poll();
        sleep_mode();
    }
}
