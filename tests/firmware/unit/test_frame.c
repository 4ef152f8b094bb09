/*
 * test_frame.c - CRC-16 known answers and the frame receiver: shared
 * vectors, random garbage between frames, truncated, oversized and
 * corrupted frames, and a byte-at-a-time fuzz under the sanitizers.
 */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "logic/frame.h"
#include "vectors.h"

/* xorshift32: reproducible pseudo-random bytes */
static uint32_t rng = 12345u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* Frames delivered by feeding a stream: type, seq, len and payload kept. */
struct got {
    int n;
    uint8_t type[512], seq[512], len[512];
    uint8_t payload[512][FRAME_MAX_PAYLOAD];
};

static void take(struct frame_rx *rx, struct got *g)
{
    while (rx->ready) {
        if (g->n < 512) {
            g->type[g->n] = frame_rx_type(rx);
            g->seq[g->n] = frame_rx_seq(rx);
            g->len[g->n] = frame_rx_len(rx);
            memcpy(g->payload[g->n], frame_rx_payload(rx), frame_rx_len(rx));
        }
        g->n++;
        frame_rx_release(rx);
    }
}

static void feed(struct frame_rx *rx, struct got *g, const uint8_t *p, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        if (!frame_rx_can_feed(rx)) {
            CHECK(0, "receiver refuses byte %zu", i);
            return;
        }
        frame_rx_feed(rx, p[i]);
        take(rx, g);
        if (rx->total > FRAME_MAX || rx->cand > rx->total) {
            CHECK(0, "receiver buffer invariant broken");
            return;
        }
    }
}

/* The line goes idle: drain every incomplete candidate. */
static void idle_out(struct frame_rx *rx, struct got *g)
{
    int guard = 0;
    while (rx->total && guard++ < (int)(2 * FRAME_MAX)) {
        frame_rx_idle(rx);
        take(rx, g);
    }
    CHECK_EQ_INT(rx->total, 0, "idle drains the receiver");
}

static uint8_t make(uint8_t *out, uint8_t type, uint8_t seq, uint8_t len)
{
    for (uint8_t i = 0; i < len; i++)
        out[FRAME_HEADER + i] = (uint8_t)rnd();
    return frame_finish(out, type, seq, len);
}

static void test_crc_vectors(void)
{
    FILE *f = VECTORS_OPEN("crc16.txt");
    CHECK(f != 0, "crc16.txt opened");
    if (!f)
        return;
    char line[2048], *fl[4];
    uint8_t data[600];
    int n, count = 0, fails = 0;
    while ((n = vectors_line(f, line, sizeof line, fl, 4)) >= 0) {
        int len = n == 2 ? vectors_hex(fl[0], data, sizeof data) : -1;
        int want;
        if (len < 0 || sscanf(fl[1], "%x", (unsigned *)&want) != 1) {
            CHECK(0, "well-formed crc16.txt line");
            continue;
        }
        /* whole (in pieces of at most 255, frame_crc's limit) and in two
         * halves: frame_crc continues from a running value */
        uint16_t got = 0;
        for (int at = 0; at < len; at += 255)
            got = frame_crc(got, data + at, (uint8_t)(len - at > 255 ? 255 : len - at));
        if (len == 0)
            got = frame_crc(0, data, 0);
        uint16_t split = 0;
        for (int at = 0; at < len; at++)
            split = frame_crc(split, data + at, 1);
        if (got != want || split != want) {
            fails++;
            printf("# crc of %d bytes: got %04x / %04x, want %04x\n", len, got, split, (unsigned)want);
        }
        count++;
    }
    fclose(f);
    CHECK(count >= 8, "%d CRC vectors read", count);
    CHECK_EQ_INT(fails, 0, "every CRC vector matches");
    CHECK_EQ_INT(frame_crc(0, (const uint8_t *)"123456789", 9), 0x31C3, "catalogue check value");
}

