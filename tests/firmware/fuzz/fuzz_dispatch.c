/*
 * fuzz_dispatch.c - libFuzzer target: frames with a valid CRC around fuzzed
 * payloads into the command dispatcher (firmware/logic/proto.c with params,
 * storage and frame), built with ASan and UBSan.
 *
 * Input: records {type, len, flags, payload[len % 97]}; each becomes one
 * request frame (seq counting up), sent alone, then control ticks run until
 * its reply.  flags: bits 0-1 EEPROM write delay in ticks, bit 2 a tight
 * transmit ring (8 bytes free) for the first ticks, bits 3-4 extra ticks (x4).
 * Oracles, beyond the sanitizers:
 *   - a request type 0x00..0x3F gets exactly one reply (type | 0x80, its seq)
 *     within the wait, others none; every byte sent decodes as a clean frame;
 *   - the parameters in force change only on an OK reply to PARAM_SET,
 *     PARAM_LOAD or PARAM_DEFAULTS, and are always all in range;
 *   - after the last record a HELLO is answered (the dispatcher still works).
 */
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fakes.h"
#include "logic/frame.h"
#include "logic/params.h"
#include "logic/proto.h"

#define WAIT_TICKS 3000     /* a save of the whole record with 3-tick writes fits */

static uint8_t txbuf[1 << 20];
static struct frame_rx out_rx;
static uint32_t tick;
static int replies, broken;
static uint8_t last_status, want_type, want_seq;

static void fail(const char *why)
{
    fprintf(stderr, "ORACLE: %s\n", why);
    abort();
}

static void collect(void)
{
    size_t n = fake_hal_tx_take(txbuf, sizeof txbuf);
    for (size_t i = 0; i < n; i++) {
        uint8_t ready = frame_rx_feed(&out_rx, txbuf[i]);
        while (ready) {
            uint8_t t = frame_rx_type(&out_rx);
            if (t >= MSG_REPLY && t < MSG_TELEMETRY) {
                if (t != (want_type | MSG_REPLY) || frame_rx_seq(&out_rx) != want_seq)
                    fail("reply to a request not pending");
                if (frame_rx_len(&out_rx) < 1)
                    fail("reply without a status");
                last_status = frame_rx_payload(&out_rx)[0];
                replies++;
            }
            ready = frame_rx_release(&out_rx);
        }
    }
    broken = out_rx.crc_errors + out_rx.frame_errors;
    if (broken)
        fail("the dispatcher sent a broken frame");
}

static void run_tick(void)
{
    tick++;
    fake_hal_tick();
    params_commit_pending();
    proto_poll(tick);
    collect();
}

static int same(const struct params *a, const struct params *b)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        if (params_get(a, id) != params_get(b, id))
            return 0;
    return 1;
}

static void request(uint8_t type, uint8_t seq, const uint8_t *payload, uint8_t len, uint8_t flags)
{
    uint8_t f[FRAME_MAX];
    if (len)
        memcpy(f + FRAME_HEADER, payload, len);
    uint8_t n = frame_finish(f, type, seq, len);
    struct params before = params_live;

    fake_hal.ee_write_ticks = flags & 3;
    want_type = type;
    want_seq = seq;
    replies = 0;
    fake_hal_rx(f, n);
    int expect = type <= MSG_REQUEST_LAST;
    unsigned tight = (flags & 4) ? 20 : 0;
    /* a request: until its reply (a save takes up to ~300 ticks); anything else: a
     * few ticks, in which a reply would have come (requests are answered in 1-3) */
    int wait = expect ? WAIT_TICKS : 10;
    int t;
    for (t = 0; t < wait && replies == 0; t++) {
        fake_hal.tx_room = (unsigned)t < tight ? 8 : 128;
        run_tick();
    }
    fake_hal.tx_room = 128;
    for (int k = 0; k < 1 + ((flags >> 3) & 3) * 4; k++)
        run_tick();                     /* anything else it might still send */
    if (replies != expect)
        fail(expect ? "request not answered exactly once" : "answer to a non-request");
    if (!params_all_in_range(&params_live))
        fail("a parameter in force is out of range");
    if (!same(&before, &params_live)) {
        int allowed = type == MSG_PARAM_SET || type == MSG_PARAM_LOAD || type == MSG_PARAM_DEFAULTS;
        if (!allowed || last_status != ST_OK)
            fail("parameters changed without a valid request");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fakes_reset();
    frame_rx_init(&out_rx);
    tick = 0;
    fake_app_boot();
    want_type = 0xFF;                   /* nothing pending: only BOOT/telemetry may come */
    run_tick();
    uint8_t seq = 0;
    size_t i = 0;
    int records = 0;
    while (i + 3 <= size && records < 32) {
        uint8_t type = data[i], len = (uint8_t)(data[i + 1] % (FRAME_MAX_PAYLOAD + 1u)), flags = data[i + 2];
        i += 3;
        if (len > size - i)
            len = (uint8_t)(size - i);
        request(type, ++seq, data + i, len, flags);
        i += len;
        records++;
    }
    request(MSG_HELLO, ++seq, 0, 0, 0);
    if (last_status != ST_OK)
        fail("HELLO after the fuzzed requests not OK");
    return 0;
}
