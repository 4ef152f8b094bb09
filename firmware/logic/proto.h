/*
 * proto.h - the host-link dispatcher: bytes in, reply frames out
 * (docs/protocol.md).  Pure C99; runs in the main loop and never waits.
 *
 * Integration (main loop / drivers / control interrupt):
 *
 *   storage_boot(&params_live, ..) before sei(): parameters from the EEPROM
 *                                  (or the defaults), storage.h
 *   proto_init(&ops);              the integration's operations (struct proto_ops)
 *   proto_boot(found);             dispatcher state reset, told what the boot found
 *   for (;;) proto_poll(tick);     main loop, at least once per control tick
 *   params_commit_pending();       first thing in every control tick (ISR),
 *                                  armed or not: a PARAM_SET / LOAD / DEFAULTS
 *                                  is acknowledged only after that commit, and
 *                                  the dispatcher handles nothing else meanwhile
 *
 * proto_poll() only moves bytes when the rings have them or room for them,
 * so it returns quickly; an EEPROM save advances one byte per call when
 * ops->ee_ready().  A reply is queued only when all of it fits, so the
 * transmit ring must be able to report at least FRAME_MAX (103) bytes free
 * when empty (128 bytes is a good size); receive ring: 64 bytes or more.
 * Measured costs on the AVR: tests/firmware/avr/bench.py.
 */
#ifndef GYROCART_PROTO_H
#define GYROCART_PROTO_H

#include <stdint.h>

#include "config.h"
#include "logic/msg.h"
#include "logic/storage.h"

/* PROTO_VERSION: msg_table.h */
#define PROTO_TELEM_MAX_HZ   200u
#define PROTO_MAX_IDS        (MSG_MAX_IDS + 0u)   /* entries in one PARAM_GET / PARAM_SET (msg_table.h) */
#define PROTO_RX_IDLE_TICKS  (CONTROL_HZ / 20u)   /* 50 ms: a partial frame is dropped */
/* Received bytes examined per proto_poll() call at most: the main loop comes
 * back (to kick the watchdog, to derive configurations) even while a flood
 * of garbage arrives faster than it can be examined; what the receive ring
 * cannot hold meanwhile is dropped and counted as an overrun. */
#define PROTO_RX_BUDGET      32u

/* Message types: MSG_<NAME> from msg_table.h (msg.h); the ranges: */
#define MSG_REQUEST_LAST    0x3Fu   /* requests are 0x00..0x3F; others are never answered */
#define MSG_REPLY           0x80u   /* reply type = request type | MSG_REPLY: 0x80..0xBF */

/* Status codes: first byte of every reply. */
#define ST_OK               0u
#define ST_E_UNKNOWN_TYPE   1u
#define ST_E_BAD_LENGTH     2u
#define ST_E_UNKNOWN_ID     3u
#define ST_E_RANGE          4u
#define ST_E_DUPLICATE_ID   5u
#define ST_E_BUSY           6u
#define ST_E_NO_RECORD      7u
#define ST_E_EEPROM         8u
#define ST_E_REFUSED        9u
#define ST_E_BAD_VALUE      10u
#define ST_E_LOCKED         11u     /* PARAM_SET: an IDLE-class parameter would change while BALANCING */

/* ---- what the dispatcher needs of the integration (handed to proto_init) -- */

/* What this image is (from fw_identity in flash, and the MCU name). */
struct proto_identity {
    uint32_t build_id;
    char version[24];           /* NUL-terminated */
    char mcu[16];               /* NUL-terminated, e.g. "atmega128" */
};

struct proto_ops {
    /* Take one byte from the UART receive ring: 1 if there was one. */
    uint8_t (*rx_byte)(uint8_t *byte);
    /* Free bytes in the UART transmit ring. */
    uint8_t (*tx_space)(void);
    /* Queue n bytes (n <= tx_space()) and make sure the transmitter runs. */
    void (*tx_write)(const uint8_t *bytes, uint8_t n);
    /* 1 when the EEPROM can take the next byte of a save (storage.h). */
    uint8_t (*ee_ready)(void);

    /* Requests to the control state machine: 0 accepted, else a reason code
     * (defined by the control code, sent to the host as is). */
    uint8_t (*arm)(void);
    uint8_t (*disarm)(void);
    uint8_t (*clear_fault)(void);
    /* Start (duty != 0) or stop (duty 0) a gimbal motor test of `ticks`
     * control ticks; duty and ticks are within MT_DUTY_MAX / MT_TICKS_MAX
     * (checked by the dispatcher).  0 accepted, else a reason code. */
    uint8_t (*motor_test)(int16_t duty, uint16_t ticks);
    /* Capture (logic/capture.h): start (mask != 0; a ST_* status) or stop
     * (mask 0, always ST_OK); its status fields but status; up to `max`
     * values from index `first` on into `out` (their count: 0 for none). */
    uint8_t (*capture_start)(uint8_t mask, uint8_t decimate, uint16_t records);
    void (*capture_status)(struct msg_capture_status *s);
    uint8_t (*capture_read)(uint16_t first, uint8_t *out, uint8_t max);
    /* Controller state, as in telemetry. */
    uint8_t (*state)(void);

    /* The most recent complete control tick, copied consistently (e.g. with
     * interrupts off for the copy; main-loop context): every field but seq. */
    void (*telemetry)(struct msg_telemetry *t);
    /* The STATUS fields kept outside the dispatcher: state, faults, tilt_ref,
     * reset_cause, uptime, uart_frame_errors, uart_overruns, encoder_errors,
     * deadline_misses, resets, stack_free.  The dispatcher zeroes the reply
     * before and fills the rest after, so a field left alone is 0. */
    void (*status)(struct msg_status *s);
    void (*identity)(struct proto_identity *id);
};

/* ---- the dispatcher ------------------------------------------------------ */

/* The integration's operations (kept by pointer: static storage). */
void proto_init(const struct proto_ops *ops);

/* Reset the dispatcher after the parameter boot (app_init(): storage_boot()
 * put the parameters into params_live), with what that boot found, which the
 * BOOT frame and STATUS report. */
void proto_boot(struct storage_boot found);

/* Do what can be done now: send waiting replies, acknowledge a committed
 * set, advance a save, send due telemetry, handle received frames. */
void proto_poll(uint32_t tick_now);

/* Telemetry period in ticks (0 = off). */
uint16_t proto_telem_period(void);
/* Telemetry frames dropped for lack of transmit space. */
uint16_t proto_telem_dropped(void);

#endif
