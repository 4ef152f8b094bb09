/*
 * tick.h - the fixed-rate control interrupt (Timer0 compare match, CONTROL_HZ).
 *
 * Each tick, in this order:
 *   1. reads Timer3 (cycle counter) with interrupts still off: entry time;
 *   2. motors_commit(), still with interrupts off: the motor commands of
 *      the previous tick go to the PWM and DIR/BRAKE pins - always at the
 *      same offset from the tick's entry (HIL-tested), so the output timing
 *      depends neither on how long the control computation took nor on
 *      other interrupts (one tick of latency, no jitter);
 *   3. re-enables interrupts, so encoder edges and UART bytes keep
 *      being serviced while the tick computes (a second tick cannot nest: a
 *      tick due while one runs is counted as an overrun and dropped);
 *   4. takes the sensor snapshot (encoders atomically, tach, thermal, the
 *      ADC result of the conversion it started one tick earlier, and starts
 *      the other channel's: adc.h);
 *   5. calls app_tick() - the application's control step - which sets the
 *      next motor commands with gimbal_drive() etc.;
 *   6. records its own duration in cycles and the deadline checks.
 * The driver part of a tick (entry to app_tick and back, snapshot, motor
 * commit, book-keeping, the interrupts that preempt it) is measured with
 * `make hil-profile`; see docs/hil.md.
 * Interrupts are off for the ISR prologue, the timer reads and the motor
 * commit (about 120 cycles from the compare match) and for the atomic
 * snapshots.
 */
#ifndef GYROCART_TICK_H
#define GYROCART_TICK_H

#include <stdint.h>

#include "drv/encoders.h"

#define TICK_PERIOD_CYCLES  16000u          /* F_CPU / CONTROL_HZ */
#define TICK_LATE_CYCLES    1600u           /* an interval this much over the period is late */

struct tick_sensors {
    uint32_t tick;              /* number of this tick (1 = first) */
    struct enc_snapshot enc;
    uint8_t wheel_edges;        /* flywheel tach edges during the previous tick */
    uint8_t thermal;            /* THERMAL_* bits, set = flag asserted */
    uint16_t adc[2];            /* raw current sense, [0] gimbal, [1] flywheel: each converted
                                 * every second tick, alternately (adc.h) */
    uint8_t deadline_missed;    /* a tick was late or overran since the previous snapshot */
};

/* The tick's own figures (tick.c's `timing`, read in RAM by the HIL tests). */
struct tick_timing {
    uint16_t cycles_last;       /* entry to exit of the last completed tick */
    uint16_t cycles_max;
    uint16_t interval_last;     /* entry to entry, cycles mod 65536 (16000 when on time) */
    uint16_t interval_max;
    uint16_t late;              /* ticks that started > TICK_LATE_CYCLES after due (also
                                 * after stalls longer than the 4.1 ms interval range, tick.c) */
    uint16_t overruns;          /* ticks that ran longer than a period, or were due while one ran */
};

/* The control step (the application's app_tick, handed over by main()):
 * called once per tick with interrupts enabled, through the pointer
 * tick_init() keeps, so this driver does not call up into the application
 * (an indirect call: 3 cycles more than a direct one).  It must return well
 * within TICK_PERIOD_CYCLES. */
typedef void (*tick_step_fn)(const struct tick_sensors *s);

/* Start the tick; every tick calls step (never 0). */
void tick_init(tick_step_fn step);

/* Ticks since start-up: hal_ticks() (hal.h). */

/* The last completed tick's own duration in cycles (tick_timing.cycles_last),
 * read atomically: from the main loop, which runs only between ticks, the
 * tick whose decision the application last made. */
uint16_t tick_cycles_last(void);

#endif
