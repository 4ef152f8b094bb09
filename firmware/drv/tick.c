#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "config.h"
#include "drv/adc.h"
#include "drv/motors.h"
#include "drv/status.h"
#include "drv/tach.h"
#include "drv/tick.h"
#include "drv/encoders.h"
#include "hal.h"
#include "logic/saturate.h"

#if BOARD_F_CPU_HZ / CONTROL_HZ != TICK_PERIOD_CYCLES
#error "TICK_PERIOD_CYCLES must be F_CPU / CONTROL_HZ"
#endif

static volatile uint32_t ticks;
static volatile uint8_t tick_busy;
/* A tick was late or overran since the last snapshot: set by the tick (and a
 * dropped one), read and cleared by the snapshot (tick_sensors.deadline_missed). */
static volatile uint8_t tick_missed;
/* Ticks dropped because they were due while one ran (counted by the nested
 * entry, added to timing.overruns by the running tick). */
static volatile uint8_t tick_dropped;
/* Written by the tick only (no other context preempts it and writes it);
 * readers copy it under ATOMIC_BLOCK, whose memory barrier is all the
 * ordering they need, so no volatile: the book-keeping stays in registers. */
static struct tick_timing timing;
static uint16_t tick_prev_entry;
static uint8_t tick_started;
static uint8_t tick_prev_late;  /* the previous tick started late: this interval may be short */
static struct tick_sensors tick_in;

static tick_step_fn tick_step;

void tick_init(tick_step_fn step)
{
    tick_step = step;
    /* CTC mode (WGM01), clk/64 (CS02:0 = 100 on the mega128's Timer0). */
    TCCR0 = 0;
    TCNT0 = 0;
    TCCR0 = (1 << WGM01) | (1 << CS02);
    /* OCR0 right after the start, long before TCNT0 (one count per 64
     * cycles) can reach it; simavr warns about OCR writes made while the
     * timer is stopped. */
    OCR0 = TICK_OCR0;
    TIFR = (1 << OCF0);
    TIMSK |= (1 << OCIE0);
}

uint32_t hal_ticks(void)
{
    uint32_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = ticks; }
    return t;
}

uint16_t tick_cycles_last(void)
{
    uint16_t c;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { c = timing.cycles_last; }
    return c;
}

ISR(TIMER0_COMP_vect)
{
    /* Entry time, and Timer3's wrap flag (TOV3, polled: no interrupt)
     * before and after it; interrupts are off, so the 16-bit read is safe.
     * Only straight-line code before the commit (constant cycles). */
    uint8_t tov_before = ETIFR;
    uint16_t entry = TCNT3;
    uint8_t tov_after = ETIFR;
    if (tick_busy) {
        /* Due while the previous tick still runs (only possible because the
         * tick re-enables interrupts): drop this one and say so.  The
         * interrupted tick may hold `timing` in registers, so the count is
         * handed over in tick_dropped.  TOV3 is left for the next tick. */
        tick_missed = 1;
        tick_dropped++;
        return;
    }
    tick_busy = 1;
    /* Still with interrupts off: no other interrupt can move the instant at
     * which the outputs change (about 50 cycles more of latency for them). */
    motors_commit();
    sei();

    /* Did Timer3 wrap since the last tick?  A wrap between the first flag
     * read and the count read shows as a small count with the flag only in
     * the second read.  A wrap after the count read is left for the next
     * tick: the flag is cleared only when it is counted here. */
    uint8_t wrapped = (tov_before & (1 << TOV3)) || (entry < 64u && (tov_after & (1 << TOV3)));
    if (wrapped)
        ETIFR = (1 << TOV3);    /* a flag is cleared by writing one */

    uint32_t n = ticks + 1u;
    tick_in.tick = n;
    enc_snapshot(&tick_in.enc);
    tick_in.wheel_edges = tach_edges_since_last();
    tick_in.thermal = thermal_flags();
    adc_sample(tick_in.adc);
    cli();
    uint8_t missed = tick_missed;
    tick_missed = 0;
    sei();
    tick_in.deadline_missed = missed;

    tick_step(&tick_in);

    cli();
    uint16_t exit_t = TCNT3;
    uint8_t next_due = (TIFR & (1 << OCF0)) != 0;
    uint8_t dropped = tick_dropped;
    tick_dropped = 0;
    /* The book-keeping runs with interrupts on again (tick_busy still keeps
     * a second tick out): only the reads above are atomic. */
    sei();
    uint8_t miss = 0;
    uint16_t used = (uint16_t)(exit_t - entry);
    timing.cycles_last = used;
    if (used > timing.cycles_max)
        timing.cycles_max = used;
    timing.overruns = sat_add16(timing.overruns, dropped);
    if (used >= TICK_PERIOD_CYCLES || next_due) {
        /* Ran into the next period: the next tick starts late. */
        SAT_INC16(timing.overruns);
        miss = 1;
    }
    if (tick_started) {
        /* The interval is measured modulo 2^16 cycles (4.1 ms).  A tick can
         * come late, never early, so an interval much shorter than the
         * period means a stall of more than 4 ms (a higher-priority
         * interrupt starving the tick: the compare matches in between are
         * lost) - unless the previous tick was late itself, then the next
         * one on time comes early relative to it.  And Timer3 cannot have
         * wrapped unless the count did: a wrap flag with entry >= prev
         * means 65536 cycles or more.  Blind
         * only to stalls within +-TICK_LATE_CYCLES of 65536 k + 16000 that
         * also happen to wrap the count (about 1 % of stall lengths); the
         * watchdog (60 ms) covers the long ones. */
        uint16_t interval = (uint16_t)(entry - tick_prev_entry);
        timing.interval_last = interval;
        if (interval > timing.interval_max)
            timing.interval_max = interval;
        uint8_t late = interval > TICK_PERIOD_CYCLES + TICK_LATE_CYCLES ||
                       (interval < TICK_PERIOD_CYCLES - TICK_LATE_CYCLES && !tick_prev_late) ||
                       (wrapped && entry >= tick_prev_entry);
        tick_prev_late = late;
        if (late) {
            SAT_INC16(timing.late);
            miss = 1;
        }
    }
    tick_started = 1;
    tick_prev_entry = entry;
    cli();
    if (miss)
        tick_missed = 1;
    ticks = n;
    tick_busy = 0;
}
