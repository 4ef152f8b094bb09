/*
 * msg_table.h - every message of the host link, once (docs/protocol.md).
 *
 * This table is the single source of truth for the messages, as
 * param_table.h is for the parameters: the dispatcher's length checks and
 * dispatch (proto.c), the payload structs the handlers fill, and the
 * self-description in the ELF (msg_desc.c) are generated from it; the host
 * builds its codecs from that description, and the message tables of
 * docs/protocol.md are generated from it too.
 *
 * MSG_REQUESTS(X): X(NAME, TYPE, REQ, NMIN, NMAX, REP, HANDLER)
 *   NAME     MSG_<NAME> is the type code; the wire name
 *   TYPE     request type, 0x00..0x3F (the reply is TYPE | MSG_REPLY)
 *   REQ      layout of the request payload
 *   NMIN, NMAX  length rule for a layout with entries (E below): the payload
 *            holds NMIN..NMAX of them; without entries the payload is exactly
 *            the layout (NMIN = NMAX = 1)
 *   REP      layout of the reply payload (status first)
 *   HANDLER  the proto.c function that executes it
 * MSG_UNSOLICITED(X): X(NAME, TYPE, LAYOUT) - frames the firmware sends by itself.
 *
 * MSG_LAYOUTS(L): every layout; MSG_LAYOUT_<name>(F, E) lists its fields in
 * wire order:
 *   F(FIELD, TYPE, N, DOC)  N values of TYPE (U8, U16, U32, I16; little-endian),
 *                      or a NUL-terminated string of at most N bytes (STR,
 *                      only at the end of a layout);
 *   E(FIELD, TYPE, DOC)  a field of the entry that repeats after the F fields;
 *   DOC                its meaning, for docs/protocol.md (no quotes, no |;
 *                      {version} is replaced by PROTO_VERSION).
 * A field's name is the member of struct msg_<layout> (msg.h) and the name
 * the host gives it; a new field goes where it is to be on the wire.  Every
 * list ends in a line "end" after the last entry's backslash, so that an entry
 * is added or removed by one line.
 */
#ifndef GYROCART_MSG_TABLE_H
#define GYROCART_MSG_TABLE_H

/* The protocol's version, in HELLO and BOOT: the host refuses a firmware that
 * says another one than its description (docs/protocol.md).  Bump it when a
 * layout or a rule changes in a way an older host would misread. */
#define PROTO_VERSION 2
#define MSG_MAX_IDS 31      /* entries in one PARAM_GET / PARAM_SET */

#define MSG_REQUESTS(X) \
    X(HELLO,          0x01, none,       1, 1,  identity,   do_hello) \
    X(STATUS,         0x02, none,       1, 1,  status,     do_status) \
    X(PARAM_DESC,     0x10, param_id,   1, 1,  param_desc, do_desc) \
    X(PARAM_GET,      0x11, param_ids,  1, MSG_MAX_IDS, values,     do_get) \
    X(PARAM_SET,      0x12, param_sets, 1, MSG_MAX_IDS, values,     do_set) \
    X(PARAM_SAVE,     0x13, none,       1, 1,  storage,    do_save) \
    X(PARAM_LOAD,     0x14, none,       1, 1,  storage,    do_load) \
    X(PARAM_DEFAULTS, 0x15, none,       1, 1,  ack,        do_defaults) \
    X(ARM,            0x20, none,       1, 1,  arm_result, do_arm) \
    X(DISARM,         0x21, none,       1, 1,  arm_result, do_arm) \
    X(CLEAR_FAULT,    0x22, none,       1, 1,  arm_result, do_arm) \
    X(MOTOR_TEST,     0x23, motor_test, 1, 1,  arm_result, do_motor_test) \
    X(CAPTURE,        0x28, capture,    1, 1,  capture_status, do_capture) \
    X(CAPTURE_STATUS, 0x29, none,       1, 1,  capture_status, do_capture) \
    X(CAPTURE_READ,   0x2A, capture_at, 1, 1,  capture_data, do_capture) \
    X(TELEM_RATE,     0x30, rate,       1, 1,  telem_rate, do_telem_rate) \
    /* end */

#define MSG_UNSOLICITED(X) \
    X(TELEMETRY,      0xC0, telemetry) \
    X(BOOT,           0xC1, boot) \
    /* end */

#define MSG_LAYOUTS(L) \
    L(none) L(identity) L(status) L(param_id) L(param_desc) L(param_ids) \
    L(param_sets) L(values) L(storage) L(ack) L(arm_result) L(motor_test) \
    L(capture) L(capture_status) L(capture_at) L(capture_data) L(capture_record) \
    L(rate) L(telem_rate) L(telemetry) L(boot)

#define MSG_LAYOUT_none(F, E)

