/*
 * ring.h - a byte ring buffer for one producer and one consumer.
 *
 * Pure C99 (host-tested).  Used by the UART driver between its interrupts
 * and the main loop: the producer only writes `head`, the consumer only
 * writes `tail`, both are single bytes, so on the AVR each side sees the
 * other's index change atomically and neither needs to disable interrupts.
 * The indices run freely modulo 256 and are masked into the buffer, so the
 * size must be a power of two from 1 to 128 (count = head - tail fits a byte).
 */
#ifndef GYROCART_RING_H
#define GYROCART_RING_H

#include <stdbool.h>
#include <stdint.h>

struct ring {
    volatile uint8_t *buf;
    volatile uint8_t head;   /* next slot to write; written by the producer only */
    volatile uint8_t tail;   /* next slot to read; written by the consumer only */
    uint8_t mask;            /* size - 1 */
};

/* size: a power of two, 1..128.  Returns false (and leaves r unusable) otherwise. */
bool ring_init(struct ring *r, volatile uint8_t *buf, uint8_t size);

/* Producer side.  Returns false when full (the byte is not stored). */
bool ring_put(struct ring *r, uint8_t byte);

/* Consumer side.  Returns the oldest byte, or -1 when empty. */
int16_t ring_get(struct ring *r);

/* Consumer side: look at the oldest byte without removing it; -1 when empty. */
int16_t ring_peek(const struct ring *r);

uint8_t ring_count(const struct ring *r);   /* bytes stored */
uint8_t ring_space(const struct ring *r);   /* bytes that can still be put */

/* Consumer side: drop everything stored. */
void ring_flush(struct ring *r);

#endif
