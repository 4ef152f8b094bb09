/* fake_proto_ops.c - see fake_proto_ops.h. */
#include "fake_proto_ops.h"

#include <stdio.h>
#include <string.h>

#include "hal.h"
#include "logic/params.h"
#include "logic/storage.h"
#include "logic/supervisor.h"

struct fake_app fake_app;

void fake_app_reset(void)
{
    memset(&fake_app, 0, sizeof fake_app);
}

static void log_request(const char *line)
{
    if (fake_app.log_requests)
        fprintf(stderr, "%s\n", line);
}

static uint8_t fake_arm(void)
{
    fake_app.arm_calls++;
    log_request("arm");
    if (fake_app.arm_reason)
        return fake_app.arm_reason;
    if (fake_app.arm_to != FAKE_ARM_STEP)
        fake_app.state = fake_app.arm_to;
    else if (fake_app.state < SUP_BALANCING)
        fake_app.state++;
    return 0;
}

static uint8_t fake_disarm(void)
{
    fake_app.disarm_calls++;
    log_request("disarm");
    fake_app.state = fake_app.disarm_to;
    return 0;
}

static uint8_t fake_clear_fault(void)
{
    fake_app.clear_calls++;
    log_request("clear_fault");
    return 0;
}

static uint8_t fake_motor_test(int16_t duty, uint16_t ticks)
{
    fake_app.mt_calls++;
    fake_app.mt_duty = duty;
    fake_app.mt_ticks = ticks;
    if (fake_app.log_requests)
        fprintf(stderr, "motor_test %d %u\n", duty, ticks);
    return fake_app.mt_reason;
}

static uint8_t fake_capture_start(uint8_t mask, uint8_t decimate, uint16_t records)
{
    fake_app.cap_calls++;
    fake_app.cap_mask = mask;
    fake_app.cap_decimate = decimate;
    fake_app.cap_records = records;
    if (fake_app.log_requests)
        fprintf(stderr, "capture %u %u %u\n", mask, decimate, records);
    return fake_app.cap_reason;
}

static void fake_capture_status(struct msg_capture_status *s)
{
    *s = fake_app.cap_status;
}

static uint8_t fake_capture_read(uint16_t first, uint8_t *out, uint8_t max)
{
    uint8_t n = 0;
    for (uint32_t k = first; k < fake_app.cap_values && n < max; k++, n++) {
        out[2 * n] = (uint8_t)k;
        out[2 * n + 1] = (uint8_t)(k >> 8);
    }
    return n;
}

static uint8_t fake_state(void)
{
    return fake_app.state;
}

static void fake_telemetry(struct msg_telemetry *t)
{
    memset(t, 0, sizeof *t);
    t->tick = hal_ticks();
    t->state = fake_app.state;
    if (fake_app.telemetry)
        fake_app.telemetry(t);
}

static void fake_status(struct msg_status *s)
{
    *s = fake_app.status;
    s->state = fake_app.state;
    s->uptime = hal_ticks();
}

static void fake_identity(struct proto_identity *id)
{
    *id = fake_app.identity;
}

const struct proto_ops fake_proto_ops = {
    .rx_byte = hal_rx_byte,
    .tx_space = hal_tx_space,
    .tx_write = hal_tx_write,
    .ee_ready = hal_ee_ready,
    .arm = fake_arm,
    .disarm = fake_disarm,
    .clear_fault = fake_clear_fault,
    .motor_test = fake_motor_test,
    .capture_start = fake_capture_start,
    .capture_status = fake_capture_status,
    .capture_read = fake_capture_read,
    .state = fake_state,
    .telemetry = fake_telemetry,
    .status = fake_status,
    .identity = fake_identity,
};

uint8_t fake_app_boot(void)
{
    struct storage_boot found = storage_boot(&params_live);
    proto_init(&fake_proto_ops);
    proto_boot(found);
    return found.flags;
}
