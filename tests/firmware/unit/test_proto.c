/*
 * test_proto.c - the dispatcher end to end with fake UART rings, fake
 * control state and a fake EEPROM: every request type, validation of sets
 * as a whole, commit at a tick boundary, deferred acknowledgements, retries,
 * saves running while requests are answered, telemetry, back-pressure,
 * garbage and truncated input, and a fuzz run under the sanitizers.
 *
 * Run with --device [TICKS [EEPROM_FILE]], it is instead a stand-in device
 * for the cross-language test (tests/gyrocart/protocol/test_protocol_cross.py): request
 * bytes on stdin (from a blank EEPROM), reply bytes on stdout, TICKS control
 * ticks simulated, and the EEPROM image written to EEPROM_FILE at the end.
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "fake_hal.h"
#include "fake_proto_ops.h"
#include "logic/frame.h"
#include "logic/motortest.h"
#include "logic/params.h"
#include "logic/proto.h"
#include "logic/storage.h"
#include "logic/supervisor.h"

/* ---- fakes: the link and the EEPROM are fake_hal's, the control side fake_app's */

/* Synthetic channels, each a function of the tick. */
static void telemetry_channels(struct msg_telemetry *t)
{
    t->phi = (int16_t)(t->tick * 3u - 500u);
    t->alpha = (int16_t)-(int32_t)t->tick;
    t->phi_rate_q8 = 256;
    t->alpha_rate_q8 = -256;
    t->command = -799;
    t->wheel_rpm = 5000;
    t->faults = 0x8001;
    t->cycles = 1234;
}

/* A breach of hal.h's contract (e.g. more bytes queued than the free space). */
static void breach(const char *what, unsigned long value)
{
    CHECK(0, "%s: %lu", what, value);
}

static void fakes_init(void)
{
    fake_hal_reset();
    fake_hal_breach = breach;
    fake_app_reset();
    fake_app.state = 3;
    fake_app.arm_to = 4;
    fake_app.disarm_to = 3;
    fake_app.telemetry = telemetry_channels;
    struct msg_status *s = &fake_app.status;
    s->faults = 0x0140;   /* bits 6 and 8: the code reported is 7 */
    s->tilt_ref = 1;
    s->reset_cause = 0x08;
    s->uart_frame_errors = 11;
    s->uart_overruns = 12;
    s->encoder_errors = 13;
    s->deadline_misses = 14;
    for (int k = 0; k < 5; k++)
        s->resets[k] = (uint16_t)(100 + k);
    s->stack_free = 1500;
    fake_app.identity.build_id = 0xDEADBEEFu;
    strcpy(fake_app.identity.version, "v1.2-3-gabcdef0-dirty");
    strcpy(fake_app.identity.mcu, "atmega128");
}

/* ---- helpers -------------------------------------------------------------- */
static void send_raw(const uint8_t *p, size_t n)
{
    memcpy(fake_hal.rx + fake_hal.rx_head, p, n);
    fake_hal.rx_head += n;
}

static void send(uint8_t type, uint8_t seq, const uint8_t *payload, uint8_t len)
{
    uint8_t f[FRAME_MAX];
    if (len)
        memcpy(f + FRAME_HEADER, payload, len);
    send_raw(f, frame_finish(f, type, seq, len));
}

/* One control tick: the interrupt commits, then the main loop polls. */
static void run(int ticks)
{
    while (ticks-- > 0) {
        params_commit_pending();
        fake_hal_tick();
        proto_poll(fake_hal.ticks);
    }
}

/* Poll without a tick in between (the interrupt does not run). */
static void poll_only(int n)
{
    while (n-- > 0)
        proto_poll(fake_hal.ticks);
}

struct reply {
    uint8_t type, seq, len;
    uint8_t p[FRAME_MAX_PAYLOAD];
};
static struct reply got[4096];
static int ngot;
static unsigned out_errors;

/* Decode everything transmitted since the last call. */
static int collect(void)
{
    struct frame_rx rx;
    frame_rx_init(&rx);
    ngot = 0;
    for (size_t i = 0; i < fake_hal.tx_n; i++) {
        frame_rx_feed(&rx, fake_hal.tx[i]);
        while (rx.ready) {
            if (ngot < 4096) {
                got[ngot].type = frame_rx_type(&rx);
                got[ngot].seq = frame_rx_seq(&rx);
                got[ngot].len = frame_rx_len(&rx);
                memcpy(got[ngot].p, frame_rx_payload(&rx), frame_rx_len(&rx));
            }
            ngot++;
            frame_rx_release(&rx);
        }
    }
    out_errors = rx.crc_errors + rx.frame_errors + rx.total;   /* leftovers = broken output */
    fake_hal.tx_n = 0;
    return ngot;
}

static uint16_t u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t u32(const uint8_t *p) { return u16(p) | ((uint32_t)u16(p + 2) << 16); }

/* Send one request, run a few ticks, expect exactly one reply of type|0x80. */
static struct reply *transact(uint8_t type, uint8_t seq, const uint8_t *payload, uint8_t len)
{
    send(type, seq, payload, len);
    run(3);
    int n = collect();
    if (n != 1 || got[0].type != (type | MSG_REPLY) || got[0].seq != seq || out_errors) {
        CHECK(0, "request %02x seq %u: %d replies, first type %02x", type, seq, n, n ? got[0].type : 0);
        static struct reply none;
        memset(&none, 0xEE, sizeof none);
        none.len = 0;
        return &none;
    }
    return &got[0];
}

static void reset_device(int blank)
{
    fake_hal.rx_head = fake_hal.rx_tail = 0;
    fake_hal.tx_n = 0;
    fake_hal.tx_room = 128;
    fake_hal.ticks = 0;
    fake_hal.ee_busy = 0;
    fake_hal.ee_write_ticks = 0;
    fake_app.arm_reason = 0;
    if (blank)
        memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
    fake_app_boot();
    run(1);
    collect();          /* the BOOT frame */
}

static struct param_desc desc(uint8_t id)
{
    struct param_desc d;
    params_desc(id, &d);
    return d;
}

/* struct params may have padding: compare values, not bytes. */
static int same(const struct params *a, const struct params *b)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        if (params_get(a, id) != params_get(b, id))
            return 0;
    return 1;
}

/* A valid value different from the current one. */
static int32_t other_value(uint8_t id)
{
    struct param_desc d = desc(id);
    int32_t v = params_get(&params_live, id);
    return v == d.max ? d.min : v + 1;
}

/* ---- tests ------------------------------------------------------------------ */
static void test_boot(void)
{
    memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
    CHECK_EQ_INT(fake_app_boot(), BOOT_DEFAULTS | BOOT_EE_BLANK, "blank EEPROM: boots with defaults, says so");
    struct params d;
    params_defaults(&d);
    CHECK(same(&d, &params_live), "defaults in force");
}

