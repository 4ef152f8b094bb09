/*
 * bench_main.c - cycle counts of the protocol code as built for the AVR, in
 * simavr (run: .venv/bin/python tests/firmware/avr/bench.py).  Timer1 counts CPU
 * cycles (prescaler 1); each result is printed on USART0.  hal.h and the
 * dispatcher's operations are minimal stand-ins (tests/firmware/unit/fake_hal.c's
 * EEPROM and link buffers would not fit the AVR's RAM): the figures are the
 * protocol modules' own.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <string.h>

#include "hal.h"
#include "logic/frame.h"
#include "logic/params.h"
#include "logic/proto.h"
#include "logic/storage.h"

static uint8_t rxq[160];
static uint8_t rx_head, rx_tail;
static uint8_t ee[4096 / 16];           /* only the slots are used: 0x010..0x10F */

/* hal.h, reduced to what the protocol modules use: the link's receive queue,
 * a transmit ring that is never full, an EEPROM that is always ready. */
uint8_t hal_rx_byte(uint8_t *b)
{
    if (rx_tail == rx_head)
        return 0;
    *b = rxq[rx_tail++];
    return 1;
}
uint8_t hal_tx_space(void) { return 255; }
void hal_tx_write(const uint8_t *p, uint8_t n) { (void)p; (void)n; }
uint8_t hal_ee_ready(void) { return 1; }
uint8_t hal_ee_read(uint16_t a) { return a >= 0x10 && a < 0x110 ? ee[a - 0x10] : 0xFF; }
void hal_ee_write(uint16_t a, uint8_t v) { if (a >= 0x10 && a < 0x110) ee[a - 0x10] = v; }

static uint8_t fake_arm(void) { return 0; }
static uint8_t fake_disarm(void) { return 0; }
static uint8_t fake_clear_fault(void) { return 0; }
static uint8_t fake_motor_test(int16_t duty, uint16_t ticks) { (void)duty; (void)ticks; return 0; }
static uint8_t fake_state(void) { return 1; }
static void fake_telemetry(struct msg_telemetry *t) { memset(t, 1, sizeof *t); }
static void fake_status(struct msg_status *s) { memset(s, 2, sizeof *s); }
static void fake_identity(struct proto_identity *id) { memset(id, 0, sizeof *id); strcpy(id->mcu, "atmega128"); }

static const struct proto_ops ops = {
    .rx_byte = hal_rx_byte,
    .tx_space = hal_tx_space,
    .tx_write = hal_tx_write,
    .ee_ready = hal_ee_ready,
    .arm = fake_arm,
    .disarm = fake_disarm,
    .clear_fault = fake_clear_fault,
    .motor_test = fake_motor_test,
    .state = fake_state,
    .telemetry = fake_telemetry,
    .status = fake_status,
    .identity = fake_identity,
};

static void put(char c)
{
    while (!(UCSR0A & (1 << UDRE0)))
        ;
    UDR0 = c;
}

static void report(const char *what, uint32_t cycles)
{
    while (*what)
        put(*what++);
    put(' ');
    char d[11];
    uint8_t n = 0;
    do {
        d[n++] = (char)('0' + cycles % 10);
        cycles /= 10;
    } while (cycles);
    while (n)
        put(d[--n]);
    put('\n');
}

/* Cycles of the code between start() and stop(): Timer1 at clk/1, overflows counted by polling
 * only around short sections, so each measured call must stay under 65536 * 8 cycles: clk/8
 * for the long ones. */
static uint8_t slow;
static void start(uint8_t long_run)
{
    slow = long_run;
    TCCR1B = 0;
    TCNT1 = 0;
    TIFR = (1 << TOV1);
    TCCR1B = long_run ? (1 << CS11) : (1 << CS10);
}
static uint32_t stop(void)
{
    uint16_t t = TCNT1;
    TCCR1B = 0;
    uint32_t c = t;
    if (TIFR & (1 << TOV1))
        c = 0xFFFFFFFFu;    /* overflowed: measurement invalid */
    return slow ? c * 8u : c;
}

/* Stack depth: paint the free RAM below the stack, run, find the lowest byte touched. */
extern uint8_t __heap_start;
static uint8_t *paint_top;
static void paint(void)
{
    uint8_t *sp = (uint8_t *)SP;
    paint_top = sp - 8;                 /* leave this function's own frame alone */
    for (uint8_t *p = &__heap_start; p < paint_top; p++)
        *p = 0xAA;
}
static uint16_t depth(void)
{
    uint8_t *p = &__heap_start;
    while (p < paint_top && *p == 0xAA)
        p++;
    return (uint16_t)(paint_top - p) + 8u;
}

