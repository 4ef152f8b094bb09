#include <avr/interrupt.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <string.h>
#include <util/atomic.h>
#include <util/crc16.h>

#include "app.h"
#include "config.h"
#include "drv/eeprom_io.h"
#include "drv/motors.h"
#include "drv/reset.h"
#include "drv/stack.h"
#include "drv/status.h"
#include "drv/tick.h"
#include "drv/uart.h"
#include "hal.h"
#include "identity.h"
#include "logic/capture.h"
#include "logic/cart.h"
#include "logic/handoff.h"
#include "logic/motortest.h"
#include "logic/params.h"
#include "logic/proto.h"
#include "logic/saturate.h"
#include "logic/storage.h"

_Static_assert(sizeof(struct recovery_record) <= RESET_KEEP_SIZE, "reset record does not fit");
_Static_assert(SUP_TH_GIMBAL == THERMAL_GIMBAL && SUP_TH_WHEEL == THERMAL_WHEEL,
               "thermal flag bits differ between the driver and the supervisor");

/* Two configurations: the tick uses cfg[cfg_active]; app_poll() prepares the other. */
static struct cart_config cfg[2];
static volatile uint8_t cfg_active;
static volatile uint8_t cfg_next_ready;

static struct cart cart;

/* Command handshake between the protocol (main loop) and the tick. */
static volatile uint8_t cmd_pending;
static volatile uint8_t cmd_done;
static volatile uint8_t cmd_result;

/* Motor-test handshake (logic/motortest.h), like the command one: the tick
 * starts the test in the state of that very tick. */
static struct motortest mtest;
static volatile uint8_t mt_pending;
static volatile uint8_t mt_done;
static volatile uint8_t mt_result;
static int16_t mt_duty;
static uint16_t mt_ticks;

/* The capture (logic/capture.h) in the spare RAM below the stack; its
 * channels' sources, in capture_record's order.  The duties are those given
 * to the bridges (apply_motors), 0 when a bridge brakes or coasts, or the
 * gimbal's is held disconnected for a reversal (drv/motors.h). */
static struct capture cap;
static int16_t given_gimbal, given_wheel;   /* set only while a capture records */
static uint8_t gimbal_held;                 /* gimbal_drive() held the channel this tick */
static const int16_t *const cap_src[CAP_NCH] = {
    &cart.last.phi, &cart.last.alpha, &given_gimbal, &given_wheel,
    &cart.wheel_count, &cart.last.wheel_rpm, &cart.last.u, &cart.last.phi_rate,
};

/* For telemetry and status: the last tick's number is hal_ticks() and its
 * duration tick_cycles_last() - the main loop runs only between ticks, when
 * both are those of the tick that made cart.last. */
static uint16_t deadline_misses;

/* Reset counters by cause, kept in the last 10 EEPROM bytes (u16 each,
 * 0xFFFF = erased = 0): POR, EXT, BOR, WDT, JTAG.  The EEPROM is written
 * only once the supply has been up for EE_SETTLE_TICKS (config.h), byte by
 * byte from the main loop.  Until then - and through any reset but a
 * power-on - the counts live in .noinit RAM with a check word, so a reset
 * that comes before they reach the EEPROM is still counted: the next boot
 * starts from the kept counts, not from the EEPROM's older ones. */
#define EE_RESETS (EE_SIZE - 10u)
#define RESETS_N 5u
static struct resets_kept {
    uint16_t n[RESETS_N];
    uint16_t check;            /* CRC-CCITT of n, seeded with RESETS_SEED */
} resets_kept __attribute__((section(".noinit")));
#define RESETS_SEED 0x5243u
static uint16_t resets[RESETS_N];
static uint8_t resets_dirty;   /* bit k: counter k to write back */
static uint8_t resets_byte;    /* next byte of the counter being written */