static void test_boot_frame(void)
{
    memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
    fake_hal.rx_head = fake_hal.rx_tail = 0;
    fake_hal.tx_n = 0;
    fake_hal.tx_room = 128;
    fake_app_boot();
    run(2);
    CHECK(collect() == 1 && got[0].type == MSG_BOOT && got[0].seq == 0 && got[0].len == 6 && got[0].p[0] == PROTO_VERSION &&
          got[0].p[1] == (BOOT_DEFAULTS | BOOT_EE_BLANK) && got[0].p[2] == 0x08 && got[0].p[3] == 0xFF && u16(got[0].p + 4) == 0,
          "BOOT frame after start-up: blank EEPROM, defaults, reset cause");
    run(50);
    CHECK_EQ_INT(collect(), 0, "only once");
}

/* proto_boot() reports the parameter boot that app_init() did: it reads no
 * EEPROM and leaves params_live alone, and BOOT carries what it was told. */
static void test_boot_reports_what_it_is_told(void)
{
    memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
    fake_hal.rx_head = fake_hal.rx_tail = 0;
    fake_hal.tx_n = 0;
    fake_hal.tx_room = 128;
    struct params mine;
    params_defaults(&mine);
    params_put(&mine, 0, other_value(0));
    params_live = mine;
    proto_init(&fake_proto_ops);
    proto_boot((struct storage_boot){BOOT_EE_CORRUPT, 1, 0x1234});
    CHECK(same(&mine, &params_live), "proto_boot leaves the parameters in force alone");
    run(2);
    CHECK(collect() == 1 && got[0].type == MSG_BOOT && got[0].p[1] == BOOT_EE_CORRUPT && got[0].p[3] == 1 &&
          u16(got[0].p + 4) == 0x1234, "BOOT frame: the flags, slot and counter handed to proto_boot");
    params_defaults(&params_live);
}

static void test_hello(void)
{
    reset_device(1);
    struct reply *r = transact(MSG_HELLO, 42, 0, 0);
    CHECK(r->len >= 17 && r->p[0] == ST_OK && r->p[1] == PROTO_VERSION, "identity: status and protocol version");
    CHECK(u32(r->p + 2) == 0xDEADBEEFu && u32(r->p + 6) == BOARD_F_CPU_HZ && u16(r->p + 10) == CONTROL_HZ,
          "identity: build id, F_CPU, control rate");
    CHECK(r->p[12] == PARAM_COUNT && u16(r->p + 13) == params_table_hash() && r->p[15] == FRAME_MAX_PAYLOAD &&
          r->p[16] == PROTO_TELEM_MAX_HZ, "identity: parameter count, table hash, limits");
    const char *ver = (const char *)r->p + 17;
    const char *mcu = ver + strlen(ver) + 1;
    CHECK(strcmp(ver, "v1.2-3-gabcdef0-dirty") == 0 && strcmp(mcu, "atmega128") == 0 &&
          r->len == 17 + strlen(ver) + 1 + strlen(mcu) + 1, "identity: version and MCU strings");
    r = transact(MSG_HELLO, 43, (const uint8_t *)"x", 1);
    CHECK(r->len == 1 && r->p[0] == ST_E_BAD_LENGTH, "HELLO with a payload: bad length, status only");
}

static void test_status(void)
{
    reset_device(1);
    uint8_t bad[FRAME_MAX];
    uint8_t n = frame_finish(bad, MSG_STATUS, 1, 0);
    bad[n - 1] ^= 0x40;                              /* one CRC error */
    send_raw(bad, n);
    uint8_t over[3] = {FRAME_SYNC0, FRAME_SYNC1, 200}; /* one framing error */
    send_raw(over, 3);
    struct reply *r = transact(MSG_STATUS, 2, 0, 0);
    CHECK(r->len == 41 && r->p[0] == ST_OK && r->p[1] == 3 && r->p[2] == 7 && r->p[3] == 0x08, "status: state, fault code, reset cause");
    CHECK(r->p[38] == 0x40 && r->p[39] == 0x01 && r->p[40] == 1, "status: every fault flag, tilt reference");
    CHECK_EQ_INT(r->p[4], BOOT_DEFAULTS | BOOT_EE_BLANK, "status: boot flags");
    CHECK(u32(r->p + 5) <= fake_hal.ticks && u32(r->p + 5) + 3 > fake_hal.ticks && u16(r->p + 9) == 1 && u16(r->p + 11) == 1, "status: uptime, crc and framing errors counted");
    CHECK(u16(r->p + 13) == 11 && u16(r->p + 15) == 12 && u16(r->p + 17) == 13 && u16(r->p + 19) == 14,
          "status: driver counters passed through");
    CHECK(u16(r->p + 23) == 100 && u16(r->p + 31) == 104 && u16(r->p + 33) == 1500 && u16(r->p + 35) == 0 && r->p[37] == 0xFF,
          "status: resets by cause, stack, no EEPROM record");
}

static void test_desc(void)
{
    reset_device(1);
    int ok = 0;
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct reply *r = transact(MSG_PARAM_DESC, id, &id, 1);
        struct param_desc d = desc(id);
        const char *name = (const char *)r->p + 12;
        const char *unit = name + strlen(name) + 1;
        int32_t mn = d.type == PT_I16 ? (int16_t)u16(r->p + 5) : u16(r->p + 5);
        int32_t mx = d.type == PT_I16 ? (int16_t)u16(r->p + 7) : u16(r->p + 7);
        int32_t df = d.type == PT_I16 ? (int16_t)u16(r->p + 9) : u16(r->p + 9);
        ok += r->p[0] == ST_OK && r->p[1] == id && r->p[2] == PARAM_COUNT && r->p[3] == d.type && r->p[4] == d.q &&
              mn == d.min && mx == d.max && df == d.def && r->p[11] == d.cls && strcmp(name, d.name) == 0 &&
              strcmp(unit, d.unit) == 0 && r->len == 12 + strlen(name) + 1 + strlen(unit) + 1;
    }
    CHECK_EQ_INT(ok, PARAM_COUNT, "every parameter describes itself");
    uint8_t id = PARAM_COUNT;
    struct reply *r = transact(MSG_PARAM_DESC, 0, &id, 1);
    CHECK(r->p[0] == ST_E_UNKNOWN_ID && r->p[1] == PARAM_COUNT && r->p[2] == PARAM_COUNT && r->len == 14,
          "unknown id described as unknown");
}

