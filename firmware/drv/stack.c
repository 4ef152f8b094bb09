#include <avr/io.h>

#include "config.h"
#include "stack.h"

extern uint8_t _end;       /* first byte after .bss and .noinit (linker script) */

/* Runs in .init3: no prologue, no stack frame, plain registers only. r1 is
 * already 0 and SP set by .init2.  Written in assembly so the compiler cannot
 * decide to use the stack it is painting. */
void stack_paint(void) __attribute__((naked, used, section(".init3")));
void stack_paint(void)
{
    __asm__ volatile(
        "    ldi r30, lo8(_end)      \n"
        "    ldi r31, hi8(_end)      \n"
        "    ldi r24, %[paint]       \n"
        "    in  r26, __SP_L__       \n"
        "    in  r27, __SP_H__       \n"
        "1:  cp  r30, r26            \n"
        "    cpc r31, r27            \n"
        "    brsh 2f                 \n"
        "    st  Z+, r24             \n"
        "    rjmp 1b                 \n"
        "2:                          \n"
        :
        : [paint] "M"(STACK_PAINT)
        : "r24", "r26", "r27", "r30", "r31", "memory");
}

/* The stack's lowest byte: below it, the spare RAM. */
#define STACK_FLOOR ((const uint8_t *)(RAMEND + 1u - STACK_RESERVE))

uint16_t stack_room(void)
{
    return STACK_RESERVE;
}

void *spare_ram(uint16_t *bytes)
{
    uint16_t end = (uint16_t)&_end, floor = (uint16_t)STACK_FLOOR;
    *bytes = end < floor ? (uint16_t)(floor - end) : 0u;   /* none if the static data reach the reserve */
    return &_end;
}

uint16_t stack_high_water(void)
{
    const uint8_t *p = STACK_FLOOR;
    while (p <= (const uint8_t *)RAMEND && *p == STACK_PAINT)
        p++;
    return (uint16_t)(RAMEND + 1u - (uint16_t)p);
}
