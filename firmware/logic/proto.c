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

#include "logic/capture.h"
#include "logic/frame.h"
#include "logic/msg.h"
#include "logic/motortest.h"
#include "logic/params.h"
#include "logic/saturate.h"
#include "logic/schedule.h"
#include "logic/storage.h"
#include "logic/supervisor.h"

enum wait { W_NONE, W_SET, W_LOAD, W_DEFAULTS };

static const struct proto_ops *ops;
static struct frame_rx rx;
/* The reply being built: its payload as the layout's struct (msg.h). */
static struct __attribute__((packed)) {
    uint8_t head[FRAME_HEADER];
    union {
        uint8_t bytes[FRAME_MAX_PAYLOAD + FRAME_OVERHEAD - FRAME_HEADER];
        struct msg_identity identity;
        struct msg_status status;
        struct msg_param_desc param_desc;
        struct msg_values values;
        struct msg_storage storage;
        struct msg_arm_result arm_result;
        struct msg_telem_rate telem_rate;
        struct msg_capture_status capture_status;
        struct msg_capture_data capture_data;
        struct msg_boot boot;
    } p;
} tx;
typedef char proto_tx_size_check[sizeof tx == FRAME_MAX ? 1 : -1];
static uint8_t tx_len;                  /* reply waiting for transmit space */
static struct __attribute__((packed)) {
    uint8_t head[FRAME_HEADER];
    struct msg_telemetry t;
    uint8_t crc[FRAME_OVERHEAD - FRAME_HEADER];
} tel;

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

/* The request being handled (dispatch() -> its handler). */
struct request {
    uint8_t type, seq, len, retry;
    const uint8_t *p;
    uint8_t status, reason;             /* remembered for a retry */
};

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

static void reply(uint8_t type, uint8_t seq, uint8_t len)
{
    tx_len = frame_finish((uint8_t *)&tx, (uint8_t)(type | MSG_REPLY), seq, len);
}

static void reply_status(uint8_t type, uint8_t seq, uint8_t status)
{
    tx.p.bytes[0] = status;
    reply(type, seq, 1);
}

/* status, bad_index, then (id, value in force) per requested id. */
static uint8_t values_reply(uint8_t status, uint8_t bad, const uint8_t *ids, uint8_t n, uint8_t stride)
{
    tx.p.values.status = status;
    tx.p.values.bad_index = bad;
    struct msg_values_entry *e = (struct msg_values_entry *)(tx.p.bytes + MSG_SIZE_values);
    for (uint8_t k = 0; k < n; k++, ids += stride, e++) {
        uint8_t id = *ids;
        e->id = id;
        e->value = id < PARAM_COUNT ? (uint16_t)params_get(&params_live, id) : 0u;
    }
    return (uint8_t)(MSG_SIZE_values + MSG_ENTRY_values * n);
}

static void storage_reply(uint8_t type, uint8_t seq, uint8_t status, uint8_t slot, uint16_t rseq)
{
    tx.p.storage.status = status;
    tx.p.storage.slot = slot;
    tx.p.storage.seq = rseq;
    reply(type, seq, MSG_SIZE_storage);
}

static void arm_reply(uint8_t type, uint8_t seq, uint8_t status, uint8_t reason)
{
    tx.p.arm_result.status = status;
    tx.p.arm_result.reason = reason;
    tx.p.arm_result.state = ops->state();
    reply(type, seq, MSG_SIZE_arm_result);
}