static void queue(uint8_t type, uint8_t seq, const uint8_t *payload, uint8_t len)
{
    static uint8_t f[FRAME_MAX];
    memcpy(f + FRAME_HEADER, payload, len);
    uint8_t n = frame_finish(f, type, seq, len);
    rx_head = rx_tail = 0;
    memcpy(rxq, f, n);
    rx_head = n;
}

int main(void)
{
    UBRR0L = 3;
    UCSR0B = (1 << TXEN0);
    memset(ee, 0xFF, sizeof ee);

    proto_init(&ops);
    paint();
    start(0);
    proto_boot(storage_boot(&params_live));   /* app_init()'s parameter boot */
    report("proto_boot_blank_eeprom", stop());
    report("stack_boot_bytes", depth());

    start(0);
    params_commit_pending();
    report("commit_nothing_pending", stop());
    params_stage_begin();
    params_stage_submit();
    proto_init(&ops);
    paint();
    start(0);
    params_commit_pending();
    report("commit_pending_set", stop());
    report("stack_commit_bytes", depth());

    start(0);
    proto_poll(1);
    report("poll_first_sends_boot_frame", stop());
    start(0);
    proto_poll(1);
    report("poll_idle", stop());

    queue(MSG_STATUS, 1, 0, 0);
    proto_init(&ops);
    paint();
    start(0);
    proto_poll(2);
    report("poll_status_request", stop());
    report("stack_status_request_bytes", depth());

    /* a PARAM_SET of as many parameters as fit (validated, staged) */
    uint8_t p[3 * PROTO_MAX_IDS];
    uint8_t n = 0;
    for (uint8_t id = 0; id < PARAM_COUNT && id < PROTO_MAX_IDS; id++) {
        int32_t v = params_get(&params_live, id);
        p[n++] = id;
        p[n++] = (uint8_t)v;
        p[n++] = (uint8_t)((uint16_t)v >> 8);
    }
    queue(MSG_PARAM_SET, 2, p, n);
    proto_init(&ops);
    paint();
    start(0);
    proto_poll(3);
    report("poll_set_all_params_validate_stage", stop());
    report("stack_set_bytes", depth());
    params_commit_pending();
    start(0);
    proto_poll(4);
    report("poll_set_ack_after_commit", stop());

    uint8_t hz[2] = {200, 0};
    queue(MSG_TELEM_RATE, 3, hz, 2);
    proto_poll(5);
    start(0);
    proto_poll(5 + CONTROL_HZ / 200);
    report("poll_telemetry_frame", stop());
    hz[0] = 0;
    queue(MSG_TELEM_RATE, 4, hz, 2);
    proto_poll(100);

    /* save: the longest step */
    queue(MSG_PARAM_SAVE, 5, 0, 0);
    proto_poll(101);
    uint32_t worst = 0;
    uint16_t deepest = 0;
    for (uint16_t t = 0; t < STORAGE_RECORD_LEN + 2; t++) {
        paint();
        start(1);
        proto_poll(102 + t);
        uint32_t c = stop();
        uint16_t d = depth();
        worst = c > worst ? c : worst;
        deepest = d > deepest ? d : deepest;
    }
    report("poll_save_step_worst", worst);
    report("stack_save_step_bytes", deepest);

    queue(MSG_PARAM_LOAD, 6, 0, 0);
    proto_init(&ops);
    paint();
    start(1);
    proto_poll(200);
    report("poll_load_request", stop());
    report("stack_load_bytes", depth());
    params_commit_pending();
    proto_poll(201);

    /* receiver worst case: nested false frames that all end on the same byte, so
     * one byte makes the receiver reject and rescan each of them */
    static struct frame_rx rx;
    frame_rx_init(&rx);
    static uint8_t adv[FRAME_MAX];
    memset(adv, 0x00, sizeof adv);
    for (uint8_t k = 0; 3u * k + 2u < FRAME_MAX - FRAME_OVERHEAD; k++) {
        adv[3 * k] = FRAME_SYNC0;
        adv[3 * k + 1] = FRAME_SYNC1;
        adv[3 * k + 2] = (uint8_t)(FRAME_MAX_PAYLOAD - 3u * k);
    }
    for (uint8_t i = 0; i + 1u < FRAME_MAX; i++)
        frame_rx_feed(&rx, adv[i]);
    start(1);
    frame_rx_feed(&rx, adv[FRAME_MAX - 1]);
    report("rx_worst_single_byte", stop());
    report("rx_worst_crc_errors", rx.crc_errors);

    /* typical: one byte of a frame */
    frame_rx_init(&rx);
    start(0);
    frame_rx_feed(&rx, FRAME_SYNC0);
    report("rx_one_byte", stop());

    report("end", 0);
    while (!(UCSR0A & (1 << TXC0)))
        ;
    cli();
    sleep_cpu();
    for (;;)
        ;
}
