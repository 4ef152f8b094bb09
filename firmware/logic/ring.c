#include "logic/ring.h"

bool ring_init(struct ring *r, volatile uint8_t *buf, uint8_t size)
{
    r->buf = buf;
    r->head = 0;
    r->tail = 0;
    if (size == 0u || size > 128u || (size & (uint8_t)(size - 1u)) != 0u) {
        r->mask = 0;
        r->buf = 0;
        return false;
    }
    r->mask = (uint8_t)(size - 1u);
    return true;
}

uint8_t ring_count(const struct ring *r)
{
    return (uint8_t)(r->head - r->tail);
}

uint8_t ring_space(const struct ring *r)
{
    if (!r->buf)
        return 0;
    return (uint8_t)(r->mask + 1u - ring_count(r));
}

bool ring_put(struct ring *r, uint8_t byte)
{
    uint8_t h = r->head;
    if (ring_space(r) == 0u)
        return false;
    r->buf[h & r->mask] = byte;
    /* The store of the byte (volatile) is ordered before the index update. */
    r->head = (uint8_t)(h + 1u);
    return true;
}

int16_t ring_peek(const struct ring *r)
{
    if (ring_count(r) == 0u)
        return -1;
    return r->buf[r->tail & r->mask];
}

int16_t ring_get(struct ring *r)
{
    uint8_t t = r->tail;
    if ((uint8_t)(r->head - t) == 0u)
        return -1;
    uint8_t b = r->buf[t & r->mask];
    r->tail = (uint8_t)(t + 1u);
    return b;
}

void ring_flush(struct ring *r)
{
    r->tail = r->head;
}