static uint8_t do_hello(struct request *q)
{
    struct proto_identity id;
    memset(&id, 0, sizeof id);
    ops->identity(&id);
    id.version[sizeof id.version - 1u] = 0;
    id.mcu[sizeof id.mcu - 1u] = 0;
    struct msg_identity *r = &tx.p.identity;
    r->status = ST_OK;
    r->proto_version = PROTO_VERSION;
    r->build_id = id.build_id;
    r->f_cpu = BOARD_F_CPU_HZ;
    r->control_hz = CONTROL_HZ;
    r->param_count = PARAM_COUNT;
    r->table_hash = params_table_hash();
    r->max_payload = FRAME_MAX_PAYLOAD;
    r->telem_max_hz = PROTO_TELEM_MAX_HZ;
    uint8_t n = MSG_SIZE_identity;
    n = (uint8_t)(n + put_str(tx.p.bytes + n, id.version, sizeof id.version));
    n = (uint8_t)(n + put_str(tx.p.bytes + n, id.mcu, sizeof id.mcu));
    reply(MSG_HELLO, q->seq, n);
    return W_NONE;
}

static uint8_t do_status(struct request *q)
{
    struct msg_status *r = &tx.p.status;
    memset(r, 0, sizeof *r);
    ops->status(r);
    r->status = ST_OK;
    /* fault: the lowest latched flag as a code (bit number + 1, 0 = none);
     * every flag is in faults */
    for (uint8_t b = 0; b < 16u; b++)
        if ((r->faults >> b) & 1u) {
            r->fault = (uint8_t)(b + 1u);
            break;
        }
    r->boot_flags = boot_flags;
    r->crc_errors = rx.crc_errors;
    r->frame_errors = rx.frame_errors;
    r->telem_dropped = telem_dropped;
    r->ee_seq = ee_seq;
    r->ee_slot = ee_slot;
    reply(MSG_STATUS, q->seq, MSG_SIZE_status);
    return W_NONE;
}

static uint8_t do_desc(struct request *q)
{
    uint8_t id = q->p[0];
    struct msg_param_desc *r = &tx.p.param_desc;
    memset(r, 0, MSG_SIZE_param_desc + 2u);
    r->id = id;
    r->count = PARAM_COUNT;
    if (id >= PARAM_COUNT) {
        r->status = ST_E_UNKNOWN_ID;
        reply(MSG_PARAM_DESC, q->seq, MSG_SIZE_param_desc + 2u);  /* empty name and unit */
        return W_NONE;
    }
    struct param_desc d;
    params_desc(id, &d);
    r->status = ST_OK;
    r->type = d.type;
    r->q = d.q;
    r->min = (uint16_t)d.min;
    r->max = (uint16_t)d.max;
    r->def = (uint16_t)d.def;
    r->cls = d.cls;
    uint8_t n = MSG_SIZE_param_desc;
    n = (uint8_t)(n + put_str(tx.p.bytes + n, d.name, sizeof d.name));
    n = (uint8_t)(n + put_str(tx.p.bytes + n, d.unit, sizeof d.unit));
    reply(MSG_PARAM_DESC, q->seq, n);
    return W_NONE;
}

static uint8_t do_get(struct request *q)
{
    const uint8_t *ids = q->p;
    uint8_t n = q->len;
    uint8_t status = ST_OK, bad = 0xFF;
    for (uint8_t k = 0; k < n; k++)
        if (ids[k] >= PARAM_COUNT) {
            status = ST_E_UNKNOWN_ID;
            bad = k;
            break;
        }
    reply(MSG_PARAM_GET, q->seq, values_reply(status, bad, ids, n, 1));
    return W_NONE;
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
    if (ops->state() == SUP_BALANCING) {
        locked_id = params_staged_idle_change();
        if (locked_id < PARAM_COUNT)
            return ST_E_LOCKED;
    }
    if (check_schedule && sched_check(params_staged_values()) != SCHED_OK)
        return ST_E_BAD_VALUE;
    params_stage_submit();
    return ST_OK;
}

/* Validate the whole set; stage it if all entries pass (W_SET), else reply.
 * Kept out of proto_poll(): inlined there (with the class check) it slowed the
 * loop that takes received bytes - under garbage at near the line rate the
 * receive ring then lost 139 bytes instead of 109, a request right after it
 * among them (tests/system/reliability/test_serial_garbage.py). */