static void test_get(void)
{
    reset_device(1);
    uint8_t ids[PROTO_MAX_IDS + 1];
    for (int k = 0; k < (int)sizeof ids; k++)
        ids[k] = (uint8_t)(k % PARAM_COUNT);
    struct reply *r = transact(MSG_PARAM_GET, 1, ids, PROTO_MAX_IDS);
    int ok = r->len == 2 + 3 * PROTO_MAX_IDS && r->p[0] == ST_OK && r->p[1] == 0xFF;
    for (int k = 0; ok && k < (int)PROTO_MAX_IDS; k++)
        ok = r->p[2 + 3 * k] == ids[k] && u16(r->p + 3 + 3 * k) == (uint16_t)params_get(&params_live, ids[k]);
    CHECK(ok, "GET of %u ids gives their values", PROTO_MAX_IDS);
    r = transact(MSG_PARAM_GET, 2, ids, PROTO_MAX_IDS + 1);
    CHECK(r->len == 1 && r->p[0] == ST_E_BAD_LENGTH, "GET of too many ids: bad length");
    r = transact(MSG_PARAM_GET, 3, ids, 0);
    CHECK(r->len == 1 && r->p[0] == ST_E_BAD_LENGTH, "GET of no id: bad length");
    uint8_t mixed[3] = {0, PARAM_COUNT, 1};
    r = transact(MSG_PARAM_GET, 4, mixed, 3);
    CHECK(r->len == 11 && r->p[0] == ST_E_UNKNOWN_ID && r->p[1] == 1 && r->p[5] == PARAM_COUNT && u16(r->p + 6) == 0 &&
          u16(r->p + 9) == (uint16_t)params_get(&params_live, 1), "unknown id in GET: status, index, known values still given");
}

static uint8_t set_entry(uint8_t *p, uint8_t id, int32_t v)
{
    p[0] = id;
    p[1] = (uint8_t)(uint16_t)v;
    p[2] = (uint8_t)((uint16_t)v >> 8);
    return 3;
}

static void test_set(void)
{
    reset_device(1);
    uint8_t last = PARAM_COUNT - 1;
    int32_t v0 = other_value(0), vl = other_value(last);
    uint8_t p[3 * PROTO_MAX_IDS + 3];
    uint8_t n = set_entry(p, 0, v0);
    n = (uint8_t)(n + set_entry(p + n, last, vl));
    send(MSG_PARAM_SET, 9, p, n);
    poll_only(5);                                     /* no tick: no commit yet */
    CHECK_EQ_INT(collect(), 0, "no reply before the control tick commits the set");
    CHECK(params_get(&params_live, 0) != v0 && params_pending(), "set staged, not yet in force");
    run(1);
    CHECK_EQ_INT(collect(), 1, "reply after the tick");
    struct reply *r = &got[0];
    CHECK(r->type == (MSG_PARAM_SET | MSG_REPLY) && r->seq == 9 && r->len == 8 && r->p[0] == ST_OK && r->p[1] == 0xFF,
          "set acknowledged");
    CHECK(r->p[2] == 0 && u16(r->p + 3) == (uint16_t)v0 && r->p[5] == last && u16(r->p + 6) == (uint16_t)vl,
          "ack carries the new values");
    CHECK(params_get(&params_live, 0) == v0 && params_get(&params_live, last) == vl, "both in force");

    /* whole-set rejection: the last entry out of range -> nothing changes */
    int range_cases = 0, rejected = 0;
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct param_desc d = desc(id);
        long tmax = d.type == PT_I16 ? 32767 : d.type == PT_U8 ? 255 : 65535;
        long tmin = d.type == PT_I16 ? -32768 : 0;
        for (int side = 0; side < 2; side++) {
            if (side == 0 && d.max >= tmax)
                continue;
            if (side == 1 && d.min <= tmin)
                continue;
            struct params before = params_live;
            uint8_t other = (uint8_t)((id + 1) % PARAM_COUNT);
            n = set_entry(p, other, other_value(other));
            n = (uint8_t)(n + set_entry(p + n, id, side == 0 ? d.max + 1 : d.min - 1));
            r = transact(MSG_PARAM_SET, (uint8_t)(id + side), p, n);
            rejected += r->p[0] == ST_E_RANGE && r->p[1] == 1 && same(&before, &params_live) &&
                        u16(r->p + 3) == (uint16_t)params_get(&before, other) && !params_pending();
            range_cases++;
        }
    }
    CHECK(rejected == range_cases,   /* 0 cases only if every range were its type's */
          "%d sets with one value just out of range: all rejected whole, old values reported", range_cases);

    struct params before = params_live;
    n = set_entry(p, 0, other_value(0));
    n = (uint8_t)(n + set_entry(p + n, PARAM_COUNT, 0));
    r = transact(MSG_PARAM_SET, 50, p, n);
    CHECK(r->p[0] == ST_E_UNKNOWN_ID && r->p[1] == 1 && same(&before, &params_live), "unknown id: whole set rejected");
    n = set_entry(p, 0, other_value(0));
    n = (uint8_t)(n + set_entry(p + n, 0, other_value(0)));
    r = transact(MSG_PARAM_SET, 51, p, n);
    CHECK(r->p[0] == ST_E_DUPLICATE_ID && r->p[1] == 1 && same(&before, &params_live), "duplicate id: rejected");
    r = transact(MSG_PARAM_SET, 52, p, 4);
    CHECK(r->len == 1 && r->p[0] == ST_E_BAD_LENGTH, "length not a multiple of 3: bad length");

    /* a signed parameter takes 0xFFFF as -1 when -1 is allowed */
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct param_desc d = desc(id);
        if (d.type == PT_I16 && d.min <= -1 && d.max >= -1) {
            uint8_t e[3] = {id, 0xFF, 0xFF};
            r = transact(MSG_PARAM_SET, 53, e, 3);
            CHECK(r->p[0] == ST_OK && params_get(&params_live, id) == -1, "0xFFFF is -1 for i16 %s", d.name);
            break;
        }
    }

    /* requests behind a pending set wait for it, and are answered in order */
    n = set_entry(p, 0, other_value(0));
    send(MSG_PARAM_SET, 60, p, n);
    send(MSG_STATUS, 61, 0, 0);
    poll_only(3);
    CHECK_EQ_INT(collect(), 0, "nothing answered while the set waits for its tick");
    run(2);
    CHECK(collect() == 2 && got[0].seq == 60 && got[1].seq == 61, "then the set's ack, then the status");
}

/* A set that leaves the gain schedule unusable is refused whole (E_BAD_VALUE);
 * a valid table in one set is taken whole. */
static void test_set_schedule(void)
{
    reset_device(1);
    fake_app.state = SUP_READY;                  /* the speeds are of class IDLE */
    uint8_t p[3 * PROTO_MAX_IDS + 3];
    struct params before = params_live;
    uint8_t n = set_entry(p, PARAM_K_ALPHA, -100);
    n = (uint8_t)(n + set_entry(p + n, PARAM_SCHED_N, 2));
    n = (uint8_t)(n + set_entry(p + n, PARAM_SCHED1_RPM, params_live.WHEEL_ARM + 100));
    struct reply *r = transact(MSG_PARAM_SET, 70, p, n);
    CHECK(r->p[0] == ST_E_BAD_VALUE && r->p[1] == 0xFF && same(&before, &params_live) && !params_pending(),
          "points 100 rpm apart: whole set refused, nothing changed");
    n = set_entry(p, PARAM_SCHED_N, 2);
    r = transact(MSG_PARAM_SET, 71, p, n);
    CHECK(r->p[0] == ST_E_BAD_VALUE && same(&before, &params_live), "sched_n = 2 over an unset point 1: refused");
    n = set_entry(p, PARAM_SCHED_N, 2);
    n = (uint8_t)(n + set_entry(p + n, PARAM_SCHED1_RPM, 5000));
    n = (uint8_t)(n + set_entry(p + n, PARAM_SCHED1_KP, 8843));
    n = (uint8_t)(n + set_entry(p + n, PARAM_WHEEL_ARM, 2000));
    r = transact(MSG_PARAM_SET, 72, p, n);
    CHECK(r->p[0] == ST_OK && params_live.SCHED_N == 2 && params_live.SCHED1_RPM == 5000 &&
          params_live.WHEEL_ARM == 2000 && params_live.SCHED1_KP == 8843, "a valid two-point table in one set");
    before = params_live;
    n = set_entry(p, PARAM_WHEEL_ARM, 4900);
    r = transact(MSG_PARAM_SET, 73, p, n);
    CHECK(r->p[0] == ST_E_BAD_VALUE && same(&before, &params_live),
          "wheel_arm moved past point 1: refused");
    fake_app.state = SUP_BALANCING;
}

