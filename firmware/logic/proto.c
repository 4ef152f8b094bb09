/*
 * proto.c - the host-link dispatcher (proto.h, docs/protocol.md).
 *
 * Flow control without waiting: one reply at a time is built in tx[] and
 * queued only when the transmit ring has room for all of it; until then no
 * further frame is handled, so input backs up into the receive ring instead
 * of being lost here.  A PARAM_SET / LOAD / DEFAULTS is staged and its reply
 * deferred until the control interrupt has committed it, so the reply can
 * report the values actually in force; the request frame stays in the
 * receiver meanwhile (the reply is built from it).
 */
#include "logic/proto.h"

#include <string.h>

#include "logic/frame.h"
#include "logic/motortest.h"
#include "logic/params.h"
#include "logic/saturate.h"
#include "logic/schedule.h"
#include "logic/storage.h"
#include "logic/supervisor.h"

enum wait { W_NONE, W_SET, W_LOAD, W_DEFAULTS };

static struct frame_rx rx;
static uint8_t tx[FRAME_MAX];
static uint8_t tx_len;                  /* reply waiting for transmit space */
static uint8_t tel[TELEMETRY_PAYLOAD + FRAME_OVERHEAD];

static uint32_t now;
static uint32_t last_rx;                /* tick of the last byte received */
static uint8_t waiting;                 /* enum wait: reply deferred to a commit */

/* The last request executed, to recognise a retry (docs/protocol.md). */
static struct {
    uint8_t valid, seq, type, status, reason;
    uint16_t crc;
} last;

/* Save in progress / load: reply fields. */
static uint8_t save_seq;                /* SEQ of the PARAM_SAVE request */
static uint8_t save_done;               /* finished, reply not yet queued */
static uint8_t load_slot;
static uint16_t load_seq;

static uint8_t boot_flags;
static uint8_t boot_announce;           /* the BOOT frame is still to be sent */
static uint8_t ee_slot = STORAGE_NO_SLOT;
static uint16_t ee_seq;

static uint16_t telem_period, telem_seq, telem_dropped;
static uint32_t telem_due;

static void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static void put32(uint8_t *p, uint32_t v)
{
    put16(p, (uint16_t)v);
    put16(p + 2, (uint16_t)(v >> 16));
}

static uint16_t get16(const uint8_t *p)
{
    return (uint16_t)(p[0] | ((uint16_t)p[1] << 8));
}

/* Copy a string of at most max - 1 characters with its NUL; returns bytes used. */
static uint8_t put_str(uint8_t *p, const char *s, uint8_t max)
{
    uint8_t n = 0;
    while (n + 1u < max && s[n])
        n++;
    memcpy(p, s, n);
    p[n] = 0;
    return (uint8_t)(n + 1u);
}

/* The reply payload is built at r = tx + FRAME_HEADER. */
#define R (tx + FRAME_HEADER)

static void reply(uint8_t type, uint8_t seq, uint8_t len)
{
    tx_len = frame_finish(tx, (uint8_t)(type | MSG_REPLY), seq, len);
}

static void reply_status(uint8_t type, uint8_t seq, uint8_t status)
{
    R[0] = status;
    reply(type, seq, 1);
}

/* status, bad_index, then (id, value in force) per requested id. */
static uint8_t values_reply(uint8_t status, uint8_t bad, const uint8_t *ids, uint8_t n, uint8_t stride)
{
    R[0] = status;
    R[1] = bad;
    uint8_t *p = R + 2;
    for (uint8_t k = 0; k < n; k++, ids += stride) {
        uint8_t id = *ids;
        p[0] = id;
        put16(p + 1, id < PARAM_COUNT ? (uint16_t)params_get(&params_live, id) : 0u);
        p += 3;
    }
    return (uint8_t)(2u + 3u * n);
}

static void storage_reply(uint8_t type, uint8_t seq, uint8_t status, uint8_t slot, uint16_t rseq)
{
    R[0] = status;
    R[1] = slot;
    put16(R + 2, rseq);
    reply(type, seq, 4);
}

