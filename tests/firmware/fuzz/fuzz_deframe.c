/*
 * fuzz_deframe.c - libFuzzer target: raw byte streams into the frame
 * receiver (firmware/logic/frame.c), built with ASan and UBSan.
 *
 * Input: first byte = how often the line goes idle (0: never, else every
 * n-th byte), the rest = bytes on the line.  Oracles, beyond the sanitizers:
 *   - every frame delivered has LEN <= FRAME_MAX_PAYLOAD and a correct CRC;
 *   - every frame delivered is a run of input bytes, in order, not
 *     overlapping the previous one (nothing invented, nothing reordered);
 *   - a valid frame sent after any garbage is delivered once the line has
 *     been idle (the receiver always resynchronizes: "the next valid command
 *     is answered").
 */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "logic/frame.h"

static const uint8_t *in;
static size_t in_len, next_start;     /* frames must start at or after next_start */
static int probe_seen;
static uint8_t probe[FRAME_MAX];
static uint8_t probe_len;

static void fail(const char *why)
{
    fprintf(stderr, "ORACLE: %s\n", why);
    abort();
}

static void on_frame(const struct frame_rx *rx)
{
    uint8_t len = frame_rx_len(rx);
    size_t n = (size_t)len + FRAME_OVERHEAD;
    if (len > FRAME_MAX_PAYLOAD || rx->cand != n)
        fail("bad length");
    uint16_t crc = frame_crc(0, rx->buf + 2, (uint8_t)(len + 3));
    if ((uint16_t)(rx->buf[n - 2] | (rx->buf[n - 1] << 8)) != crc)
        fail("bad crc delivered");
    if (probe_len && n == probe_len && memcmp(rx->buf, probe, n) == 0)
        probe_seen++;
    /* find it in the input, at or after the end of the previous frame */
    for (size_t i = next_start; i + n <= in_len; i++)
        if (memcmp(in + i, rx->buf, n) == 0) {
            next_start = i + n;
            return;
        }
    fail("frame not in the input");
}

static void drain(struct frame_rx *rx, uint8_t ready)
{
    while (ready) {
        on_frame(rx);
        ready = frame_rx_release(rx);
    }
}

static void feed_all(struct frame_rx *rx, const uint8_t *p, size_t n, unsigned idle_every)
{
    for (size_t i = 0; i < n; i++) {
        /* the integration feeds only when allowed; otherwise it handles frames first */
        while (!frame_rx_can_feed(rx))
            drain(rx, rx->ready ? 1 : frame_rx_idle(rx));
        drain(rx, frame_rx_feed(rx, p[i]));
        if (idle_every && (i + 1) % idle_every == 0)
            drain(rx, frame_rx_idle(rx));
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t line[1 << 16];
    if (size < 1 || size > sizeof line - FRAME_MAX)
        return 0;
    unsigned idle_every = data[0];
    size_t n = size - 1;
    memcpy(line, data + 1, n);

    /* the probe: a valid STATUS-like request after the garbage */
    probe[FRAME_HEADER] = 0x42;
    probe_len = frame_finish(probe, 0x02, 0x77, 1);
    memcpy(line + n, probe, probe_len);

    in = line;
    in_len = n + probe_len;
    next_start = 0;
    probe_seen = 0;

    struct frame_rx rx;
    frame_rx_init(&rx);
    feed_all(&rx, line, n, idle_every);
    /* the line goes idle after the garbage (a host times out and retries) */
    for (unsigned k = 0; k < FRAME_MAX + 2u; k++)
        drain(&rx, frame_rx_idle(&rx));
    probe_seen = 0;                     /* the garbage may hold copies of the probe */
    feed_all(&rx, probe, probe_len, 0);
    for (unsigned k = 0; k < FRAME_MAX + 2u && !probe_seen; k++)
        drain(&rx, frame_rx_idle(&rx));
    if (probe_seen != 1)
        fail("valid frame after garbage and idle not delivered exactly once");
    if (rx.total > FRAME_MAX || rx.cand > rx.total)
        fail("receiver state out of bounds");
    return 0;
}