/* While BALANCING a set changing a parameter of class IDLE is refused whole
 * (E_LOCKED, bad_index at it, nothing changed); the same set is taken in READY,
 * a LIVE parameter changes in BALANCING, and writing an IDLE parameter's value
 * in force is no change. */
static void test_set_locked(void)
{
    reset_device(1);
    uint8_t p[9];
    int idle = 0, live = 0, locked = 0, taken = 0, same_ok = 0, live_ok = 0;
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct param_desc d = desc(id);
        fake_app.state = SUP_BALANCING;
        struct params before = params_live;
        uint8_t n = set_entry(p, PARAM_K_PHI, other_value(PARAM_K_PHI));
        if (d.cls == PARAM_CLASS_IDLE) {
            idle++;
            int32_t v = other_value(id);
            n = (uint8_t)(n + set_entry(p + n, id, v));
            struct reply *r = transact(MSG_PARAM_SET, (uint8_t)(2 * id), p, n);
            locked += r->p[0] == ST_E_LOCKED && r->p[1] == 1 && same(&before, &params_live) &&
                      !params_pending() && u16(r->p + 6) == (uint16_t)params_get(&before, id);
            n = set_entry(p, id, params_get(&params_live, id));
            r = transact(MSG_PARAM_SET, (uint8_t)(2 * id + 1), p, n);
            same_ok += r->p[0] == ST_OK;
            fake_app.state = SUP_READY;
            n = set_entry(p, id, v);
            r = transact(MSG_PARAM_SET, (uint8_t)(2 * id), p, n);
            /* in READY it is not locked (a schedule or range check may still refuse it) */
            taken += r->p[0] != ST_E_LOCKED && (r->p[0] != ST_OK || params_get(&params_live, id) == v);
            params_live = before;
        } else {
            live++;
            int32_t v = other_value(id);
            n = set_entry(p, id, v);
            struct reply *r = transact(MSG_PARAM_SET, (uint8_t)(2 * id), p, n);
            live_ok += r->p[0] != ST_E_LOCKED && (r->p[0] != ST_OK || params_get(&params_live, id) == v);
            params_live = before;
        }
    }
    CHECK(idle > 0 && locked == idle, "%d of %d IDLE parameters: a change while BALANCING refused whole", locked, idle);
    CHECK(same_ok == idle, "writing an IDLE parameter's value in force while BALANCING is accepted");
    CHECK(taken == idle, "the same changes are not locked in READY");
    CHECK(live > 0 && live_ok == live, "%d LIVE parameters change while BALANCING", live_ok);
    CHECK(desc(PARAM_TILT_SIGN).cls == PARAM_CLASS_IDLE && desc(PARAM_WHEEL_ARM).cls == PARAM_CLASS_IDLE &&
          desc(PARAM_GIMBAL_CPR).cls == PARAM_CLASS_IDLE && desc(PARAM_K_ALPHA).cls == PARAM_CLASS_LIVE &&
          desc(PARAM_TILT_TRIM).cls == PARAM_CLASS_LIVE && desc(PARAM_M2).cls == PARAM_CLASS_LIVE,
          "signs, geometry and arming speed are IDLE; gains and trims LIVE");
    int sched_ok = 1;
    for (uint8_t i = 0; i < 3; i++) {
        uint8_t rpm = (uint8_t)(PARAM_SCHED1_RPM + 5u * i);
        sched_ok &= desc(rpm).cls == PARAM_CLASS_IDLE;
        for (uint8_t k = 1; k <= 4; k++)
            sched_ok &= desc((uint8_t)(rpm + k)).cls == PARAM_CLASS_LIVE;
    }
    CHECK(sched_ok, "the gain schedule's speeds are IDLE, all four gains of every point LIVE");
    fake_app.state = SUP_BALANCING;
}

/* LOAD and DEFAULTS hand a whole set to the same submission as PARAM_SET: while
 * BALANCING one that would change an IDLE parameter is refused whole (E_LOCKED,
 * nothing changed or pending, for LOAD slot 0xFF and seq 0); one that leaves
 * every IDLE parameter as it is passes; in READY both pass. */
static void test_load_defaults_locked(void)
{
    reset_device(1);
    fake_app.state = SUP_READY;
    uint8_t p[6];
    struct params d;
    params_defaults(&d);
    int32_t duty = other_value(PARAM_DUTY_MAX);         /* IDLE */
    uint8_t n = set_entry(p, PARAM_DUTY_MAX, duty);
    transact(MSG_PARAM_SET, 1, p, n);
    send(MSG_PARAM_SAVE, 2, 0, 0);
    run((int)STORAGE_RECORD_LEN + 10);
    CHECK(collect() == 1 && got[0].p[0] == ST_OK, "a record with duty_max = %ld saved", (long)duty);
    struct params saved = params_live;

    /* the record and the defaults differ from the set in force in duty_max */
    n = set_entry(p, PARAM_DUTY_MAX, duty == d.DUTY_MAX + 1 ? duty + 1 : d.DUTY_MAX + 1);
    n = (uint8_t)(n + set_entry(p + n, PARAM_K_PHI, other_value(PARAM_K_PHI)));   /* LIVE */
    transact(MSG_PARAM_SET, 3, p, n);
    fake_app.state = SUP_BALANCING;
    struct params before = params_live;
    struct reply *r = transact(MSG_PARAM_LOAD, 4, 0, 0);
    CHECK(r->len == 4 && r->p[0] == ST_E_LOCKED && r->p[1] == 0xFF && u16(r->p + 2) == 0 &&
          same(&before, &params_live) && !params_pending(),
          "load changing duty_max while BALANCING: E_LOCKED, nothing changed");
    r = transact(MSG_PARAM_DEFAULTS, 5, 0, 0);
    CHECK(r->len == 1 && r->p[0] == ST_E_LOCKED && same(&before, &params_live) && !params_pending(),
          "defaults changing duty_max while BALANCING: E_LOCKED, nothing changed");
    r = transact(MSG_STATUS, 6, 0, 0);
    CHECK(r->p[0] == ST_OK && u16(r->p + 35) == 1 && r->p[37] == 0, "a refused load leaves the record in use as it was");

    /* idle parameters as in the record: the load passes and restores the LIVE one */
    fake_app.state = SUP_READY;
    n = set_entry(p, PARAM_DUTY_MAX, saved.DUTY_MAX);
    transact(MSG_PARAM_SET, 7, p, n);
    fake_app.state = SUP_BALANCING;
    CHECK(params_live.K_PHI != saved.K_PHI, "k_phi differs from the record");
    r = transact(MSG_PARAM_LOAD, 8, 0, 0);
    CHECK(r->p[0] == ST_OK && r->p[1] == 0 && u16(r->p + 2) == 1 && same(&saved, &params_live),
          "load leaving every IDLE parameter equal while BALANCING: applied");
    /* idle parameters at their defaults: the defaults pass */
    fake_app.state = SUP_READY;
    n = set_entry(p, PARAM_DUTY_MAX, d.DUTY_MAX);
    n = (uint8_t)(n + set_entry(p + n, PARAM_K_PHI, other_value(PARAM_K_PHI)));
    transact(MSG_PARAM_SET, 9, p, n);
    fake_app.state = SUP_BALANCING;
    CHECK(params_live.K_PHI != d.K_PHI, "k_phi differs from its default");
    r = transact(MSG_PARAM_DEFAULTS, 10, 0, 0);
    CHECK(r->p[0] == ST_OK && same(&d, &params_live), "defaults leaving every IDLE parameter equal while BALANCING: applied");

    /* READY: both change IDLE parameters */
    fake_app.state = SUP_READY;
    r = transact(MSG_PARAM_LOAD, 11, 0, 0);
    CHECK(r->p[0] == ST_OK && same(&saved, &params_live), "load in READY changes duty_max");
    r = transact(MSG_PARAM_DEFAULTS, 12, 0, 0);
    CHECK(r->p[0] == ST_OK && same(&d, &params_live), "defaults in READY change duty_max");
    fake_app.state = SUP_BALANCING;
}

