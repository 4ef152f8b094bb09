/*
 * fake_proto_ops.h - the dispatcher's operations (struct proto_ops) on the
 * host, for every test program that runs proto.c: the unit test, the fuzz
 * targets and the stand-in pty device.  The link and the EEPROM are
 * fake_hal's (the table points at hal.h's functions, as app.c's does); the
 * control side is a small fake whose answers and snapshots are plain data in
 * fake_app, set and read by the test directly.
 */
#ifndef GYROCART_FAKE_PROTO_OPS_H
#define GYROCART_FAKE_PROTO_OPS_H

#include <stdint.h>

#include "logic/proto.h"

/* arm_to: an accepted ARM moves one state up, from INIT to BALANCING at most. */
#define FAKE_ARM_STEP 0xFFu

struct fake_app {
    uint8_t state;              /* ops->state(), and the state in telemetry and STATUS */
    uint8_t arm_to;             /* the state an accepted ARM leads to (or FAKE_ARM_STEP) */
    uint8_t disarm_to;          /* the state DISARM leads to */
    uint8_t arm_reason;         /* ARM's answer: 0 accepted, else the reason */
    uint8_t mt_reason;          /* MOTOR_TEST's answer */
    int log_requests;           /* 1: each request to the control side as a line on stderr */
    /* what the dispatcher asked for */
    int arm_calls, disarm_calls, clear_calls, mt_calls;
    int mt_duty;
    unsigned mt_ticks;
    /* STATUS: these fields, with state and uptime (hal_ticks()) filled in */
    struct msg_status status;
    struct proto_identity identity;
    /* CAPTURE: the answer to a start, the status reported (status field not
     * used), the values a read gives (value k = k, cap_values of them) */
    uint8_t cap_reason;
    int cap_calls, cap_mask, cap_decimate, cap_records;
    struct msg_capture_status cap_status;
    uint16_t cap_values;
    /* telemetry's channels: called with the snapshot zeroed but for tick
     * (hal_ticks()) and state; 0 leaves them zero */
    void (*telemetry)(struct msg_telemetry *t);
};

extern struct fake_app fake_app;
extern const struct proto_ops fake_proto_ops;

/* Everything zero (state INIT, ARM and DISARM to INIT, no telemetry channels). */
void fake_app_reset(void);

/* The start-up of app_init() on the fakes: the parameters from fake_hal's
 * EEPROM (storage_boot), proto_init(&fake_proto_ops), proto_boot().  Returns
 * the boot flags. */
uint8_t fake_app_boot(void);

#endif