/* HELLO reply: what this image is */
#define MSG_LAYOUT_identity(F, E) \
    F(status,        U8,  1, "0") \
    F(proto_version, U8,  1, "{version} (this document)") \
    F(build_id,      U32, 1, "hash of the sources and flags of the image") \
    F(f_cpu,         U32, 1, "CPU clock, Hz") \
    F(control_hz,    U16, 1, "control interrupt rate, Hz") \
    F(param_count,   U8,  1, "number of parameters (ids 0..count-1)") \
    F(table_hash,    U16, 1, "hash of the parameter table's layout (names, types, Q)") \
    F(max_payload,   U8,  1, "96 (FRAME_MAX_PAYLOAD)") \
    F(telem_max_hz,  U8,  1, "200 (PROTO_TELEM_MAX_HZ)") \
    F(fw_version,    STR, 24, "`git describe` of the image") \
    F(mcu,           STR, 16, "e.g. `atmega128`") \
    /* end */

/* STATUS reply: state and counters */
#define MSG_LAYOUT_status(F, E) \
    F(status,            U8,  1, "0") \
    F(state,             U8,  1, "controller state (values defined by the control code)") \
    F(fault,             U8,  1, "lowest latched fault flag as a code: its bit number + 1 (0 = none); all flags in `faults`") \
    F(reset_cause,       U8,  1, "MCUCSR at start-up: bit0 PORF, 1 EXTRF, 2 BORF, 3 WDRF, 4 JTRF") \
    F(boot_flags,        U8,  1, "see below") \
    F(uptime,            U32, 1, "control ticks since start-up") \
    F(crc_errors,        U16, 1, "frames with a wrong CRC") \
    F(frame_errors,      U16, 1, "frames with LEN > 96 or truncated (idle timeout)") \
    F(uart_frame_errors, U16, 1, "USART FE (bad stop bit)") \
    F(uart_overruns,     U16, 1, "received bytes lost: USART DOR plus receive-ring overflow") \
    F(encoder_errors,    U16, 1, "illegal quadrature transitions, all encoders") \
    F(deadline_misses,   U16, 1, "control ticks that overran their period") \
    F(telem_dropped,     U16, 1, "telemetry frames not sent for lack of transmit-ring space") \
    F(resets,            U16, 5, "resets counted by cause: power-on, external (reset pin), brown-out, watchdog, JTAG") \
    F(stack_free,        U16, 1, "bytes of the stack reserve (the top 512) never used since start-up (high-water mark)") \
    F(ee_seq,            U16, 1, "sequence counter of the EEPROM record in use (0 if none)") \
    F(ee_slot,           U8,  1, "slot of that record: 0 = A, 1 = B, 0xFF none") \
    F(faults,            U16, 1, "every latched fault flag (`SUP_F_*` in `firmware/logic/supervisor.h`)") \
    F(tilt_ref,          U8,  1, "tilt reference: 0 none (index not seen yet: no absolute upright), 1 index, 2 estimated after a reset") \
    /* end */

#define MSG_LAYOUT_param_id(F, E) \
    F(id, U8, 1, "the parameter") \
    /* end */

/* PARAM_DESC reply: one parameter's description (min, max, def: raw, 16 bits
 * in the parameter's type) */
#define MSG_LAYOUT_param_desc(F, E) \
    F(status, U8,  1, "0, or `E_UNKNOWN_ID` (then name and unit are empty strings, the other fields 0 but id and count)") \
    F(id,     U8,  1, "as requested") \
    F(count,  U8,  1, "number of parameters") \
    F(type,   U8,  1, "1 u8, 2 u16, 3 i16") \
    F(q,      U8,  1, "fixed-point scale: value = raw / 2^q") \
    F(min,    U16, 1, "raw, in the parameter's type") \
    F(max,    U16, 1, "raw") \
    F(def,    U16, 1, "the default, raw") \
    F(cls,    U8,  1, "class: 0 live, may change while BALANCING; 1 idle, a change while BALANCING is refused") \
    F(name,   STR, 16, "the parameter's name") \
    F(unit,   STR, 12, "unit of the scaled value") \
    /* end */

#define MSG_LAYOUT_param_ids(F, E) \
    E(id, U8, "a parameter id") \
    /* end */

#define MSG_LAYOUT_param_sets(F, E) \
    E(id,    U8, "a parameter id") \
    E(value, U16, "its new raw value, in the parameter's type") \
    /* end */

/* PARAM_GET / PARAM_SET reply: the values in force of the requested ids */
#define MSG_LAYOUT_values(F, E) \
    F(status,    U8, 1, "0, or the error") \
    F(bad_index, U8, 1, "position in the request of the first bad entry, 0xFF if none") \
    E(id,        U8, "the k-th requested id") \
    E(value,     U16, "its raw value in force (0 for an unknown id)") \
    /* end */

/* PARAM_SAVE / PARAM_LOAD reply */
#define MSG_LAYOUT_storage(F, E) \
    F(status, U8,  1, "0, or the error") \
    F(slot,   U8,  1, "0 = A, 1 = B (the record's slot), 0xFF if none") \
    F(seq,    U16, 1, "sequence counter of the record, 0 if none") \
    /* end */

#define MSG_LAYOUT_ack(F, E) \
    F(status, U8, 1, "0, or the error") \
    /* end */

/* ARM, DISARM, CLEAR_FAULT, MOTOR_TEST reply */
#define MSG_LAYOUT_arm_result(F, E) \
    F(status, U8, 1, "0 accepted, or the error") \
    F(reason, U8, 1, "0, or why it was refused (code defined by the control code)") \
    F(state,  U8, 1, "controller state after the request") \
    /* end */

