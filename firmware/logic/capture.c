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
    if (decimate == 0 || records == 0 || records > c->st.capacity)
        return ST_E_BAD_VALUE;
    const int16_t **d = c->src;     /* used only while RUNNING: free to fill now */
    uint16_t need = 0;              /* values: records per channel (<= 8 x capacity: no overflow) */
    for (uint8_t m = mask; m; m >>= 1, all++)
        if (m & 1u) {
            *d++ = *all;
            need += records;
        }
    if (need > c->st.capacity)
        return ST_E_BAD_VALUE;
    c->st.mask = mask;
    c->nch = (uint8_t)(d - c->src);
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
     * the few cycles between two reads, so two that agree are of one moment */
    const volatile struct msg_capture_status *v = &c->st;
    uint16_t n;
    uint32_t t;
    uint8_t st;
    do {
        st = v->state;
        n = v->count;
        t = v->first_tick;
    } while (st != v->state || n != v->count || t != v->first_tick);
    *s = c->st;
    s->state = st;
    s->count = n;
    s->first_tick = t;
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
