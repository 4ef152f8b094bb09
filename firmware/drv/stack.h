/*
 * stack.h - stack high-water mark.
 *
 * At start-up (.init3, after the stack pointer is set and before .data/.bss
 * are initialised) the RAM from the end of .noinit (_end) up to the stack
 * pointer is filled with STACK_PAINT.  stack_high_water() counts how much of
 * that paint has been overwritten from the top: the most stack ever used,
 * in bytes (the stack grows down from RAMEND towards _end).
 */
#ifndef GYROCART_STACK_H
#define GYROCART_STACK_H

#include <stdint.h>

#define STACK_PAINT 0xC5u

/* Bytes of stack ever used (a scan of up to the whole free RAM: ~10 cycles
 * per untouched byte; call from the main loop, not from the tick). */
uint16_t stack_high_water(void);

/* Bytes between _end and RAMEND (the room the stack has). */
uint16_t stack_room(void);

#endif