static void arm_reply(uint8_t type, uint8_t seq, uint8_t status, uint8_t reason)
{
    R[0] = status;
    R[1] = reason;
    R[2] = app_state();
    reply(type, seq, 3);
}

static void do_hello(uint8_t seq)
{
    struct proto_app_identity id;
    memset(&id, 0, sizeof id);
    app_identity(&id);
    id.version[sizeof id.version - 1u] = 0;
    id.mcu[sizeof id.mcu - 1u] = 0;
    R[0] = ST_OK;
    R[1] = PROTO_VERSION;
    put32(R + 2, id.build_id);
    put32(R + 6, BOARD_F_CPU_HZ);
    put16(R + 10, CONTROL_HZ);
    R[12] = PARAM_COUNT;
    put16(R + 13, params_table_hash());
    R[15] = FRAME_MAX_PAYLOAD;
    R[16] = PROTO_TELEM_MAX_HZ;
    uint8_t n = 17;
    n = (uint8_t)(n + put_str(R + n, id.version, sizeof id.version));
    n = (uint8_t)(n + put_str(R + n, id.mcu, sizeof id.mcu));
    reply(MSG_HELLO, seq, n);
}

static void do_status(uint8_t seq)
{
    struct proto_app_status s;
    memset(&s, 0, sizeof s);
    app_status(&s);
    R[0] = ST_OK;
    R[1] = s.state;
    /* fault: the lowest latched flag as a code (bit number + 1, 0 = none);
     * every flag is in faults at offset 38 */
    R[2] = 0;
    for (uint8_t b = 0; b < 16u; b++)
        if ((s.faults >> b) & 1u) {
            R[2] = (uint8_t)(b + 1u);
            break;
        }
    R[3] = s.reset_cause;
    R[4] = boot_flags;
    put32(R + 5, s.uptime);
    put16(R + 9, rx.crc_errors);
    put16(R + 11, rx.frame_errors);
    put16(R + 13, s.uart_frame_errors);
    put16(R + 15, s.uart_overruns);
    put16(R + 17, s.encoder_errors);
    put16(R + 19, s.deadline_misses);
    put16(R + 21, telem_dropped);
    for (uint8_t k = 0; k < 5u; k++)
        put16(R + 23 + 2 * k, s.resets[k]);
    put16(R + 33, s.stack_free);
    put16(R + 35, ee_seq);
    R[37] = ee_slot;
    put16(R + 38, s.faults);
    R[40] = s.tilt_ref;
    reply(MSG_STATUS, seq, 41);
}

static void do_desc(uint8_t seq, uint8_t id)
{
    memset(R, 0, 14);
    R[1] = id;
    R[2] = PARAM_COUNT;
    if (id >= PARAM_COUNT) {
        R[0] = ST_E_UNKNOWN_ID;
        reply(MSG_PARAM_DESC, seq, 14);  /* empty name and unit */
        return;
    }
    struct param_desc d;
    params_desc(id, &d);
    R[0] = ST_OK;
    R[3] = d.type;
    R[4] = d.q;
    put16(R + 5, (uint16_t)d.min);
    put16(R + 7, (uint16_t)d.max);
    put16(R + 9, (uint16_t)d.def);
    R[11] = d.cls;
    uint8_t n = 12;
    n = (uint8_t)(n + put_str(R + n, d.name, sizeof d.name));
    n = (uint8_t)(n + put_str(R + n, d.unit, sizeof d.unit));
    reply(MSG_PARAM_DESC, seq, n);
}

static void do_get(uint8_t seq, const uint8_t *ids, uint8_t n)
{
    uint8_t status = ST_OK, bad = 0xFF;
    for (uint8_t k = 0; k < n; k++)
        if (ids[k] >= PARAM_COUNT) {
            status = ST_E_UNKNOWN_ID;
            bad = k;
            break;
        }
    reply(MSG_PARAM_GET, seq, values_reply(status, bad, ids, n, 1));
}