#define MSG_LAYOUT_motor_test(F, E) \
    F(duty, I16, 1, "duty steps in the control law's sense; 0 stops a running pulse") \
    F(ms,   U16, 1, "how long: 1..1000 ms (ignored when duty is 0)") \
    /* end */

/* CAPTURE: start (mask != 0) or stop (mask 0) recording at the tick rate */
#define MSG_LAYOUT_capture(F, E) \
    F(mask,     U8,  1, "channels to record, bit k = the k-th field of `capture_record`; 0 stops a running capture") \
    F(decimate, U8,  1, "record every decimate-th tick, 1..255") \
    F(records,  U16, 1, "records to take, 1..capacity / channels") \
    /* end */

/* CAPTURE, CAPTURE_STATUS reply */
#define MSG_LAYOUT_capture_status(F, E) \
    F(status,     U8,  1, "0, or `E_BAD_VALUE` (mask, decimate or records out of range), `E_BUSY` (a capture runs)") \
    F(state,      U8,  1, "0 never started, 1 recording, 2 done (the records are there to read)") \
    F(mask,       U8,  1, "channels of the capture in force (the last one started)") \
    F(decimate,   U8,  1, "its decimation") \
    F(records,    U16, 1, "records it asked for") \
    F(count,      U16, 1, "records taken so far") \
    F(first_tick, U32, 1, "control tick of the first record (valid once count > 0)") \
    F(capacity,   U16, 1, "i16 values the buffer holds (records * channels at most)") \
    /* end */

#define MSG_LAYOUT_capture_at(F, E) \
    F(first, U16, 1, "index of the first value wanted (records are stored back to back, channels in mask order)") \
    /* end */

/* CAPTURE_READ reply: up to 46 values from `first` on */
#define MSG_LAYOUT_capture_data(F, E) \
    F(status, U8,  1, "0, or `E_BUSY` (still recording), `E_RANGE` (first beyond the values taken; no values follow)") \
    F(first,  U16, 1, "as requested") \
    E(value,  I16, "the captured values from first on, at most 46, fewer at the end") \
    /* end */

/* Not a message: the channels a capture can record, in mask bit order; every
 * channel is an i16 of the tick it was recorded in, in the firmware's units. */
#define MSG_LAYOUT_capture_record(F, E) \
    F(phi,           I16, 1, "tilt, encoder counts") \
    F(alpha,         I16, 1, "gimbal angle, encoder counts") \
    F(gimbal_duty,   I16, 1, "gimbal duty given to the bridge this tick, PWM steps, sign as wired (0 when braked or coasting)") \
    F(wheel_duty,    I16, 1, "flywheel duty given to the bridge this tick, PWM steps (0 when coasting)") \
    F(wheel_count,   I16, 1, "flywheel tachometer edges since start-up (wraps)") \
    F(wheel_rpm,     I16, 1, "flywheel speed, rpm (updated every 16 ticks)") \
    F(u,             I16, 1, "balance law output, duty steps in the law's sense") \
    F(phi_rate_q8,   I16, 1, "tilt rate, counts/tick, Q8") \
    /* end */

#define MSG_LAYOUT_rate(F, E) \
    F(rate_hz, U16, 1, "0 stops the stream, 1..200 starts it") \
    /* end */

#define MSG_LAYOUT_telem_rate(F, E) \
    F(status, U8,  1, "0, or `E_BAD_VALUE` (rate > 200; stream unchanged)") \
    F(period, U16, 1, "ticks between frames in force, 0 = stopped") \
    /* end */

/* TELEMETRY: one control tick's snapshot */
#define MSG_LAYOUT_telemetry(F, E) \
    F(seq,           U16, 1, "telemetry frame counter (+1 per frame sent or dropped; a gap = frames lost)") \
    F(tick,          U32, 1, "control tick of the sample") \
    F(phi,           I16, 1, "tilt, encoder counts") \
    F(alpha,         I16, 1, "gimbal angle, encoder counts") \
    F(phi_rate_q8,   I16, 1, "tilt rate, counts/tick, Q8") \
    F(alpha_rate_q8, I16, 1, "gimbal rate, counts/tick, Q8") \
    F(command,       I16, 1, "gimbal command, PWM duty steps (799 = 100 %)") \
    F(wheel_rpm,     I16, 1, "flywheel speed, rpm") \
    F(state,         U8,  1, "controller state") \
    F(faults,        U16, 1, "fault flags (bits defined by the control code)") \
    F(cycles,        U16, 1, "CPU cycles the control interrupt took") \
    /* end */

/* BOOT: sent once after every start-up */
#define MSG_LAYOUT_boot(F, E) \
    F(proto_version, U8,  1, "{version} (this document)") \
    F(boot_flags,    U8,  1, "as in `STATUS`") \
    F(reset_cause,   U8,  1, "as in `STATUS`") \
    F(ee_slot,       U8,  1, "as in `STATUS`") \
    F(ee_seq,        U16, 1, "as in `STATUS`") \
    /* end */

#endif