static __attribute__((noinline)) uint8_t do_set(struct request *q)
{
    const uint8_t *p = q->p;
    uint8_t n = (uint8_t)(q->len / MSG_ENTRY_param_sets);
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
        reply(MSG_PARAM_SET, q->seq, values_reply(status, bad, p, n, MSG_ENTRY_param_sets));
        return W_NONE;
    }
    return W_SET;
}

/* Stage the newest valid record (the staged copy is free: no set is pending). */
static uint8_t do_load(struct request *q)
{
    uint8_t status = ST_E_BUSY;
    if (!storage_saving()) {
        uint8_t flags;
        load_slot = storage_load(params_stage_begin(), &flags, &load_seq);
        status = load_slot == STORAGE_NO_SLOT ? ST_E_NO_RECORD : submit_staged(0);
    }
    if (status != ST_OK) {
        storage_reply(MSG_PARAM_LOAD, q->seq, status, STORAGE_NO_SLOT, 0);
        return W_NONE;
    }
    return W_LOAD;
}

static uint8_t do_defaults(struct request *q)
{
    params_defaults(params_stage_begin());
    uint8_t status = submit_staged(0);
    if (status != ST_OK) {
        reply_status(MSG_PARAM_DEFAULTS, q->seq, status);
        return W_NONE;
    }
    return W_DEFAULTS;
}

/* q->status: the status to remember for a retry of this request. */
static uint8_t do_save(struct request *q)
{
    uint8_t seq = q->seq;
    if (q->retry && seq == save_seq && (storage_saving() || save_done)) {
        q->status = last.status;    /* the save it started still runs: its reply will come */
        return W_NONE;
    }
    if (q->retry) {                 /* repeat the reply of the finished request */
        uint8_t ok = last.status == ST_OK;
        storage_reply(MSG_PARAM_SAVE, seq, last.status, ok ? ee_slot : STORAGE_NO_SLOT, ok ? ee_seq : 0u);
        q->status = last.status;
        return W_NONE;
    }
    if (storage_saving()) {
        storage_reply(MSG_PARAM_SAVE, seq, ST_E_BUSY, STORAGE_NO_SLOT, 0);
        q->status = ST_E_BUSY;
        return W_NONE;
    }
    storage_save_begin(&params_live);   /* no set pending here: params_live is stable */
    save_seq = seq;
    return W_NONE;                      /* ST_OK, replaced by the outcome when the save ends */
}

static uint8_t do_telem_rate(struct request *q)
{
    uint16_t hz = get16(q->p);
    uint8_t status = ST_OK;
    if (hz > PROTO_TELEM_MAX_HZ) {
        status = ST_E_BAD_VALUE;
    } else {
        telem_period = hz ? (uint16_t)(CONTROL_HZ / hz) : 0u;
        telem_due = now + telem_period;
    }
    tx.p.telem_rate.status = status;
    tx.p.telem_rate.period = telem_period;
    reply(MSG_TELEM_RATE, q->seq, MSG_SIZE_telem_rate);
    return W_NONE;
}

/* ARM, DISARM, CLEAR_FAULT: a retry is answered from the first reply. */
static uint8_t do_arm(struct request *q)
{
    if (q->retry) {
        arm_reply(q->type, q->seq, last.status, last.reason);
        return W_NONE;
    }
    q->reason = q->type == MSG_ARM ? ops->arm() : q->type == MSG_DISARM ? ops->disarm() : ops->clear_fault();
    q->status = q->reason ? ST_E_REFUSED : ST_OK;
    arm_reply(q->type, q->seq, q->status, q->reason);
    return W_NONE;
}