/* Hand the staged set to the control interrupt, or refuse it (nothing is
 * submitted, nothing changes).  Every PARAM_SET, LOAD and DEFAULTS comes here,
 * so the class rule holds for all three: while BALANCING a set that would
 * change a parameter of class IDLE (param_table.h) is refused whole
 * (ST_E_LOCKED, locked_id = the lowest such id); giving one the value it already
 * has is no change.  The state cannot become BALANCING between this check and
 * the commit: only an ARM does that, and the dispatcher handles no request
 * until the commit.  With check_schedule (PARAM_SET), a set that would leave
 * the gain schedule unusable (speeds not increasing) is refused with
 * ST_E_BAD_VALUE. */
static uint8_t locked_id;

static __attribute__((noinline)) uint8_t submit_staged(uint8_t check_schedule)
{
    if (app_state() == SUP_BALANCING) {
        locked_id = params_staged_idle_change();
        if (locked_id < PARAM_COUNT)
            return ST_E_LOCKED;
    }
    if (check_schedule && sched_check(params_staged_values()) != SCHED_OK)
        return ST_E_BAD_VALUE;
    params_stage_submit();
    return ST_OK;
}

/* Validate the whole set; stage it if all entries pass. Returns 1 if staged.
 * Kept out of proto_poll(): inlined there (with the class check) it slowed the
 * loop that takes received bytes - under garbage at near the line rate the
 * receive ring then lost 139 bytes instead of 109, a request right after it
 * among them (tests/system/reliability/test_serial_garbage.py). */
static __attribute__((noinline)) uint8_t do_set(uint8_t seq, const uint8_t *p, uint8_t n)
{
    uint8_t status = ST_OK, bad = 0xFF;
    /* Each entry is staged as it passes; a set refused midway is simply not
     * submitted (the staged copy is free: no set is pending here). */
    struct params *s = params_stage_begin();
    for (uint8_t k = 0; k < n && status == ST_OK; k++) {
        uint8_t id = p[3u * k];
        if (id >= PARAM_COUNT) {
            status = ST_E_UNKNOWN_ID;
        } else {
            for (uint8_t j = 0; j < k; j++)
                if (p[3u * j] == id)
                    status = ST_E_DUPLICATE_ID;
            int32_t v = params_from_wire(id, get16(p + 3u * k + 1u));
            if (status == ST_OK && !params_in_range(id, v))
                status = ST_E_RANGE;
            params_put(s, id, v);
        }
        if (status != ST_OK)
            bad = k;
    }
    if (status == ST_OK) {
        status = submit_staged(1);
        /* bad_index: the entry of the locked parameter - there is one: the set
         * was staged from params_live, so only an entry of the request changes
         * a value; 0xFF for the schedule */
        if (status == ST_E_LOCKED)
            for (bad = 0; p[3u * bad] != locked_id; bad++)
                ;
    }
    if (status != ST_OK) {
        reply(MSG_PARAM_SET, seq, values_reply(status, bad, p, n, 3));
        return 0;
    }
    return 1;
}

/* Stage the newest valid record (the staged copy is free: no set is pending). */
static uint8_t do_load(uint8_t seq)
{
    uint8_t status = ST_E_BUSY;
    if (!storage_saving()) {
        uint8_t flags;
        load_slot = storage_load(params_stage_begin(), &flags, &load_seq);
        status = load_slot == STORAGE_NO_SLOT ? ST_E_NO_RECORD : submit_staged(0);
    }
    if (status != ST_OK) {
        storage_reply(MSG_PARAM_LOAD, seq, status, STORAGE_NO_SLOT, 0);
        return 0;
    }
    return 1;
}

static uint8_t do_defaults(uint8_t seq)
{
    params_defaults(params_stage_begin());
    uint8_t status = submit_staged(0);
    if (status != ST_OK) {
        reply_status(MSG_PARAM_DEFAULTS, seq, status);
        return 0;
    }
    return 1;
}

