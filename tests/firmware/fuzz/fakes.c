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

/* Pending: the dispatcher still calls up for the link's bytes and the
 * EEPROM's readiness; fake_hal answers (hal.h). */
uint8_t app_rx_byte(uint8_t *b) { return hal_rx_byte(b); }
uint8_t app_tx_space(void) { return hal_tx_space(); }
void app_tx_write(const uint8_t *p, uint8_t n) { hal_tx_write(p, n); }
uint8_t app_ee_ready(void) { return hal_ee_ready(); }

/* The control state machine, reduced: INIT -> SPINUP -> READY -> BALANCING. */
uint8_t app_arm(void) { if (state < 3) state++; return 0; }
uint8_t app_disarm(void) { state = 0; return 0; }
uint8_t app_clear_fault(void) { return 0; }
uint8_t app_motor_test(int16_t duty, uint16_t ticks) { (void)duty; (void)ticks; return 0; }
uint8_t app_state(void) { return state; }

void app_telemetry(struct telemetry *t)
{
    memset(t, 0, sizeof *t);
    t->tick = fake_hal.ticks;
    t->state = state;
}

void app_status(struct proto_app_status *s)
{
    memset(s, 0, sizeof *s);
    s->state = state;
    s->uptime = fake_hal.ticks;
}

void app_identity(struct proto_app_identity *id)
{
    memset(id, 0, sizeof *id);
    id->build_id = 1;
    strcpy(id->version, "fuzz");
    strcpy(id->mcu, "atmega128");
}