static void test_frame_vectors(void)
{
    FILE *f = VECTORS_OPEN("frames.txt");
    CHECK(f != 0, "frames.txt opened");
    if (!f)
        return;
    char line[2048], *fl[5];
    int n, count = 0;
    while ((n = vectors_line(f, line, sizeof line, fl, 5)) >= 0) {
        uint8_t payload[FRAME_MAX], want[FRAME_MAX + 8], out[FRAME_MAX];
        unsigned type, seq;
        int plen = vectors_hex(fl[2], payload, FRAME_MAX_PAYLOAD);
        int flen = vectors_hex(fl[3], want, sizeof want);
        if (n != 4 || sscanf(fl[0], "%x", &type) != 1 || sscanf(fl[1], "%x", &seq) != 1 || plen < 0 || flen < 0) {
            CHECK(0, "well-formed frames.txt line");
            continue;
        }
        memcpy(out + FRAME_HEADER, payload, (size_t)plen);
        uint8_t len = frame_finish(out, (uint8_t)type, (uint8_t)seq, (uint8_t)plen);
        CHECK(len == flen && memcmp(out, want, (size_t)flen) == 0, "encode vector %d (type %02x, %d bytes)", count, type, plen);

        struct frame_rx rx;
        struct got g = {0};
        frame_rx_init(&rx);
        feed(&rx, &g, want, (size_t)flen);
        CHECK(g.n == 1 && g.type[0] == type && g.seq[0] == seq && g.len[0] == plen &&
              memcmp(g.payload[0], payload, (size_t)plen) == 0, "decode vector %d", count);
        count++;
    }
    fclose(f);
    CHECK(count >= 6, "%d frame vectors read", count);
}

static void test_back_to_back(void)
{
    struct frame_rx rx;
    struct got g = {0};
    frame_rx_init(&rx);
    uint8_t f[FRAME_MAX];
    for (int k = 0; k < 100; k++) {
        uint8_t len = make(f, (uint8_t)k, (uint8_t)(k * 7), (uint8_t)(k % (FRAME_MAX_PAYLOAD + 1)));
        feed(&rx, &g, f, len);
    }
    CHECK_EQ_INT(g.n, 100, "100 back-to-back frames all delivered");
    int order = 1;
    for (int k = 0; k < g.n && k < 100; k++)
        order &= g.type[k] == k && g.len[k] == k % (FRAME_MAX_PAYLOAD + 1);
    CHECK(order, "in order, with their lengths");
    CHECK_EQ_INT(rx.crc_errors + rx.frame_errors, 0, "no errors counted on a clean stream");
}

/* Random garbage between frames: every frame is found, in order, exactly once. */
static void test_garbage(void)
{
    static uint8_t stream[200000];
    static uint8_t want_type[400], want_seq[400];
    size_t n = 0;
    int frames = 0;
    uint8_t f[FRAME_MAX];
    while (frames < 400) {
        int glen = (int)(rnd() % 300);
        for (int i = 0; i < glen; i++) {
            uint32_t r = rnd();
            /* plenty of false syncs, with long bogus lengths too */
            uint8_t b = (r & 7) == 0 ? FRAME_SYNC0 : (r & 7) == 1 ? FRAME_SYNC1 : (uint8_t)(r >> 8);
            stream[n++] = b;
        }
        want_type[frames] = (uint8_t)rnd();
        want_seq[frames] = (uint8_t)frames;
        uint8_t len = make(f, want_type[frames], want_seq[frames], (uint8_t)(rnd() % (FRAME_MAX_PAYLOAD + 1)));
        memcpy(stream + n, f, len);
        n += len;
        frames++;
    }
    struct frame_rx rx;
    static struct got g;
    memset(&g, 0, sizeof g);
    frame_rx_init(&rx);
    feed(&rx, &g, stream, n);
    idle_out(&rx, &g);
    CHECK_EQ_INT(g.n, frames, "every frame found in %zu bytes of garbage and frames", n);
    int same = g.n == frames;
    for (int k = 0; same && k < frames; k++)
        same = g.type[k] == want_type[k] && g.seq[k] == want_seq[k];
    CHECK(same, "in order, none invented");
    CHECK(rx.crc_errors > 0 && rx.frame_errors > 0, "garbage counted (crc %u, framing %u)", rx.crc_errors, rx.frame_errors);
}