static void test_defaults_and_storage(void)
{
    reset_device(1);
    fake_hal.ee_write_ticks = 2;                       /* the EEPROM needs time per byte */
    uint8_t p[6];
    int32_t v0 = other_value(0);
    uint8_t n = set_entry(p, 0, v0);
    transact(MSG_PARAM_SET, 1, p, n);
    struct params saved = params_live;

    long w0 = fake_hal.ee_writes;
    send(MSG_PARAM_SAVE, 2, 0, 0);
    run(5);
    CHECK_EQ_INT(collect(), 0, "save reply only when the save is done");
    CHECK(storage_saving(), "save in progress");
    struct reply *r = transact(MSG_STATUS, 3, 0, 0);
    CHECK(r->p[0] == ST_OK, "status answered during the save");
    r = transact(MSG_PARAM_LOAD, 4, 0, 0);
    CHECK(r->p[0] == ST_E_BUSY && r->p[1] == 0xFF, "load during save: busy");
    r = transact(MSG_PARAM_SAVE, 5, 0, 0);
    CHECK(r->p[0] == ST_E_BUSY, "second save during save: busy");
    /* a set during the save is fine: the save has its snapshot */
    n = set_entry(p, 0, other_value(0));
    r = transact(MSG_PARAM_SET, 6, p, n);
    CHECK(r->p[0] == ST_OK, "set during save accepted");
    run(3 * (int)STORAGE_RECORD_LEN + 10);
    CHECK(collect() == 1 && got[0].type == (MSG_PARAM_SAVE | MSG_REPLY) && got[0].seq == 2 && got[0].p[0] == ST_OK &&
          got[0].p[1] == 0 && u16(got[0].p + 2) == 1, "save reply: OK, slot A, seq 1");
    long w1 = fake_hal.ee_writes;
    CHECK_EQ_INT(w1 - w0, STORAGE_RECORD_LEN + 1, "one save's writes");

    struct params loaded;
    uint16_t seq;
    CHECK(storage_load(&loaded, 0, &seq) == 0 && same(&loaded, &saved),
          "the EEPROM holds the values of when the save was asked");

    /* DEFAULTS, then LOAD brings the saved set back */
    r = transact(MSG_PARAM_DEFAULTS, 7, 0, 0);
    struct params d;
    params_defaults(&d);
    CHECK(r->p[0] == ST_OK && same(&d, &params_live), "defaults in force");
    r = transact(MSG_PARAM_LOAD, 8, 0, 0);
    CHECK(r->p[0] == ST_OK && r->p[1] == 0 && u16(r->p + 2) == 1 && same(&saved, &params_live),
          "load restores the saved set");
    r = transact(MSG_STATUS, 9, 0, 0);
    CHECK(u16(r->p + 35) == 1 && r->p[37] == 0, "status reports the record in use");

    /* reboot: the saved set is loaded at start-up, no flags */
    CHECK_EQ_INT(fake_app_boot(), 0, "reboot with a record: no boot flags");
    run(1);
    CHECK(collect() == 1 && got[0].type == MSG_BOOT && got[0].p[1] == 0 && got[0].p[3] == 0 && u16(got[0].p + 4) == 1,
          "BOOT frame names the record loaded");
    CHECK(same(&saved, &params_live), "saved values in force after reboot");

    reset_device(1);
    r = transact(MSG_PARAM_LOAD, 1, 0, 0);
    CHECK(r->p[0] == ST_E_NO_RECORD && r->p[1] == 0xFF, "load from a blank EEPROM: no record");
}

static void test_save_retry(void)
{
    reset_device(1);
    send(MSG_PARAM_SAVE, 77, 0, 0);
    run(3);
    send(MSG_PARAM_SAVE, 77, 0, 0);           /* host timed out early and resent */
    run((int)STORAGE_RECORD_LEN + 10);
    CHECK(collect() == 1 && got[0].seq == 77 && got[0].p[0] == ST_OK, "retried save while running: one reply");
    long w = fake_hal.ee_writes;
    struct reply *r = transact(MSG_PARAM_SAVE, 77, 0, 0);   /* reply lost, resent again */
    CHECK(r->p[0] == ST_OK && r->p[1] == 0 && u16(r->p + 2) == 1 && fake_hal.ee_writes == w, "retried finished save: same reply, no writes");
    send(MSG_PARAM_SAVE, 78, 0, 0);
    run((int)STORAGE_RECORD_LEN + 10);
    CHECK(collect() == 1 && got[0].p[0] == ST_OK && got[0].p[1] == 1 && u16(got[0].p + 2) == 2 && fake_hal.ee_writes > w,
          "a new save (new seq) writes slot B, seq 2");
}