/* duty i16 (law sense), ms u16: bounds here, state in the tick (ops->motor_test). */
static uint8_t do_motor_test(struct request *q)
{
    if (q->retry) {                     /* never start a second pulse for one request */
        arm_reply(q->type, q->seq, last.status, last.reason);
        return W_NONE;
    }
    int16_t duty = (int16_t)get16(q->p);
    uint16_t ms = get16(q->p + 2);
    if (duty != 0 && (duty > (int16_t)MT_DUTY_MAX || duty < -(int16_t)MT_DUTY_MAX ||
                      ms == 0 || ms > (uint32_t)MT_TICKS_MAX * 1000u / CONTROL_HZ)) {
        q->status = ST_E_BAD_VALUE;
    } else {
        uint16_t ticks = (uint16_t)((uint32_t)ms * CONTROL_HZ / 1000u);
        if (duty != 0 && ticks == 0)
            ticks = 1;
        q->reason = ops->motor_test(duty, ticks);
        q->status = q->reason ? ST_E_REFUSED : ST_OK;
    }
    arm_reply(q->type, q->seq, q->status, q->reason);
    return W_NONE;
}

/* CAPTURE (start or stop), CAPTURE_STATUS: the capture's status after it;
 * CAPTURE_READ: values, of a capture that is not recording. */
#define PROTO_CAPTURE_VALUES ((FRAME_MAX_PAYLOAD - MSG_SIZE_capture_data) / MSG_ENTRY_capture_data)
static uint8_t do_capture(struct request *q)
{
    uint8_t status = ST_OK, len = MSG_SIZE_capture_status;
    if (q->type == MSG_CAPTURE)         /* a retry reports the first attempt's verdict */
        status = q->status = q->retry ? last.status : ops->capture_start(q->p[0], q->p[1], get16(q->p + 2));
    ops->capture_status(&tx.p.capture_status);
    if (q->type == MSG_CAPTURE_READ) {
        uint16_t first = get16(q->p);
        uint8_t n = 0;
        status = ST_E_BUSY;
        if (tx.p.capture_status.state != CAP_RUNNING) {
            n = ops->capture_read(first, tx.p.bytes + MSG_SIZE_capture_data, PROTO_CAPTURE_VALUES);
            status = n ? ST_OK : ST_E_RANGE;
        }
        tx.p.capture_data.first = first;
        len = (uint8_t)(MSG_SIZE_capture_data + MSG_ENTRY_capture_data * n);
    }
    tx.p.bytes[0] = status;
    reply(q->type, q->seq, len);
    return W_NONE;
}

/* The request's payload: n entries of `entry` bytes after `fixed`, NMIN <= n <= NMAX,
 * or (no entries) exactly `fixed` bytes. */
static uint8_t length_ok(uint8_t len, uint8_t fixed, uint8_t entry, uint8_t nmin, uint8_t nmax)
{
    if (!entry)
        return len == fixed;
    return len >= fixed + entry * nmin && len <= fixed + entry * nmax && (uint8_t)(len - fixed) % entry == 0;
}

/* The ready frame's handler (msg_table.h), after its length rule:
 * W_* of the handled request, or its length refused (ST_E_BAD_LENGTH) or type
 * unknown (ST_E_UNKNOWN_TYPE) in q->status. */