/* A frame cut short at every length, then a good frame. */
static void test_truncated(void)
{
    uint8_t f[FRAME_MAX], good[FRAME_MAX];
    uint8_t flen = make(f, 0x12, 1, 40);
    uint8_t glen = make(good, 0x34, 2, 5);
    int ok = 0;
    for (uint8_t cut = 1; cut < flen; cut++) {
        struct frame_rx rx;
        struct got g = {0};
        frame_rx_init(&rx);
        feed(&rx, &g, f, cut);
        feed(&rx, &g, good, glen);
        int before_idle = g.n;
        idle_out(&rx, &g);
        if (g.n == 1 && g.type[0] == 0x34 && g.seq[0] == 2 && before_idle <= 1)
            ok++;
        else
            printf("# cut at %u: %d frames\n", cut, g.n);
    }
    CHECK_EQ_INT(ok, flen - 1, "good frame recovered after a frame cut at every length");

    /* without an idle gap the good frame comes out once enough bytes follow */
    struct frame_rx rx;
    struct got g = {0};
    frame_rx_init(&rx);
    feed(&rx, &g, f, 10);                /* announces 40 payload bytes */
    for (int k = 0; k < 10; k++)
        feed(&rx, &g, good, glen);
    CHECK_EQ_INT(g.n, 10, "all 10 frames after a truncated one, no idle needed");
    CHECK_EQ_INT(rx.crc_errors, 1, "the truncated frame cost one CRC error");
}

/* LEN above the maximum: a framing error, and the next frame still arrives. */
static void test_oversized(void)
{
    uint8_t good[FRAME_MAX];
    uint8_t glen = make(good, 0x01, 9, 0);
    int ok = 0;
    for (int len = FRAME_MAX_PAYLOAD + 1; len <= 255; len++) {
        struct frame_rx rx;
        struct got g = {0};
        frame_rx_init(&rx);
        uint8_t head[5] = {FRAME_SYNC0, FRAME_SYNC1, (uint8_t)len, 0x12, 0};
        feed(&rx, &g, head, sizeof head);
        feed(&rx, &g, good, glen);
        ok += g.n == 1 && g.seq[0] == 9 && rx.frame_errors == 1;
    }
    CHECK_EQ_INT(ok, 255 - FRAME_MAX_PAYLOAD, "every oversized LEN rejected at once, next frame delivered");
    uint8_t out[FRAME_MAX + 8];
    CHECK_EQ_INT(frame_finish(out, 1, 1, FRAME_MAX_PAYLOAD + 1), 0, "encoder refuses an oversized payload");
    CHECK_EQ_INT(frame_finish(out, 1, 1, FRAME_MAX_PAYLOAD), FRAME_MAX, "largest frame is FRAME_MAX bytes");
}

/* Both counters saturate: from one below the top, two more errors leave them at 65535. */
static void test_counters_saturate(void)
{
    struct frame_rx rx;
    struct got g = {0};
    frame_rx_init(&rx);
    rx.crc_errors = rx.frame_errors = 0xFFFEu;
    uint8_t f[FRAME_MAX];
    uint8_t flen = make(f, 0x12, 1, 4);
    f[flen - 1] ^= 0x01;                                 /* a wrong CRC */
    uint8_t over[5] = {FRAME_SYNC0, FRAME_SYNC1, FRAME_MAX_PAYLOAD + 1, 0x12, 0};
    for (int k = 0; k < 3; k++) {
        feed(&rx, &g, f, flen);
        feed(&rx, &g, over, sizeof over);
    }
    idle_out(&rx, &g);
    CHECK(rx.crc_errors == 0xFFFFu && rx.frame_errors == 0xFFFFu && g.n == 0,
          "crc_errors and frame_errors stop at 65535 (got %u, %u)", rx.crc_errors, rx.frame_errors);
}