/* Returns the status to remember for a retry of this request. */
static uint8_t do_save(uint8_t seq, uint8_t retry)
{
    if (retry && seq == save_seq && (storage_saving() || save_done))
        return last.status;     /* the save it started still runs: its reply will come */
    if (retry) {                /* repeat the reply of the finished request */
        uint8_t ok = last.status == ST_OK;
        storage_reply(MSG_PARAM_SAVE, seq, last.status, ok ? ee_slot : STORAGE_NO_SLOT, ok ? ee_seq : 0u);
        return last.status;
    }
    if (storage_saving()) {
        storage_reply(MSG_PARAM_SAVE, seq, ST_E_BUSY, STORAGE_NO_SLOT, 0);
        return ST_E_BUSY;
    }
    storage_save_begin(&params_live);   /* no set pending here: params_live is stable */
    save_seq = seq;
    return ST_OK;                       /* replaced by the outcome when the save ends */
}

static void do_telem_rate(uint8_t seq, uint16_t hz)
{
    uint8_t status = ST_OK;
    if (hz > PROTO_TELEM_MAX_HZ) {
        status = ST_E_BAD_VALUE;
    } else {
        telem_period = hz ? (uint16_t)(CONTROL_HZ / hz) : 0u;
        telem_due = now + telem_period;
    }
    R[0] = status;
    put16(R + 1, telem_period);
    reply(MSG_TELEM_RATE, seq, 3);
}

/* duty i16 (law sense), ms u16: bounds here, state in the tick (app_motor_test). */
static uint8_t do_motor_test(int16_t duty, uint16_t ms, uint8_t *reason)
{
    *reason = 0;
    if (duty != 0 && (duty > (int16_t)MT_DUTY_MAX || duty < -(int16_t)MT_DUTY_MAX ||
                      ms == 0 || ms > (uint32_t)MT_TICKS_MAX * 1000u / CONTROL_HZ))
        return ST_E_BAD_VALUE;
    uint16_t ticks = (uint16_t)((uint32_t)ms * CONTROL_HZ / 1000u);
    if (duty != 0 && ticks == 0)
        ticks = 1;
    *reason = app_motor_test(duty, ticks);
    return *reason ? ST_E_REFUSED : ST_OK;
}

