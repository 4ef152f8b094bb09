/*
 * progmem.h - read constant tables that live in flash on the AVR.
 *
 * The ATmega128 has separate flash and RAM address spaces: a table marked
 * FLASH_CONST stays in flash (4 KiB of RAM is too little to copy the
 * parameter metadata there) and must be read with flash_*() below.  On the
 * host the same table is ordinary const data and the readers are plain
 * loads, so the pure modules and their tests share one source.
 *
 * This header is the only place in firmware/logic that looks at __AVR__,
 * and only to choose a memory-space accessor.
 */
#ifndef GYROCART_PROGMEM_H
#define GYROCART_PROGMEM_H

#include <stdint.h>
#include <string.h>

#ifdef __AVR__
#include <avr/pgmspace.h>
#define FLASH_CONST                  const PROGMEM
#define flash_read_u8(p)             pgm_read_byte(p)
#define flash_memcpy(dst, src, n)    memcpy_P((dst), (src), (n))
#else
#define FLASH_CONST                  const
#define flash_read_u8(p)             (*(const uint8_t *)(p))
#define flash_memcpy(dst, src, n)    memcpy((dst), (src), (n))
#endif

#endif
