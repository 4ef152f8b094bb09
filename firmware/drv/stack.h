/*
 * stack.h - stack high-water mark, and the free RAM below the stack.
 *
 * RAM above the static data (_end, after .bss and .noinit): the capture
 * buffer (spare_ram()), then the top STACK_RESERVE bytes (config.h), which
 * the stack keeps for itself; the stack grows down from RAMEND.
 * At start-up (.init3, after the stack pointer is set and before .data/.bss
 * are initialised) the RAM from _end up to the stack pointer is filled with
 * STACK_PAINT.  stack_high_water() counts how much of the stack's reserve
 * that paint has been overwritten in from the top: the most stack ever used,
 * in bytes; a capture writes below the reserve and does not count.
 */
#ifndef GYROCART_STACK_H
#define GYROCART_STACK_H

#include <stdint.h>

#define STACK_PAINT 0xC5u

/* Bytes of stack ever used (a scan of up to the whole reserve: ~10 cycles
 * per untouched byte; call from the main loop, not from the tick). */
uint16_t stack_high_water(void);

/* Bytes the stack has: STACK_RESERVE. */
uint16_t stack_room(void);

/* The RAM between the static data and the stack's reserve: its start, and
 * its size in *bytes. */
void *spare_ram(uint16_t *bytes);

#endif
