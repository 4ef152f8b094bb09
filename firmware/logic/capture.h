/*
 * capture.h - record chosen channels at the control tick rate into a RAM
 * buffer, for identification; read back after the experiment (docs/protocol.md,
 * CAPTURE, CAPTURE_STATUS, CAPTURE_READ).  Pure C99, host-tested
 * (tests/firmware/unit/test_capture.c).
 *
 * Why a buffer and not faster telemetry: docs/protocol.md, "Capture".
 *
 * The channels are the fields of msg_table.h's `capture_record`, in mask bit
 * order; the integration hands capture_start() a pointer to each one's i16
 * source, read in the tick.  A record is the chosen channels' values of one
 * tick, stored back to back in the buffer; one every `decimate` ticks.
 *
 * Contexts: capture_start(), capture_stop() and capture_read() run in the
 * main loop, capture_tick() in the control interrupt, which the main loop
 * cannot interrupt.  capture_start() sets everything up while the state is
 * not RUNNING and writes the state last, so a tick sees either no capture or
 * all of it; the tick changes count, first_tick and state, so
 * capture_status() reads them until two reads agree.  Nothing here holds the
 * tick off: a capture never delays a tick (its snapshot would move).  The
 * buffer is read only once the capture is DONE: the tick no longer writes
 * it then.
 */
#ifndef GYROCART_CAPTURE_H
#define GYROCART_CAPTURE_H

#include <stdint.h>

#include "logic/msg.h"
#include "logic/mul16.h"      /* TICK_INLINE */

#define CAP_NCH (MSG_SIZE_capture_record / 2)      /* channels: all i16 */

enum cap_state { CAP_IDLE = 0, CAP_RUNNING = 1, CAP_DONE = 2 };

struct capture {
    /* what CAPTURE_STATUS reports, as it reports it (status not used here) */
    struct msg_capture_status st;
    uint8_t nch;                 /* channels per record */
    uint8_t phase;               /* ticks until the next record */
    int16_t *w;                  /* next value to write */
    int16_t *buf;
    const int16_t *src[CAP_NCH]; /* the chosen channels' sources, in mask order */
};

/* The buffer: `values` i16 at `buf`; `c` was zeroed (static storage). */
void capture_init(struct capture *c, int16_t *buf, uint16_t values);

/* Start a capture of `records` records of the channels in `mask` (bit k:
 * channel k, whose source is all[k]), one every `decimate` ticks, from the
 * next tick on (first_tick: that tick's number, once recorded); or, with mask 0, stop a
 * running one (DONE with the records taken so far).  Returns the protocol's
 * status (proto.h): ST_OK, ST_E_BUSY for a start while one runs (stop it
 * first), ST_E_BAD_VALUE for decimate 0, records 0 or more than the buffer
 * holds; a refusal changes nothing. */
uint8_t capture_start(struct capture *c, uint8_t mask, uint8_t decimate, uint16_t records,
                      const int16_t *const all[CAP_NCH]);

/* End a running capture now (what capture_start() does with mask 0). */
void capture_stop(struct capture *c);

/* The CAPTURE_STATUS fields but status, consistent (main loop). */
void capture_status(const struct capture *c, struct msg_capture_status *s);

/* Copy up to `max` values from index `first` on to `out` (bytes: a reply's
 * payload need not be aligned; main loop, not while RUNNING); returns how
 * many (0 if first is at or beyond the values taken). */
uint8_t capture_read(const struct capture *c, uint16_t first, uint8_t *out, uint8_t max);

/* Every tick while st.state == CAP_RUNNING (the caller checks: the check is
 * all an idle tick pays), `tick` the tick's number.  No division, no call. */
TICK_INLINE void capture_tick(struct capture *c, uint32_t tick)
{
    if (c->phase) {
        c->phase--;
        return;
    }
    c->phase = (uint8_t)(c->st.decimate - 1u);
    if (c->st.count == 0)
        c->st.first_tick = tick;
    int16_t *w = c->w;
    const int16_t *const *s = c->src;
    for (uint8_t k = c->nch; k; k--)
        *w++ = **s++;
    c->w = w;
    if (++c->st.count == c->st.records)
        c->st.state = CAP_DONE;
}

#endif
