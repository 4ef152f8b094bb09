/*
 * tick_probe.c - a tiny AVR program with a known tick for the cycle tracer's test
 * (tests/system/bench/test_tracer.py): Timer0 CTC at 1 kHz as the firmware's tick,
 * an ISR that writes OCR1A and TCCR1A at a fixed point and calls control_tick(),
 * which calls burn() for DELAY cycles.  Built twice with different DELAYs, the tracer must see
 * exactly the difference in the ISR's and the function's cycles, and no jitter.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#ifndef DELAY
#define DELAY 100
#endif

volatile uint8_t sink;

__attribute__((noinline)) void burn(void)
{
    __builtin_avr_delay_cycles(DELAY);
}

/* the tracer is told that control_tick's own instructions are "the law": the cycles
 * of burn(), which it calls, must count to the law too */
__attribute__((noinline)) void control_tick(void)
{
    burn();
    sink++;
}

ISR(TIMER0_COMP_vect)
{
    OCR1A = 123;
    TCCR1A = (1 << WGM11);
    control_tick();
}

int main(void)
{
    TCCR1B = (1 << WGM13) | (1 << WGM12) | (1 << CS10);
    ICR1 = 799;
    TCCR0 = (1 << WGM01) | (1 << CS02);
    OCR0 = 249;
    TIMSK |= (1 << OCIE0);
    sei();
    set_sleep_mode(SLEEP_MODE_IDLE);
    for (;;)
        sleep_mode();
}
