#include <avr/io.h>

#include "board.h"
#include "tach.h"

static uint8_t tach_last;

void tach_init(void)
{
    BOARD_DDR(PIN_WHEEL_TACH) &= (uint8_t)~BOARD_MASK(PIN_WHEEL_TACH);
    /* Normal mode, clock from T2 on the rising edge (CS22:0 = 111), no
     * interrupts: the tick reads TCNT2. */
    TCCR2 = 0;
    TCNT2 = 0;
    tach_last = 0;
    TCCR2 = (uint8_t)((1 << CS22) | (1 << CS21) | (1 << CS20));
}

uint8_t tach_raw(void)
{
    return TCNT2;
}

uint8_t tach_edges_since_last(void)
{
    uint8_t now = TCNT2;
    uint8_t d = (uint8_t)(now - tach_last);
    tach_last = now;
    return d;
}
