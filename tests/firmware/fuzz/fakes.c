/* fakes.c - see fakes.h.  Same contract as tests/firmware/unit/test_proto.c's fakes. */
#include <stdlib.h>
#include <string.h>

#include "fakes.h"
#include "logic/proto.h"
#include "logic/storage.h"

uint8_t fake_ee[4096];
unsigned fake_tx_room = 128;
int fake_ee_write_ticks;

static uint8_t rxq[1 << 17];
static size_t rx_head, rx_tail;
static uint8_t txq[1 << 20];
static size_t txn;
static int ee_busy;
static uint8_t state;
static uint32_t ticks;

void fakes_reset(void)
{
    memset(fake_ee, 0xFF, sizeof fake_ee);
    rx_head = rx_tail = txn = 0;
    fake_tx_room = 128;
    fake_ee_write_ticks = 0;
    ee_busy = 0;
    state = 0;
    ticks = 0;
}

void fakes_rx(const uint8_t *p, size_t n)
{
    if (n > sizeof rxq - rx_head)
        n = sizeof rxq - rx_head;
    memcpy(rxq + rx_head, p, n);
    rx_head += n;
}

size_t fakes_tx_take(uint8_t *out, size_t cap)
{
    size_t n = txn < cap ? txn : cap;
    memcpy(out, txq, n);
    txn = 0;
    return n;
}

void fakes_tick(void)
{
    ticks++;
    if (ee_busy)
        ee_busy--;
}

static uint8_t fake_ee_ready(void);

static uint8_t fake_rx_byte(uint8_t *b)
{
    if (rx_tail == rx_head)
        return 0;
    *b = rxq[rx_tail++];
    return 1;
}

static uint8_t fake_tx_space(void) { return (uint8_t)(fake_tx_room > 255 ? 255 : fake_tx_room); }

static void fake_tx_write(const uint8_t *p, uint8_t n)
{
    if (n > fake_tx_space())
        abort();                        /* the contract: never more than the free space */
    if (txn + n <= sizeof txq) {
        memcpy(txq + txn, p, n);
        txn += n;
    }
}

/* The control state machine, reduced: INIT -> SPINUP -> READY -> BALANCING. */
static uint8_t fake_arm(void) { if (state < 3) state++; return 0; }
static uint8_t fake_disarm(void) { state = 0; return 0; }
static uint8_t fake_clear_fault(void) { return 0; }
static uint8_t fake_motor_test(int16_t duty, uint16_t ticks) { (void)duty; (void)ticks; return 0; }
static uint8_t fake_state(void) { return state; }

static void fake_telemetry(struct msg_telemetry *t)
{
    memset(t, 0, sizeof *t);
    t->tick = ticks;
    t->state = state;
}

static void fake_status(struct msg_status *s)
{
    memset(s, 0, sizeof *s);
    s->state = state;
    s->uptime = ticks;
}

static void fake_identity(struct proto_identity *id)
{
    memset(id, 0, sizeof *id);
    id->build_id = 1;
    strcpy(id->version, "fuzz");
    strcpy(id->mcu, "atmega128");
}


uint8_t app_ee_read(uint16_t addr) { return addr < sizeof fake_ee ? fake_ee[addr] : 0xFF; }

void app_ee_write(uint16_t addr, uint8_t v)
{
    if (!fake_ee_ready())
        abort();                        /* the contract: only when ready */
    if (addr >= sizeof fake_ee)
        abort();
    fake_ee[addr] = v;
    ee_busy = fake_ee_write_ticks;
}

static uint8_t fake_ee_ready(void) { return ee_busy == 0; }

const struct proto_ops fake_ops = {
    .rx_byte = fake_rx_byte,
    .tx_space = fake_tx_space,
    .tx_write = fake_tx_write,
    .ee_ready = fake_ee_ready,
    .arm = fake_arm,
    .disarm = fake_disarm,
    .clear_fault = fake_clear_fault,
    .motor_test = fake_motor_test,
    .state = fake_state,
    .telemetry = fake_telemetry,
    .status = fake_status,
    .identity = fake_identity,
};