static void sensors_to_cart(const struct tick_sensors *s, struct cart_in *in)
{
    in->tilt_raw = s->enc.tilt;
    in->tilt_at_index = s->enc.tilt_at_index;
    in->index_count = s->enc.index_seen;
    in->tilt_errors = s->enc.tilt_errors;
    in->gimbal_raw = s->enc.gimbal;
    in->gimbal_errors = s->enc.gimbal_errors;
    in->wheel_edges = s->wheel_edges;
    in->thermal = s->thermal;
}

static void apply_motors(const struct cart_out *o)
{
    /* Outside BALANCING only a bring-up pulse drives the gimbal, and its duty
     * is within the encoder's edge budget by construction (logic/motortest.c). */
    if (o->gimbal_mode == GIMBAL_DRIVE)
        gimbal_held = gimbal_drive(o->gimbal_duty);
    else if (o->gimbal_mode == GIMBAL_COAST)
        gimbal_coast();
    else
        gimbal_brake();
    /* Zero duty coasts the flywheel: the LMD18201 at PWM low with BRAKE low
     * shorts the winding, which would brake the wheel whenever the speed
     * loop asks for nothing (its energy would go into the bridge). */
    if (o->wheel_mode == WHEEL_RUN && o->wheel_duty != 0)
        flywheel_drive(o->wheel_duty);
    else
        flywheel_coast();
}

/* A recording tick's part, out of line: an idle tick pays only the check. */
static __attribute__((noinline)) void capture_record(uint32_t tick)
{
    const struct cart_out *out = &cart.last;
    /* the duties the bridges got: none when braked, coasting, or (the gimbal)
     * held disconnected for a reversal's tick (drv/motors.h) */
    given_gimbal = out->gimbal_mode == GIMBAL_DRIVE && !gimbal_held ? out->gimbal_duty : 0;
    given_wheel = out->wheel_mode == WHEEL_RUN ? out->wheel_duty : 0;
    capture_tick(&cap, tick);
}

void app_tick(const struct tick_sensors *s)
{
    /* Parameters and the configuration derived from them change together
     * (logic/handoff.h).  The local flag first: most ticks then skip the call. */
    if (handoff_commit_due(&cfg_next_ready, params_pending)) {
        params_commit_pending();
        cfg_active ^= 1u;
        cfg_next_ready = 0;
    }

    /* static, like rec below: the tick's only scratch; off the stack,
     * app_tick needs no frame (its set-up with interrupts off, and Y) */
    static struct cart_in in;
    sensors_to_cart(s, &in);
    in.deadline_missed = s->deadline_missed;
    if (in.deadline_missed)
        SAT_INC16(deadline_misses);
    in.cmd = cmd_pending;

    cart_tick(&cart, &cfg[cfg_active], &in);
    if (mt_pending) {
        mt_result = motortest_start(&mtest, cart.last.state, mt_duty, mt_ticks);
        mt_pending = 0;
        mt_done = 1;
    }
    /* idle (ticks_left == 0) the call would return at once: skip it (the
     * call and its arguments cost more than the check) */
    if (mtest.ticks_left)
        motortest_tick(&mtest, &cfg[cfg_active], &cart.last);
    const struct cart_out *out = &cart.last;
    apply_motors(out);
    if (cap.st.state == CAP_RUNNING)
        capture_record(s->tick);

    if (in.cmd != SUP_CMD_NONE) {
        cmd_result = out->result;
        cmd_pending = SUP_CMD_NONE;
        cmd_done = 1;
    }

    /* The record a watchdog or brown-out reset finds (recovery.h); every
     * 8th tick is fresh enough and keeps its CRC out of most ticks.  Which
     * 8th: one without a flywheel block step (the longest ticks otherwise
     * had both; the first store after boot is at tick 5). */
    if (flywheel_idle_tick(&cart.fw)) {
        /* all RESET_KEEP_SIZE bytes are stored: the record and zeros after it */
        static union {
            struct recovery_record r;
            uint8_t b[RESET_KEEP_SIZE];
        } rec;
        cart_record(&cart, &rec.r);
        reset_keep_store(rec.b);
    }

    /* bit 9 of the tick count, from its second byte: `s->tick & 512u` made
     * avr-gcc shift all 32 bits nine times */
    uint8_t blink = (uint8_t)(s->tick >> 8) & 2u;
    led_set(out->state == SUP_BALANCING || (out->state != SUP_FAULT && blink));
}

