#include <avr/io.h>
#include <util/atomic.h>

#include "cycles.h"

void cycles_init(void)
{
    TCCR3B = 0;
    TCCR3A = 0;            /* normal mode, no outputs (OC3x pins are encoder inputs) */
    TCNT3 = 0;
    TCCR3B = (1 << CS30);  /* clk/1 */
}

uint16_t cycles_now(void)
{
    return TCNT3;
}

uint16_t cycles_now_atomic(void)
{
    uint16_t t;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { t = TCNT3; }
    return t;
}