static void test_arm(void)
{
    reset_device(1);
    fake_app.arm_calls = fake_app.disarm_calls = fake_app.clear_calls = 0;
    fake_app.arm_reason = 5;
    struct reply *r = transact(MSG_ARM, 10, 0, 0);
    CHECK(r->len == 3 && r->p[0] == ST_E_REFUSED && r->p[1] == 5 && r->p[2] == 3 && fake_app.arm_calls == 1, "arm refused with the reason");
    fake_app.arm_reason = 0;
    r = transact(MSG_ARM, 10, 0, 0);
    CHECK(r->p[0] == ST_E_REFUSED && r->p[1] == 5 && fake_app.arm_calls == 1, "a retry is not executed again: same answer");
    r = transact(MSG_ARM, 11, 0, 0);
    CHECK(r->p[0] == ST_OK && r->p[2] == 4 && fake_app.arm_calls == 2, "new seq: armed");
    fake_app.state = 6;                               /* faulted after arming */
    r = transact(MSG_ARM, 11, 0, 0);
    CHECK(r->p[0] == ST_OK && r->p[2] == 6 && fake_app.arm_calls == 2, "retried arm does not re-arm a faulted cart, shows the state");
    r = transact(MSG_DISARM, 12, 0, 0);
    CHECK(r->p[0] == ST_OK && fake_app.disarm_calls == 1 && r->p[2] == 3, "disarm");
    r = transact(MSG_CLEAR_FAULT, 13, 0, 0);
    CHECK(r->p[0] == ST_OK && fake_app.clear_calls == 1, "clear fault");
    transact(MSG_HELLO, 14, 0, 0);
    r = transact(MSG_CLEAR_FAULT, 13, 0, 0);
    CHECK(fake_app.clear_calls == 2, "after HELLO the same frame is a new request");
    r = transact(MSG_DISARM, 15, (const uint8_t *)"\1", 1);
    CHECK(r->p[0] == ST_E_BAD_LENGTH && fake_app.disarm_calls == 1, "disarm with a payload: bad length, not executed");
}

static void motor_payload(uint8_t *p, int16_t duty, uint16_t ms)
{
    p[0] = (uint8_t)duty;
    p[1] = (uint8_t)((uint16_t)duty >> 8);
    p[2] = (uint8_t)ms;
    p[3] = (uint8_t)(ms >> 8);
}

static void test_motor_test(void)
{
    reset_device(1);
    fake_app.mt_calls = 0;
    fake_app.mt_reason = 0;
    fake_app.state = 0;
    uint8_t p[4];
    motor_payload(p, -120, 300);
    struct reply *r = transact(MSG_MOTOR_TEST, 20, p, 4);
    CHECK(r->len == 3 && r->p[0] == ST_OK && r->p[1] == 0 && r->p[2] == 0 && fake_app.mt_calls == 1,
          "motor test accepted: arm-result layout");
    CHECK(fake_app.mt_duty == -120 && fake_app.mt_ticks == 300, "duty and ms reach the control code as ticks");
    r = transact(MSG_MOTOR_TEST, 20, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.mt_calls == 1, "a retry does not start a second pulse");
    fake_app.mt_reason = 2;
    r = transact(MSG_MOTOR_TEST, 21, p, 4);
    CHECK(r->p[0] == ST_E_REFUSED && r->p[1] == 2 && fake_app.mt_calls == 2, "refused by the control code: the reason is passed on");
    fake_app.mt_reason = 0;
    motor_payload(p, (int16_t)(MT_DUTY_MAX + 1u), 300);
    r = transact(MSG_MOTOR_TEST, 22, p, 4);
    CHECK(r->len == 3 && r->p[0] == ST_E_BAD_VALUE && fake_app.mt_calls == 2, "duty above MT_DUTY_MAX: bad value, not executed");
    motor_payload(p, -(int16_t)(MT_DUTY_MAX + 1u), 300);
    r = transact(MSG_MOTOR_TEST, 23, p, 4);
    CHECK(r->p[0] == ST_E_BAD_VALUE && fake_app.mt_calls == 2, "duty below -MT_DUTY_MAX: bad value");
    motor_payload(p, (int16_t)MT_DUTY_MAX, 0);
    r = transact(MSG_MOTOR_TEST, 24, p, 4);
    CHECK(r->p[0] == ST_E_BAD_VALUE && fake_app.mt_calls == 2, "zero duration: bad value");
    motor_payload(p, (int16_t)MT_DUTY_MAX, (uint16_t)(MT_TICKS_MAX + 1u));
    r = transact(MSG_MOTOR_TEST, 25, p, 4);
    CHECK(r->p[0] == ST_E_BAD_VALUE && fake_app.mt_calls == 2, "duration above the bound: bad value");
    motor_payload(p, (int16_t)MT_DUTY_MAX, (uint16_t)MT_TICKS_MAX);
    r = transact(MSG_MOTOR_TEST, 26, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.mt_calls == 3 && fake_app.mt_duty == (int)MT_DUTY_MAX, "the bounds themselves are allowed");
    motor_payload(p, 0, 0);
    r = transact(MSG_MOTOR_TEST, 27, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.mt_calls == 4 && fake_app.mt_duty == 0, "duty 0 stops (any duration)");
    r = transact(MSG_MOTOR_TEST, 28, p, 3);
    CHECK(r->len == 1 && r->p[0] == ST_E_BAD_LENGTH && fake_app.mt_calls == 4, "3-byte payload: bad length");
}

/* CAPTURE, CAPTURE_STATUS, CAPTURE_READ: the request's fields reach the
 * capture, its verdict and status come back in the capture_status layout, a
 * retry does not start a second capture, the values are read in chunks of 46
 * only when it is not recording, and nothing past the values taken. */
static void test_capture(void)
{
    reset_device(1);
    memset(&fake_app.cap_status, 0, sizeof fake_app.cap_status);
    fake_app.cap_calls = 0;
    fake_app.cap_reason = ST_OK;
    fake_app.cap_status.state = 1;
    fake_app.cap_status.count = 3;
    fake_app.cap_status.first_tick = 0x01020304u;
    fake_app.cap_status.capacity = 1000;
    uint8_t p[4] = {0x83, 2, 0x2C, 0x01};       /* mask 0x83, decimate 2, 300 records */
    struct reply *r = transact(MSG_CAPTURE, 50, p, 4);
    CHECK(r->len == MSG_SIZE_capture_status && r->p[0] == ST_OK && r->p[1] == 1 && u16(r->p + 6) == 3 &&
          u32(r->p + 8) == 0x01020304u && u16(r->p + 12) == 1000, "capture started: its status");
    CHECK(fake_app.cap_calls == 1 && fake_app.cap_mask == 0x83 && fake_app.cap_decimate == 2 &&
          fake_app.cap_records == 300, "mask, decimate, records reach the capture");
    fake_app.cap_reason = ST_E_BUSY;
    r = transact(MSG_CAPTURE, 50, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.cap_calls == 1, "a retry reports the first verdict, starts nothing");
    r = transact(MSG_CAPTURE, 51, p, 4);
    CHECK(r->p[0] == ST_E_BUSY && fake_app.cap_calls == 2, "the capture's refusal is the reply's status");
    r = transact(MSG_CAPTURE, 52, p, 3);
    CHECK(r->len == 1 && r->p[0] == ST_E_BAD_LENGTH && fake_app.cap_calls == 2, "3-byte payload: bad length");
    r = transact(MSG_CAPTURE_STATUS, 53, 0, 0);
    CHECK(r->len == MSG_SIZE_capture_status && r->p[0] == ST_OK && fake_app.cap_calls == 2, "status: no start");
    uint8_t at[2] = {0, 0};
    r = transact(MSG_CAPTURE_READ, 54, at, 2);
    CHECK(r->len == 3 && r->p[0] == ST_E_BUSY, "no values while recording");
    fake_app.cap_status.state = 2;
    fake_app.cap_values = 50;
    r = transact(MSG_CAPTURE_READ, 55, at, 2);
    CHECK(r->len == 3 + 2 * 46 && r->p[0] == ST_OK && u16(r->p + 1) == 0 && u16(r->p + 3) == 0 &&
          u16(r->p + 3 + 2 * 45) == 45, "46 values from 0: a full frame");
    at[0] = 46;
    r = transact(MSG_CAPTURE_READ, 56, at, 2);
    CHECK(r->len == 3 + 2 * 4 && r->p[0] == ST_OK && u16(r->p + 1) == 46 && u16(r->p + 3) == 46 &&
          u16(r->p + 9) == 49, "from 46: the last 4");
    at[0] = 50;
    r = transact(MSG_CAPTURE_READ, 57, at, 2);
    CHECK(r->len == 3 && r->p[0] == ST_E_RANGE, "at the end: E_RANGE, no values");
}

