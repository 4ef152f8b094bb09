#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "config.h"
#include "tick.h"

static volatile uint32_t ticks;

void tick_init(void)
{
    /* CTC mode (WGM01), clk/64 (CS02:0 = 100 on the mega128's Timer0). */
    TCCR0 = 0;
    TCNT0 = 0;
    OCR0 = TICK_OCR0;
    TCCR0 = (1 << WGM01) | (1 << CS02);
    TIFR = (1 << OCF0);
    TIMSK |= (1 << OCIE0);
}

uint32_t tick_count(void)
{
    uint32_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = ticks; }
    return t;
}

ISR(TIMER0_COMP_vect)
{
    ticks++;
}
