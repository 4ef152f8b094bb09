/*
 * proto.h - the host-link dispatcher: bytes in, reply frames out
 * (docs/protocol.md).  Pure C99; runs in the main loop and never waits.
 *
 * Integration (main loop / drivers / control interrupt):
 *
 *   proto_boot();                  before sei(): parameters from the EEPROM
 *                                  (or the defaults), dispatcher state reset
 *   for (;;) proto_poll(tick);     main loop, at least once per control tick
 *   params_commit_pending();       first thing in every control tick (ISR),
 *                                  armed or not: a PARAM_SET / LOAD / DEFAULTS
 *                                  is acknowledged only after that commit, and
 *                                  the dispatcher handles nothing else meanwhile
 *
 * and implement the app_* functions below (plus app_ee_* of storage.h).
 * proto_poll() only moves bytes when the rings have them or room for them,
 * so it returns quickly; an EEPROM save advances one byte per call when
 * app_ee_ready().  A reply is queued only when all of it fits, so the
 * transmit ring must be able to report at least FRAME_MAX (103) bytes free
 * when empty (128 bytes is a good size); receive ring: 64 bytes or more.
 * Measured costs on the AVR: tests/firmware/avr/bench.py.
 */
#ifndef GYROCART_PROTO_H
#define GYROCART_PROTO_H

#include <stdint.h>

#include "config.h"
#include "logic/telemetry.h"

#define PROTO_VERSION        2u   /* docs/protocol.md; the host compares it with its own */
#define PROTO_TELEM_MAX_HZ   200u
#define PROTO_MAX_IDS        31u    /* entries in one PARAM_GET / PARAM_SET */
#define PROTO_RX_IDLE_TICKS  (CONTROL_HZ / 20u)   /* 50 ms: a partial frame is dropped */
/* Received bytes examined per proto_poll() call at most: the main loop comes
 * back (to kick the watchdog, to derive configurations) even while a flood
 * of garbage arrives faster than it can be examined; what the receive ring
 * cannot hold meanwhile is dropped and counted as an overrun. */
#define PROTO_RX_BUDGET      32u

/* Message types. */
#define MSG_HELLO           0x01u
#define MSG_STATUS          0x02u
#define MSG_PARAM_DESC      0x10u
#define MSG_PARAM_GET       0x11u
#define MSG_PARAM_SET       0x12u
#define MSG_PARAM_SAVE      0x13u
#define MSG_PARAM_LOAD      0x14u
#define MSG_PARAM_DEFAULTS  0x15u
#define MSG_ARM             0x20u
#define MSG_DISARM          0x21u
#define MSG_CLEAR_FAULT     0x22u
#define MSG_MOTOR_TEST      0x23u   /* bring-up: pulse the gimbal motor (logic/motortest.h) */
#define MSG_TELEM_RATE      0x30u
#define MSG_REQUEST_LAST    0x3Fu   /* requests are 0x00..0x3F; others are never answered */
#define MSG_REPLY           0x80u   /* reply type = request type | MSG_REPLY: 0x80..0xBF */
#define MSG_TELEMETRY       0xC0u   /* unsolicited frames: 0xC0..0xFF */
#define MSG_BOOT            0xC1u   /* unsolicited, once after start-up */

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

/* ---- called by the dispatcher, implemented by the integration ---------- */

/* Take one byte from the UART receive ring: 1 if there was one. */
uint8_t app_rx_byte(uint8_t *byte);
/* Free bytes in the UART transmit ring. */
uint8_t app_tx_space(void);
/* Queue n bytes (n <= app_tx_space()) and make sure the transmitter runs. */
void app_tx_write(const uint8_t *bytes, uint8_t n);

/* Requests to the control state machine: 0 accepted, else a reason code
 * (defined by the control code, sent to the host as is). */
uint8_t app_arm(void);
uint8_t app_disarm(void);
uint8_t app_clear_fault(void);
/* Start (duty != 0) or stop (duty 0) a gimbal motor test of `ticks` control
 * ticks; duty and ticks are within MT_DUTY_MAX / MT_TICKS_MAX (checked by the
 * dispatcher).  0 accepted, else a reason code as for app_arm(). */
uint8_t app_motor_test(int16_t duty, uint16_t ticks);
/* Controller state, as in telemetry. */
uint8_t app_state(void);

/* The most recent complete control tick, copied consistently (e.g. with
 * interrupts off for the copy; main-loop context). */
void app_telemetry(struct telemetry *t);

/* Counters and state kept outside the dispatcher. */
struct proto_app_status {
    uint8_t state;
    uint16_t faults;            /* latched fault flags (SUP_F_*) */
    uint8_t tilt_ref;           /* tilt reference: 0 none, 1 index, 2 restored after a reset */
    uint8_t reset_cause;        /* MCUCSR at start-up */
    uint32_t uptime;            /* control ticks */
    uint16_t uart_frame_errors; /* USART FE */
    uint16_t uart_overruns;     /* USART DOR + receive-ring overflow */
    uint16_t encoder_errors;
    uint16_t deadline_misses;
    uint16_t resets[5];         /* by cause: POR, EXT, BOR, WDT, JTAG */
    uint16_t stack_free;        /* stack bytes never used */
};
void app_status(struct proto_app_status *s);

/* What this image is (from fw_identity in flash, and the MCU name). */
struct proto_app_identity {
    uint32_t build_id;
    char version[24];           /* NUL-terminated */
    char mcu[16];               /* NUL-terminated, e.g. "atmega128" */
};
void app_identity(struct proto_app_identity *id);

/* ---- the dispatcher ------------------------------------------------------ */

/* Load the parameters (newest valid EEPROM record, else the defaults) into
 * params_live and reset the dispatcher.  Returns the boot flags (BOOT_*). */
uint8_t proto_boot(void);

/* Do what can be done now: send waiting replies, acknowledge a committed
 * set, advance a save, send due telemetry, handle received frames. */
void proto_poll(uint32_t tick_now);

/* Boot flags as reported in STATUS. */
uint8_t proto_boot_flags(void);
/* Telemetry period in ticks (0 = off). */
uint16_t proto_telem_period(void);
/* Telemetry frames dropped for lack of transmit space. */
uint16_t proto_telem_dropped(void);

#endif