/* ---- the protocol's operations (logic/proto.h: struct proto_ops) ------- */

static uint8_t op_state(void)
{
    uint8_t st;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { st = cart.last.state; }
    return st;
}

/* Hand a command to the next tick and wait for its verdict (one tick, at
 * most ~1 ms: the receive ring holds several ms of input meanwhile). */
static uint8_t request(uint8_t cmd)
{
    cmd_done = 0;
    cmd_pending = cmd;
    while (!cmd_done)
        sleep_mode();
    return cmd_result == SUP_R_OK ? 0u : cmd_result;
}

/* ARM starts the flywheel from INIT (SPINUP), and balances from READY.
 * DISARM stops balancing (READY, flywheel kept running) and, from any
 * other state, stops the flywheel (INIT). */
static uint8_t op_arm(void)
{
    return request(op_state() == SUP_INIT ? SUP_CMD_SPIN : SUP_CMD_ARM);
}

static uint8_t op_disarm(void)
{
    return request(op_state() == SUP_BALANCING ? SUP_CMD_DISARM : SUP_CMD_STOP);
}

static uint8_t op_clear_fault(void) { return request(SUP_CMD_CLEAR); }

static uint8_t op_motor_test(int16_t duty, uint16_t ticks)
{
    mt_duty = duty;
    mt_ticks = ticks;
    mt_done = 0;
    mt_pending = 1;
    while (!mt_done)
        sleep_mode();
    return mt_result == SUP_R_OK ? 0u : mt_result;
}


/* The capture (logic/capture.h): no lock, so that it never delays a tick. */
static uint8_t op_capture_start(uint8_t mask, uint8_t decimate, uint16_t records)
{
    return capture_start(&cap, mask, decimate, records, cap_src);
}

static void op_capture_status(struct msg_capture_status *s) { capture_status(&cap, s); }

static uint8_t op_capture_read(uint16_t first, uint8_t *out, uint8_t max)
{
    return capture_read(&cap, first, out, max);
}

static void op_telemetry(struct msg_telemetry *t)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        t->tick = hal_ticks();
        t->phi = cart.last.phi;
        t->alpha = cart.last.alpha;
        t->phi_rate_q8 = cart.last.phi_rate;
        t->alpha_rate_q8 = cart.last.alpha_rate;
        t->command = cart.last.gimbal_duty;
        t->wheel_rpm = cart.last.wheel_rpm;
        t->state = cart.last.state;
        t->faults = cart.last.fault;
        t->cycles = tick_cycles_last();
    }
}

static void op_status(struct msg_status *s)
{
    struct uart_stats u;
    uart_get_stats(&u);
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        s->state = cart.last.state;
        s->faults = cart.last.fault;
        s->uptime = hal_ticks();
        s->deadline_misses = deadline_misses;
        s->encoder_errors = supervisor_encoder_errors(&cart.sup);
        s->tilt_ref = cart.last.tilt_ref;
    }
    s->reset_cause = reset_cause();
    s->uart_frame_errors = u.framing;
    s->uart_overruns = sat_add16(u.overrun, u.rx_full);
    memcpy(s->resets, resets, sizeof resets);
    uint16_t used = stack_high_water();
    uint16_t room = stack_room();
    s->stack_free = room > used ? (uint16_t)(room - used) : 0u;
}

static void op_identity(struct proto_identity *id)
{
    id->build_id = pgm_read_dword(&fw_identity.build_id);
    memcpy_P(id->version, fw_identity.version, sizeof id->version);
    id->version[sizeof id->version - 1] = '\0';
    strcpy_P(id->mcu, PSTR("atmega128"));
}