/* Handle the ready frame; release it unless its reply waits for a commit. */
static void dispatch(void)
{
    uint8_t type = frame_rx_type(&rx), seq = frame_rx_seq(&rx), len = frame_rx_len(&rx);
    const uint8_t *p = frame_rx_payload(&rx);
    uint16_t crc = frame_rx_crc(&rx);
    if (type > MSG_REQUEST_LAST) {      /* not a request: never answer it */
        frame_rx_release(&rx);
        return;
    }
    uint8_t retry = last.valid && last.seq == seq && last.type == type && last.crc == crc;
    uint8_t status = ST_OK, reason = 0;
    switch (type) {
    case MSG_HELLO:
    case MSG_STATUS:
    case MSG_PARAM_SAVE:
    case MSG_PARAM_LOAD:
    case MSG_PARAM_DEFAULTS:
    case MSG_ARM:
    case MSG_DISARM:
    case MSG_CLEAR_FAULT:
        if (len != 0)
            status = ST_E_BAD_LENGTH;
        break;
    case MSG_PARAM_DESC:
        if (len != 1)
            status = ST_E_BAD_LENGTH;
        break;
    case MSG_PARAM_GET:
        if (len < 1 || len > PROTO_MAX_IDS)
            status = ST_E_BAD_LENGTH;
        break;
    case MSG_PARAM_SET:
        if (len < 3 || len > 3u * PROTO_MAX_IDS || len % 3u)
            status = ST_E_BAD_LENGTH;
        break;
    case MSG_TELEM_RATE:
        if (len != 2)
            status = ST_E_BAD_LENGTH;
        break;
    case MSG_MOTOR_TEST:
        if (len != 4)
            status = ST_E_BAD_LENGTH;
        break;
    default:
        status = ST_E_UNKNOWN_TYPE;
        break;
    }
    if (status != ST_OK) {
        reply_status(type, seq, status);
        last.valid = 0;
        frame_rx_release(&rx);
        return;
    }

    switch (type) {
    case MSG_HELLO:
        do_hello(seq);
        break;
    case MSG_STATUS:
        do_status(seq);
        break;
    case MSG_PARAM_DESC:
        do_desc(seq, p[0]);
        break;
    case MSG_PARAM_GET:
        do_get(seq, p, len);
        break;
    case MSG_PARAM_SET:
        if (do_set(seq, p, (uint8_t)(len / 3u)))
            waiting = W_SET;
        break;
    case MSG_PARAM_SAVE:
        status = do_save(seq, retry);
        break;
    case MSG_PARAM_LOAD:
        if (do_load(seq))
            waiting = W_LOAD;
        break;
    case MSG_PARAM_DEFAULTS:
        if (do_defaults(seq))
            waiting = W_DEFAULTS;
        break;
    case MSG_ARM:
    case MSG_DISARM:
    case MSG_CLEAR_FAULT:
        if (retry) {
            arm_reply(type, seq, last.status, last.reason);
            break;
        }
        reason = type == MSG_ARM ? app_arm() : type == MSG_DISARM ? app_disarm() : app_clear_fault();
        status = reason ? ST_E_REFUSED : ST_OK;
        arm_reply(type, seq, status, reason);
        break;
    case MSG_TELEM_RATE:
        do_telem_rate(seq, get16(p));
        break;
    case MSG_MOTOR_TEST:
        if (retry) {                    /* never start a second pulse for one request */
            arm_reply(type, seq, last.status, last.reason);
            break;
        }
        status = do_motor_test((int16_t)get16(p), get16(p + 2), &reason);
        arm_reply(type, seq, status, reason);
        break;
    }

    if (type == MSG_HELLO) {
        last.valid = 0;          /* a new session: forget the last request */
    } else if (!retry) {
        last.valid = 1;
        last.seq = seq;
        last.type = type;
        last.crc = crc;
        last.status = status;
        last.reason = reason;
    }
    if (waiting == W_NONE)
        frame_rx_release(&rx);
}

/* A staged set was committed by the control interrupt: acknowledge it. */
static void acknowledge_commit(void)
{
    uint8_t type = frame_rx_type(&rx), seq = frame_rx_seq(&rx);
    if (waiting == W_SET)
        reply(type, seq, values_reply(ST_OK, 0xFF, frame_rx_payload(&rx), (uint8_t)(frame_rx_len(&rx) / 3u), 3));
    else if (waiting == W_LOAD) {
        ee_slot = load_slot;
        ee_seq = load_seq;
        storage_reply(type, seq, ST_OK, load_slot, load_seq);
    } else
        reply_status(type, seq, ST_OK);
    waiting = W_NONE;
    frame_rx_release(&rx);
}

static void flush(void)
{
    if (tx_len && app_tx_space() >= tx_len) {
        app_tx_write(tx, tx_len);
        tx_len = 0;
    }
}

static void advance_save(void)
{
    if (storage_saving() && app_ee_ready()) {
        enum storage_step r = storage_save_step();
        if (r != STORAGE_BUSY) {
            uint8_t ok = r == STORAGE_DONE;
            if (ok) {
                ee_slot = storage_save_slot();
                ee_seq = storage_save_seq();
            }
            /* the outcome a retried PARAM_SAVE will be told */
            if (last.valid && last.type == MSG_PARAM_SAVE && last.seq == save_seq)
                last.status = ok ? ST_OK : ST_E_EEPROM;
            save_done = ok ? 1u : 2u;
        }
    }
    if (save_done && tx_len == 0) {
        uint8_t ok = save_done == 1u;
        storage_reply(MSG_PARAM_SAVE, save_seq, ok ? ST_OK : ST_E_EEPROM,
                      ok ? storage_save_slot() : STORAGE_NO_SLOT, ok ? storage_save_seq() : 0u);
        save_done = 0;
    }
}

