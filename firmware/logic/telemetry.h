/*
 * telemetry.h - one telemetry sample, filled by the control side (a snapshot
 * of one control tick) and sent by the dispatcher (proto.c) as a TELEMETRY
 * frame (docs/protocol.md, which also gives units).
 */
#ifndef GYROCART_TELEMETRY_H
#define GYROCART_TELEMETRY_H

#include <stdint.h>

struct telemetry {
    uint32_t tick;          /* control tick of the sample */
    int16_t phi;            /* tilt, encoder counts */
    int16_t alpha;          /* gimbal angle, encoder counts */
    int16_t phi_rate;       /* counts/tick, Q8 */
    int16_t alpha_rate;     /* counts/tick, Q8 */
    int16_t command;        /* gimbal command, PWM duty steps */
    int16_t wheel_rpm;      /* flywheel speed, rpm */
    uint8_t state;          /* controller state */
    uint16_t faults;        /* fault flags */
    uint16_t cycles;        /* CPU cycles the control interrupt took */
};

#define TELEMETRY_PAYLOAD 23u   /* bytes on the wire, with the u16 frame counter */

#endif
