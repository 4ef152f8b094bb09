#include "logic/capture.h"

#include <string.h>

#include "logic/proto.h"

void capture_init(struct capture *c, int16_t *buf, uint16_t values)
{
    c->buf = buf;
    c->st.capacity = values;
}

void capture_stop(struct capture *c)
{
    if (c->st.state == CAP_RUNNING)
        c->st.state = CAP_DONE;
}

uint8_t capture_start(struct capture *c, uint8_t mask, uint8_t decimate, uint16_t records,
                      const int16_t *const all[CAP_NCH])
{
    if (!mask) {
        capture_stop(c);
        return ST_OK;
    }
    if (c->st.state == CAP_RUNNING)
        return ST_E_BUSY;
    const int16_t **d = c->src;     /* used only while RUNNING: free to fill now */
    for (uint8_t m = mask; m; m >>= 1, all++)
        if (m & 1u)
            *d++ = *all;
    uint8_t n = (uint8_t)(d - c->src);
    if (decimate == 0 || records == 0 || (uint32_t)records * n > c->st.capacity)
        return ST_E_BAD_VALUE;
    c->st.mask = mask;
    c->nch = n;
    c->st.decimate = decimate;
    c->phase = 0;                   /* the next tick records */
    c->st.records = records;
    c->st.count = 0;
    c->st.first_tick = 0;
    c->w = c->buf;
    /* last, and not before the rest (the barrier): a tick sees all of the above or nothing */
    __asm__ __volatile__("" ::: "memory");
    c->st.state = CAP_RUNNING;
    return ST_OK;
}

void capture_status(const struct capture *c, struct msg_capture_status *s)
{
    /* the tick changes count, first_tick and state; it comes at most once in
     * the few cycles between two reads, so two copies that agree are of one
     * moment */
    const volatile uint8_t *v = (const volatile uint8_t *)&c->st;
    uint8_t *d = (uint8_t *)s, k;
    do {
        for (k = 0; k < sizeof *s; k++)
            d[k] = v[k];
        for (k = 0; k < sizeof *s && d[k] == v[k]; k++)
            ;
    } while (k < sizeof *s);
}

uint8_t capture_read(const struct capture *c, uint16_t first, uint8_t *out, uint8_t max)
{
    uint16_t have = (uint16_t)(c->st.count * c->nch);
    if (first >= have)
        return 0;
    uint16_t n = (uint16_t)(have - first);
    if (n > max)
        n = max;
    memcpy(out, c->buf + first, 2u * n);
    return (uint8_t)n;
}