/* The link's bytes and the EEPROM's readiness are hal.h's own functions. */
static const struct proto_ops proto_ops = {
    .rx_byte = hal_rx_byte,
    .tx_space = hal_tx_space,
    .tx_write = hal_tx_write,
    .ee_ready = hal_ee_ready,
    .arm = op_arm,
    .disarm = op_disarm,
    .clear_fault = op_clear_fault,
    .motor_test = op_motor_test,
    .capture_start = op_capture_start,
    .capture_status = op_capture_status,
    .capture_read = op_capture_read,
    .state = op_state,
    .telemetry = op_telemetry,
    .status = op_status,
    .identity = op_identity,
};

/* ---- start-up and main loop ------------------------------------------- */

static uint16_t resets_check(const uint16_t n[RESETS_N])
{
    const uint8_t *p = (const uint8_t *)n;
    uint16_t crc = RESETS_SEED;
    for (uint8_t i = 0; i < 2u * RESETS_N; i++)
        crc = _crc_ccitt_update(crc, p[i]);
    return crc;
}

static void resets_boot(void)
{
    uint8_t cause = reset_cause();
    /* the kept counts are the truth unless the RAM was lost (power-on) or
     * does not check (a brown-out deep enough to corrupt it) */
    uint8_t kept = !(cause & RESET_PORF) && resets_check(resets_kept.n) == resets_kept.check;
    for (uint8_t k = 0; k < RESETS_N; k++) {
        uint16_t a = (uint16_t)(EE_RESETS + 2u * k);
        uint16_t ee = (uint16_t)(hal_ee_read(a) | ((uint16_t)hal_ee_read((uint16_t)(a + 1u)) << 8));
        if (ee == 0xFFFFu)
            ee = 0;
        uint16_t n = kept ? resets_kept.n[k] : ee;
        if (((cause >> k) & 1u) && n < 0xFFFEu)
            n++;                            /* saturates: 0xFFFF reads as erased */
        if (n != ee)
            resets_dirty |= (uint8_t)(1u << k);
        resets[k] = n;
    }
    memcpy(resets_kept.n, resets, sizeof resets);
    resets_kept.check = resets_check(resets);
}

static void resets_poll(void)
{
    if (!resets_dirty || hal_ticks() < EE_SETTLE_TICKS || storage_saving() || !hal_ee_ready())
        return;
    uint8_t k = 0;
    while (!((resets_dirty >> k) & 1u))
        k++;
    uint16_t a = (uint16_t)(EE_RESETS + 2u * k + resets_byte);
    hal_ee_write(a, (uint8_t)(resets[k] >> (8u * resets_byte)));   /* ready: it starts */
    if (++resets_byte == 2u) {
        resets_byte = 0;
        resets_dirty &= (uint8_t)~(1u << k);
    }
}

void app_init(void)
{
    /* the parameter boot: the newest valid EEPROM record, else the defaults;
     * the dispatcher reports what was found (BOOT frame, STATUS) */
    proto_init(&proto_ops);
    proto_boot(storage_boot(&params_live));
    cart_configure(&cfg[0], &params_live);
    cfg_active = 0;

    struct tick_sensors s;
    memset(&s, 0, sizeof s);
    enc_snapshot(&s.enc);
    struct cart_in in;
    sensors_to_cart(&s, &in);
    cart_init(&cart, &cfg[0], &in);
    motortest_init(&mtest);
    uint16_t spare;
    int16_t *buf = spare_ram(&spare);
    capture_init(&cap, buf, spare / 2u);

    uint8_t kept[RESET_KEEP_SIZE];
    struct recovery_record rec;
    bool have = reset_keep_load(kept);
    memcpy(&rec, kept, sizeof rec);
    cart_recover(&cart, &cfg[0], &in, reset_cause(), have ? &rec : 0);
    apply_motors(&cart.last);
    resets_boot();
}

void app_poll(void)
{
    proto_poll(hal_ticks());
    /* next_ready before pending, or a set can be lost (logic/handoff.h) */
    if (handoff_prepare_due(&cfg_next_ready, params_pending)) {
        cart_configure(&cfg[cfg_active ^ 1u], params_staged_values());
        cfg_next_ready = 1;
    }
    resets_poll();
}
