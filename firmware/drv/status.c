#include <avr/io.h>

#include "board.h"
#include "status.h"

void status_init(void)
{
    BOARD_DDR(PIN_GIMBAL_THERMAL) &= (uint8_t)~BOARD_MASK(PIN_GIMBAL_THERMAL);
    BOARD_DDR(PIN_WHEEL_THERMAL) &= (uint8_t)~BOARD_MASK(PIN_WHEEL_THERMAL);
    BOARD_PORT(PIN_GIMBAL_THERMAL) |= BOARD_MASK(PIN_GIMBAL_THERMAL);   /* pull-up */
    BOARD_PORT(PIN_WHEEL_THERMAL) |= BOARD_MASK(PIN_WHEEL_THERMAL);

    BOARD_PORT(PIN_STATUS_LED) &= (uint8_t)~BOARD_MASK(PIN_STATUS_LED);
    BOARD_DDR(PIN_STATUS_LED) |= BOARD_MASK(PIN_STATUS_LED);
}

uint8_t thermal_flags(void)
{
    uint8_t f = 0;
    if (!(BOARD_PINREG(PIN_GIMBAL_THERMAL) & BOARD_MASK(PIN_GIMBAL_THERMAL)))
        f |= THERMAL_GIMBAL;
    if (!(BOARD_PINREG(PIN_WHEEL_THERMAL) & BOARD_MASK(PIN_WHEEL_THERMAL)))
        f |= THERMAL_WHEEL;
    return f;
}

void led_set(uint8_t on)
{
    if (on)
        BOARD_PORT(PIN_STATUS_LED) |= BOARD_MASK(PIN_STATUS_LED);
    else
        BOARD_PORT(PIN_STATUS_LED) &= (uint8_t)~BOARD_MASK(PIN_STATUS_LED);
}

void led_toggle(void)
{
    BOARD_PORT(PIN_STATUS_LED) ^= BOARD_MASK(PIN_STATUS_LED);
}
