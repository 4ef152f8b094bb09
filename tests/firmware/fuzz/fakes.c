/* fakes.c - see fakes.h.  Same contract as tests/firmware/unit/test_proto.c's fakes. */
#include <stdlib.h>
#include <string.h>

#include "fakes.h"
#include "logic/proto.h"
#include "logic/storage.h"

static uint8_t state;

void fakes_reset(void)
{
    fake_hal_reset();
    state = 0;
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
    t->tick = fake_hal.ticks;
    t->state = state;
}

static void fake_status(struct msg_status *s)
{
    memset(s, 0, sizeof *s);
    s->state = state;
    s->uptime = fake_hal.ticks;
}

static void fake_identity(struct proto_identity *id)
{
    memset(id, 0, sizeof *id);
    id->build_id = 1;
    strcpy(id->version, "fuzz");
    strcpy(id->mcu, "atmega128");
}


/* The link and the EEPROM are fake_hal's own (hal.h). */
const struct proto_ops fake_ops = {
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