/* A retry is identical in SEQ, TYPE and CRC (docs/protocol.md): a request that
 * reuses the last SEQ and TYPE with another payload is a new request, executed. */
static void test_same_seq_other_payload(void)
{
    reset_device(1);
    fake_app.mt_calls = 0;
    fake_app.mt_reason = 0;
    fake_app.state = 0;
    uint8_t p[4];
    motor_payload(p, -120, 300);
    struct reply *r = transact(MSG_MOTOR_TEST, 40, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.mt_calls == 1 && fake_app.mt_duty == -120 && fake_app.mt_ticks == 300,
          "motor test seq 40 (-120, 300 ms) executed");
    motor_payload(p, 50, 100);
    r = transact(MSG_MOTOR_TEST, 40, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.mt_calls == 2 && fake_app.mt_duty == 50 && fake_app.mt_ticks == 100,
          "seq 40 again with (50, 100 ms): not a retry, the new pulse is started");
    r = transact(MSG_MOTOR_TEST, 40, p, 4);
    CHECK(r->p[0] == ST_OK && fake_app.mt_calls == 2, "that frame resent unchanged is a retry");

    uint8_t id = 0, e[3];
    transact(MSG_STATUS, 41, 0, 0);          /* the last request is no longer a set */
    int32_t v1 = other_value(id);
    set_entry(e, id, v1);
    r = transact(MSG_PARAM_SET, 42, e, 3);
    CHECK(r->p[0] == ST_OK && u16(r->p + 3) == (uint16_t)v1 && params_get(&params_live, id) == v1,
          "set seq 42 in force");
    int32_t v2 = other_value(id);
    set_entry(e, id, v2);
    r = transact(MSG_PARAM_SET, 42, e, 3);
    CHECK(v2 != v1 && r->p[0] == ST_OK && u16(r->p + 3) == (uint16_t)v2 && params_get(&params_live, id) == v2,
          "seq 42 again with another value: that value in force and acknowledged");
}

static void test_telemetry(void)
{
    reset_device(1);
    uint8_t hz[2] = {201, 0};
    struct reply *r = transact(MSG_TELEM_RATE, 1, hz, 2);
    CHECK(r->p[0] == ST_E_BAD_VALUE && u16(r->p + 1) == 0, "201 Hz refused, stream stays off");
    hz[0] = 200;
    send(MSG_TELEM_RATE, 2, hz, 2);
    run(1000);
    int n = collect(), ok = 0;
    CHECK(n >= 1 && got[0].type == (MSG_TELEM_RATE | MSG_REPLY) && got[0].p[0] == ST_OK &&
          u16(got[0].p + 1) == CONTROL_HZ / 200, "200 Hz: period %u ticks", CONTROL_HZ / 200);
    uint16_t s0 = n > 1 ? u16(got[1].p) : 0;
    for (int k = 1; k < n; k++) {
        struct reply *t = &got[k];
        uint32_t tk = u32(t->p + 2);
        ok += t->type == MSG_TELEMETRY && t->len == MSG_SIZE_telemetry && u16(t->p) == (uint16_t)(s0 + k - 1) &&
              t->seq == (uint8_t)(s0 + k - 1) && (int16_t)u16(t->p + 6) == (int16_t)(tk * 3u - 500u) &&
              (int16_t)u16(t->p + 8) == (int16_t)-(int32_t)tk && (int16_t)u16(t->p + 10) == 256 &&
              (int16_t)u16(t->p + 12) == -256 && (int16_t)u16(t->p + 14) == -799 && u16(t->p + 16) == 5000 &&
              t->p[18] == fake_app.state && u16(t->p + 19) == 0x8001 && u16(t->p + 21) == 1234 &&
              (k == 1 || tk - u32(got[k - 1].p + 2) == CONTROL_HZ / 200);
    }
    CHECK(n - 1 >= 199 && n - 1 <= 200 && ok == n - 1, "1000 ticks at 200 Hz: %d frames, %d well-formed and %u ticks apart",
          n - 1, ok, CONTROL_HZ / 200);
    s0 = (uint16_t)(s0 + n - 1);
    fake_hal.tx_room = 20;                            /* the transmit ring is full */
    run(100);
    fake_hal.tx_room = 128;
    run(5);
    n = collect();
    CHECK(n == 1 && proto_telem_dropped() == 20 && u16(got[0].p) == (uint16_t)(s0 + 20),
          "frames dropped for lack of room are counted, and show as a gap in seq");
    hz[0] = 0;
    send(MSG_TELEM_RATE, 3, hz, 2);
    run(3);
    n = collect();              /* a telemetry frame may come before the reply */
    r = &got[n - 1];
    int stopped_reply = n >= 1 && r->type == (MSG_TELEM_RATE | MSG_REPLY) && r->p[0] == ST_OK && u16(r->p + 1) == 0;
    run(100);
    CHECK(stopped_reply && collect() == 0, "rate 0 stops the stream");

    /* telem_dropped saturates: 65540 frames dropped in a row read 65535 in STATUS */
    hz[0] = 200;
    send(MSG_TELEM_RATE, 4, hz, 2);
    run(3);
    collect();
    fake_hal.tx_room = 20;
    run(65540 * (CONTROL_HZ / 200));
    fake_hal.tx_room = 128;
    hz[0] = 0;
    send(MSG_TELEM_RATE, 5, hz, 2);
    run(3);
    collect();
    r = transact(MSG_STATUS, 6, 0, 0);
    CHECK(proto_telem_dropped() == 0xFFFFu && u16(r->p + 21) == 0xFFFFu, "telem_dropped stops at 65535 (got %u)",
          proto_telem_dropped());
}