#define W_REFUSED 0xFFu
static uint8_t handle(struct request *q)
{
    switch (q->type) {
#define PROTO_CASE_(NAME, TYPE, REQ, NMIN, NMAX, REP, HANDLER)                     \
    case MSG_##NAME:                                                               \
        if (!length_ok(q->len, MSG_SIZE_##REQ, MSG_ENTRY_##REQ, NMIN, NMAX))       \
            break;                                                                 \
        return HANDLER(q);
    MSG_REQUESTS(PROTO_CASE_)
#undef PROTO_CASE_
    default:
        q->status = ST_E_UNKNOWN_TYPE;
        return W_REFUSED;
    }
    q->status = ST_E_BAD_LENGTH;
    return W_REFUSED;
}

/* Handle the ready frame; release it unless its reply waits for a commit. */
static void dispatch(void)
{
    struct request q;
    q.type = frame_rx_type(&rx);
    q.seq = frame_rx_seq(&rx);
    q.len = frame_rx_len(&rx);
    q.p = frame_rx_payload(&rx);
    uint16_t crc = frame_rx_crc(&rx);
    if (q.type > MSG_REQUEST_LAST) {    /* not a request: never answer it */
        frame_rx_release(&rx);
        return;
    }
    q.retry = last.valid && last.seq == q.seq && last.type == q.type && last.crc == crc;
    q.status = ST_OK;
    q.reason = 0;
    uint8_t w = handle(&q);
    if (w == W_REFUSED) {
        reply_status(q.type, q.seq, q.status);
        last.valid = 0;
        frame_rx_release(&rx);
        return;
    }
    waiting = w;

    if (q.type == MSG_HELLO) {
        last.valid = 0;          /* a new session: forget the last request */
    } else if (!q.retry) {
        last.valid = 1;
        last.seq = q.seq;
        last.type = q.type;
        last.crc = crc;
        last.status = q.status;
        last.reason = q.reason;
    }
    if (waiting == W_NONE)
        frame_rx_release(&rx);
}

/* A staged set was committed by the control interrupt: acknowledge it. */
static void acknowledge_commit(void)
{
    uint8_t type = frame_rx_type(&rx), seq = frame_rx_seq(&rx);
    if (waiting == W_SET)
        reply(type, seq, values_reply(ST_OK, 0xFF, frame_rx_payload(&rx),
                                      (uint8_t)(frame_rx_len(&rx) / MSG_ENTRY_param_sets), MSG_ENTRY_param_sets));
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
    if (tx_len && ops->tx_space() >= tx_len) {
        ops->tx_write((const uint8_t *)&tx, tx_len);
        tx_len = 0;
    }
}

static void advance_save(void)
{
    if (storage_saving() && ops->ee_ready()) {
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
    if (tx_len || ops->tx_space() < sizeof tel) {
        SAT_INC16(telem_dropped);
        telem_seq++;
        return;
    }
    memset(&tel.t, 0, sizeof tel.t);
    ops->telemetry(&tel.t);
    tel.t.seq = telem_seq;
    ops->tx_write((const uint8_t *)&tel, frame_finish((uint8_t *)&tel, MSG_TELEMETRY, (uint8_t)telem_seq,
                                                      MSG_SIZE_telemetry));
    telem_seq++;
}

/* Tell a listening host that the firmware (re)started, and how. */
static void announce_boot(void)
{
    if (!boot_announce || tx_len)
        return;
    memset(&tx.p.status, 0, sizeof tx.p.status);
    ops->status(&tx.p.status);          /* for its reset_cause: the reply buffer is free */
    uint8_t cause = tx.p.status.reset_cause;
    struct msg_boot *r = &tx.p.boot;
    r->proto_version = PROTO_VERSION;
    r->boot_flags = boot_flags;
    r->reset_cause = cause;
    r->ee_slot = ee_slot;
    r->ee_seq = ee_seq;
    tx_len = frame_finish((uint8_t *)&tx, MSG_BOOT, 0, MSG_SIZE_boot);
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
    /* the receive loop's one operation, loaded once: the loop runs per byte */
    uint8_t (*rx_byte)(uint8_t *) = ops->rx_byte;
    for (uint8_t budget = PROTO_RX_BUDGET; budget; ) {
        flush();
        if (tx_len || waiting != W_NONE)
            break;
        if (rx.ready) {
            dispatch();
            continue;
        }
        uint8_t b;
        if (!rx_byte(&b)) {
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

void proto_init(const struct proto_ops *o)
{
    ops = o;
}

void proto_boot(struct storage_boot found)
{
    frame_rx_init(&rx);
    tx_len = 0;
    waiting = W_NONE;
    memset(&last, 0, sizeof last);
    save_done = 0;
    telem_period = telem_seq = telem_dropped = 0;
    now = last_rx = telem_due = 0;
    boot_flags = found.flags;
    ee_slot = found.slot;
    ee_seq = found.seq;
    boot_announce = 1;
}

uint16_t proto_telem_period(void)
{
    return telem_period;
}

uint16_t proto_telem_dropped(void)
{
    return telem_dropped;
}
