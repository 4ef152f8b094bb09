/*
 * frame.h - framing of the host link: encode a frame, and a receiver that
 * finds frames in a byte stream and resynchronizes after garbage.
 *
 * Layout (docs/protocol.md): A5 5A LEN TYPE SEQ PAYLOAD[LEN] CRC_lo CRC_hi,
 * CRC-16/XMODEM over LEN..PAYLOAD.  Pure C99, main-loop context only.
 */
#ifndef GYROCART_FRAME_H
#define GYROCART_FRAME_H

#include <stdint.h>

#define FRAME_SYNC0         0xA5u
#define FRAME_SYNC1         0x5Au
#define FRAME_HEADER        5u      /* SYNC0 SYNC1 LEN TYPE SEQ */
#define FRAME_OVERHEAD      7u      /* header + CRC */
#define FRAME_MAX_PAYLOAD   96u
#define FRAME_MAX           (FRAME_MAX_PAYLOAD + FRAME_OVERHEAD)

/* CRC-16/XMODEM of n bytes, continuing from crc (start with 0). */
uint16_t frame_crc(uint16_t crc, const uint8_t *p, uint8_t n);

/*
 * Build a frame in out[0..FRAME_MAX) whose payload (len bytes) the caller
 * has already written at out + FRAME_HEADER: fills the header and the CRC.
 * Returns the frame's total length (len + FRAME_OVERHEAD), or 0 if len is
 * over FRAME_MAX_PAYLOAD (nothing written).
 */
uint8_t frame_finish(uint8_t *out, uint8_t type, uint8_t seq, uint8_t len);

/*
 * The receiver.  buf[0..cand) is the candidate being examined, starting at
 * a sync byte; buf[cand..total) are bytes received but not yet examined
 * (left over after a rejected candidate or after a complete frame).
 */
struct frame_rx {
    uint8_t buf[FRAME_MAX];
    uint8_t cand;
    uint8_t total;
    uint8_t ready;          /* a complete frame is at buf[0..cand) */
    uint16_t crc;           /* running CRC of the candidate */
    uint16_t crc_errors;    /* saturating counters */
    uint16_t frame_errors;
};

void frame_rx_init(struct frame_rx *rx);

/*
 * Offer one received byte.  Allowed only when frame_rx_can_feed() is true
 * (no frame ready and no byte waiting to be examined).  Returns 1 if a
 * complete frame is now ready.
 */
uint8_t frame_rx_can_feed(const struct frame_rx *rx);
uint8_t frame_rx_feed(struct frame_rx *rx, uint8_t byte);

/*
 * Drop the ready frame (after handling it) and examine the bytes that came
 * after it.  Returns 1 if another frame is ready.
 */
uint8_t frame_rx_release(struct frame_rx *rx);

/*
 * The line has been idle while a candidate is incomplete (a truncated
 * frame): reject the candidate (a framing error) and examine the bytes after
 * its first one.  No-op if nothing is pending.  Returns 1 if a frame is ready.
 */
uint8_t frame_rx_idle(struct frame_rx *rx);

/* The ready frame's fields (valid only while rx->ready). */
static inline uint8_t frame_rx_len(const struct frame_rx *rx) { return rx->buf[2]; }
static inline uint8_t frame_rx_type(const struct frame_rx *rx) { return rx->buf[3]; }
static inline uint8_t frame_rx_seq(const struct frame_rx *rx) { return rx->buf[4]; }
static inline const uint8_t *frame_rx_payload(const struct frame_rx *rx) { return rx->buf + FRAME_HEADER; }
/* The ready frame's CRC as received (identifies a retried request). */
static inline uint16_t frame_rx_crc(const struct frame_rx *rx) { return rx->crc; }

#endif