static void test_backpressure(void)
{
    reset_device(1);
    fake_hal.tx_room = 10;                            /* no room for any reply */
    send(MSG_STATUS, 1, 0, 0);
    send(MSG_STATUS, 2, 0, 0);
    run(10);
    CHECK_EQ_INT(collect(), 0, "no reply written without room");
    CHECK(fake_hal.rx_tail < fake_hal.rx_head, "input left in the receive ring meanwhile");
    fake_hal.tx_room = 128;
    run(2);
    CHECK(collect() == 2 && got[0].seq == 1 && got[1].seq == 2, "both replies once there is room, in order");
}

static void test_bad_input(void)
{
    reset_device(1);
    uint8_t bogus = 0x3E;
    struct reply *r = transact(bogus, 1, 0, 0);
    CHECK(r->len == 1 && r->p[0] == ST_E_UNKNOWN_TYPE, "unknown request type: status only");
    send(MSG_STATUS | MSG_REPLY, 2, 0, 0);   /* a reply echoed back */
    send(MSG_TELEMETRY, 3, 0, 0);
    send(0x40, 4, 0, 0);                     /* reserved */
    send(0xFF, 5, 0, 0);
    send(MSG_REQUEST_LAST, 6, 0, 0);         /* the last request type: unknown, answered */
    run(3);
    CHECK(collect() == 1 && got[0].seq == 6 && got[0].type == (MSG_REQUEST_LAST | MSG_REPLY) && got[0].p[0] == ST_E_UNKNOWN_TYPE,
          "frames of reply, unsolicited and reserved types are never answered");

    /* garbage between requests: every request answered */
    uint32_t r32 = 1;
    int sent = 0;
    for (int k = 0; k < 50; k++) {
        for (int g = 0; g < 40; g++) {
            r32 = r32 * 1103515245u + 12345u;
            uint8_t b = (uint8_t)(r32 >> 16);
            if ((r32 >> 8) % 5u == 0)
                b = FRAME_SYNC0;
            send_raw(&b, 1);
        }
        send(MSG_STATUS, (uint8_t)k, 0, 0);
        sent++;
    }
    run(200);
    int n = collect(), inorder = 1;
    for (int k = 0; k < n; k++)
        inorder &= got[k].seq == k;
    CHECK(n == sent && inorder, "%d requests hidden in garbage: %d answered in order", sent, n);

    /* a truncated request followed by a good one: answered after the idle timeout */
    uint8_t f[FRAME_MAX];
    uint8_t id = 0;
    memset(f + FRAME_HEADER, 0, 40);
    uint8_t len = frame_finish(f, MSG_PARAM_GET, 90, 40);   /* announces 40 bytes */
    send_raw(f, len - 27);
    send(MSG_PARAM_DESC, 91, &id, 1);
    run((int)PROTO_RX_IDLE_TICKS - 2);
    CHECK_EQ_INT(collect(), 0, "the good request waits behind the truncated one");
    run(4);
    CHECK(collect() == 1 && got[0].seq == 91, "after the idle timeout it is answered");
}

/* Random bytes, random frames, random ticks: the output is always clean frames. */
static void test_fuzz(void)
{
    reset_device(1);
    fake_hal.ee_write_ticks = 1;
    uint32_t r32 = 7;
    long frames_out = 0;
    unsigned errors = 0;
    for (int round = 0; round < 3000; round++) {
        r32 = r32 * 1664525u + 1013904223u;
        if (fake_hal.rx_head > sizeof fake_hal.rx - 200) {
            run(50);
            if (fake_hal.rx_tail < fake_hal.rx_head)
                break;
            fake_hal.rx_head = fake_hal.rx_tail = 0;
        }
        uint8_t payload[FRAME_MAX_PAYLOAD];
        uint8_t len = (uint8_t)((r32 >> 8) % 12u);
        static const uint8_t types[] = {MSG_HELLO, 0x3F, 0x40, MSG_STATUS, MSG_PARAM_DESC, MSG_PARAM_GET, MSG_PARAM_SET,
                                        MSG_PARAM_SAVE, MSG_PARAM_LOAD, MSG_PARAM_DEFAULTS, MSG_ARM, MSG_DISARM,
                                        MSG_CLEAR_FAULT, MSG_TELEM_RATE, 0x55, 0x99};
        for (int i = 0; i < len; i++) {
            r32 = r32 * 1664525u + 1013904223u;
            payload[i] = (uint8_t)(r32 >> 24) % (i % 3 == 0 ? PARAM_COUNT + 2u : 256u);
        }
        if (r32 & 1)
            send(types[(r32 >> 4) % sizeof types], (uint8_t)round, payload, len);
        else
            send_raw(payload, len);
        fake_hal.tx_room = (r32 >> 12) % 4u ? 128u : 5u;
        run((int)((r32 >> 16) % 4u));
        frames_out += collect();
        errors += out_errors;
    }
    fake_hal.tx_room = 128;
    run(500);
    frames_out += collect();
    errors += out_errors;
    CHECK(frames_out > 100 && errors == 0, "fuzz: %ld frames out, %u broken", frames_out, errors);
    CHECK(params_all_in_range(&params_live), "fuzz: every value in force is valid");
}

/* ---- stand-in device for the cross-language test ------------------------------ */
static int device(int ticks, const char *eeprom_out)
{
    size_t n = fread(fake_hal.rx, 1, sizeof fake_hal.rx, stdin);
    fake_hal.rx_head = 0;
    memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
    fake_app_boot();
    /* bytes arrive at the link's pace: 22 per tick at 250 kbaud */
    size_t fed = 0;
    for (int t = 0; t < ticks; t++) {
        fed = fed + 22 < n ? fed + 22 : n;
        fake_hal.rx_head = fed;
        params_commit_pending();
        fake_hal_tick();
        proto_poll(fake_hal.ticks);
        if (fake_hal.tx_n > sizeof fake_hal.tx - 4096)
            break;
    }
    fwrite(fake_hal.tx, 1, fake_hal.tx_n, stdout);
    if (eeprom_out) {
        FILE *f = fopen(eeprom_out, "wb");
        if (!f || fwrite(fake_hal.ee, 1, sizeof fake_hal.ee, f) != sizeof fake_hal.ee)
            return 1;
        fclose(f);
    }
    return 0;
}

int main(int argc, char **argv)
{
    fakes_init();
    if (argc >= 2 && strcmp(argv[1], "--device") == 0)
        return device(argc >= 3 ? atoi(argv[2]) : 2000, argc >= 4 ? argv[3] : 0);
    test_boot();
    test_boot_frame();
    test_boot_reports_what_it_is_told();
    test_hello();
    test_status();
    test_desc();
    test_get();
    test_set();
    test_set_schedule();
    test_set_locked();
    test_load_defaults_locked();
    test_defaults_and_storage();
    test_save_retry();
    test_arm();
    test_motor_test();
    test_capture();
    test_same_seq_other_payload();
    test_telemetry();
    test_backpressure();
    test_bad_input();
    test_fuzz();
    return check_done();
}