/* Any single flipped bit is caught; the next frame is still delivered. */
static void test_bit_flips(void)
{
    uint8_t f[FRAME_MAX], good[FRAME_MAX];
    uint8_t flen = make(f, 0x11, 3, 20);
    uint8_t glen = make(good, 0x22, 4, 3);
    int caught = 0, recovered = 0, total = 0;
    for (int bit = 16; bit < flen * 8; bit++) {  /* the sync bytes are not protected, by design */
        uint8_t bad[FRAME_MAX];
        memcpy(bad, f, flen);
        bad[bit / 8] ^= (uint8_t)(1u << (bit % 8));
        struct frame_rx rx;
        struct got g = {0};
        frame_rx_init(&rx);
        feed(&rx, &g, bad, flen);
        feed(&rx, &g, good, glen);
        idle_out(&rx, &g);
        caught += !(g.n >= 1 && g.type[0] == 0x11);
        recovered += g.n == 1 && g.type[0] == 0x22;
        total++;
    }
    CHECK_EQ_INT(caught, total, "all %d single-bit errors rejected", total);
    CHECK_EQ_INT(recovered, total, "the following frame delivered each time");
}

/* Pure noise of every kind: never crashes (sanitizers), never stalls. */
static void test_fuzz(void)
{
    struct frame_rx rx;
    static struct got g;
    memset(&g, 0, sizeof g);
    frame_rx_init(&rx);
    for (long i = 0; i < 300000; i++) {
        uint32_t r = rnd();
        uint8_t b = (r & 3) == 0 ? FRAME_SYNC0 : (r & 3) == 1 ? FRAME_SYNC1 : (r & 0x30) ? (uint8_t)(r >> 24) % 100u : (uint8_t)(r >> 8);
        if (!frame_rx_can_feed(&rx)) {
            CHECK(0, "receiver stalled at byte %ld", i);
            return;
        }
        frame_rx_feed(&rx, b);
        take(&rx, &g);
        if ((r >> 20) % 5000u == 0)
            frame_rx_idle(&rx);
    }
    CHECK(1, "300000 noise bytes: %d frames by chance, crc %u, framing %u", g.n, rx.crc_errors, rx.frame_errors);
    CHECK(rx.crc_errors > 100, "noise produced CRC rejections");
}

/*
 * --decode: the stand-in receiver for tests/gyrocart/protocol/test_protocol_cross.py: decode
 * stdin, then drain as an idle line would, and print each frame and the counters.
 */
static int decode_stdin(void)
{
    struct frame_rx rx;
    frame_rx_init(&rx);
    int c;
    for (;;) {
        while (rx.ready) {
            printf("frame %02x %02x ", frame_rx_type(&rx), frame_rx_seq(&rx));
            for (uint8_t i = 0; i < frame_rx_len(&rx); i++)
                printf("%02x", frame_rx_payload(&rx)[i]);
            printf("%s\n", frame_rx_len(&rx) ? "" : "-");
            frame_rx_release(&rx);
        }
        if ((c = getchar()) != EOF)
            frame_rx_feed(&rx, (uint8_t)c);
        else if (rx.total)
            frame_rx_idle(&rx);
        else
            break;
    }
    printf("counters %u %u\n", rx.crc_errors, rx.frame_errors);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc >= 2 && strcmp(argv[1], "--decode") == 0)
        return decode_stdin();
    test_crc_vectors();
    test_frame_vectors();
    test_back_to_back();
    test_garbage();
    test_truncated();
    test_oversized();
    test_counters_saturate();
    test_bit_flips();
    test_fuzz();
    return check_done();
}