static void send_telemetry(void)
{
    if (!telem_period || (int32_t)(now - telem_due) < 0)
        return;
    telem_due += telem_period;
    if ((int32_t)(now - telem_due) >= 0)    /* fell behind: keep the rate, not the backlog */
        telem_due = now + telem_period;
    uint8_t n = TELEMETRY_PAYLOAD + FRAME_OVERHEAD;
    if (tx_len || app_tx_space() < n) {
        SAT_INC16(telem_dropped);
        telem_seq++;
        return;
    }
    struct telemetry t;
    memset(&t, 0, sizeof t);
    app_telemetry(&t);
    uint8_t *p = tel + FRAME_HEADER;
    put16(p, telem_seq);
    put32(p + 2, t.tick);
    put16(p + 6, (uint16_t)t.phi);
    put16(p + 8, (uint16_t)t.alpha);
    put16(p + 10, (uint16_t)t.phi_rate);
    put16(p + 12, (uint16_t)t.alpha_rate);
    put16(p + 14, (uint16_t)t.command);
    put16(p + 16, (uint16_t)t.wheel_rpm);
    p[18] = t.state;
    put16(p + 19, t.faults);
    put16(p + 21, t.cycles);
    app_tx_write(tel, frame_finish(tel, MSG_TELEMETRY, (uint8_t)telem_seq, TELEMETRY_PAYLOAD));
    telem_seq++;
}

/* Tell a listening host that the firmware (re)started, and how. */
static void announce_boot(void)
{
    if (!boot_announce || tx_len)
        return;
    struct proto_app_status s;
    memset(&s, 0, sizeof s);
    app_status(&s);
    R[0] = PROTO_VERSION;
    R[1] = boot_flags;
    R[2] = s.reset_cause;
    R[3] = ee_slot;
    put16(R + 4, ee_seq);
    tx_len = frame_finish(tx, MSG_BOOT, 0, 6);
    boot_announce = 0;
}

void proto_poll(uint32_t tick_now)
{
    now = tick_now;
    announce_boot();
    flush();
    if (waiting != W_NONE && !params_pending() && tx_len == 0)
        acknowledge_commit();
    flush();
    advance_save();
    flush();
    send_telemetry();
    for (uint8_t budget = PROTO_RX_BUDGET; budget; ) {
        flush();
        if (tx_len || waiting != W_NONE)
            break;
        if (rx.ready) {
            dispatch();
            continue;
        }
        uint8_t b;
        if (!app_rx_byte(&b)) {
            if (rx.total && (uint32_t)(now - last_rx) >= PROTO_RX_IDLE_TICKS) {
                frame_rx_idle(&rx);
                continue;
            }
            break;
        }
        last_rx = now;
        frame_rx_feed(&rx, b);
        budget--;
    }
}

uint8_t proto_boot(void)
{
    frame_rx_init(&rx);
    tx_len = 0;
    waiting = W_NONE;
    memset(&last, 0, sizeof last);
    save_done = 0;
    telem_period = telem_seq = telem_dropped = 0;
    now = last_rx = telem_due = 0;

    uint8_t flags = 0;
    uint16_t seq = 0;
    ee_slot = storage_load(&params_live, &flags, &seq);
    ee_seq = seq;
    if (ee_slot == STORAGE_NO_SLOT) {
        params_defaults(&params_live);
        flags |= BOOT_DEFAULTS;
    }
    boot_flags = flags;
    boot_announce = 1;
    return flags;
}

uint8_t proto_boot_flags(void)
{
    return boot_flags;
}

uint16_t proto_telem_period(void)
{
    return telem_period;
}

uint16_t proto_telem_dropped(void)
{
    return telem_dropped;
}
