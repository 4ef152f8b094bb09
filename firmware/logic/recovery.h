/*
 * recovery.h - what to boot into after a reset: the pure decision.
 *
 * A reset in the middle of balancing (watchdog, brown-out) leaves a cart
 * that is falling and cannot wait for a person.  The glue keeps a small
 * record of the last tick in .noinit RAM (struct recovery_record, checked by
 * the glue with a CRC) and, at start-up, before anything else moves, calls
 * recovery_decide() with it and MCUCSR.  The rules, first match wins
 * (docs/control.md, "Reset policy"):
 *
 *   R1  PORF set, or no valid record                  -> INIT
 *   R2  last state FAULT or FALLEN                    -> FAULT, reasons kept + RESET
 *   R3  last state INIT, SPINUP or READY              -> INIT
 *   R4  last state BALANCING, and all of:
 *         cause is WDRF or BORF, not EXTRF/JTRF (a person or a debugger)
 *         re-arms so far < AUTO_REARM (0 disables)
 *         the tilt reference was absolute (index seen, not itself restored)
 *         last flywheel speed >= wheel_arm
 *         last |phi| < phi_limit
 *                                                     -> BALANCING, restore angles
 *   R5  last state BALANCING otherwise                -> FAULT + RESET
 *   R6  last state out of range                       -> FAULT + RESET
 *
 * FAULT brakes the gimbal and lets the flywheel coast: the cart settles
 * on its tilt stop, which is designed for it.
 */
#ifndef GYROCART_RECOVERY_H
#define GYROCART_RECOVERY_H

#include <stdint.h>

/* MCUCSR bits of the ATmega128 (no <avr/io.h> in pure modules) */
#define RC_PORF  0x01u
#define RC_EXTRF 0x02u
#define RC_BORF  0x04u
#define RC_WDRF  0x08u
#define RC_JTRF  0x10u

/* The .noinit record the glue refreshes every few ticks: the fields alone,
 * the glue seals them with its own magic and CRC (drv/reset.c) and passes
 * validity here. */
struct recovery_record {
    uint8_t state;       /* enum sup_state */
    uint8_t rearms;      /* struct supervisor .rearms */
    uint16_t fault;      /* latched SUP_F_* */
    uint8_t ref_abs;     /* 1: tilt reference came from the index */
    int16_t phi;         /* last phi, counts */
    int16_t alpha;       /* last alpha, counts */
    int16_t wheel_rpm;   /* last flywheel speed */
    int16_t wheel_duty;  /* last flywheel duty (struct flywheel .u) */
};

struct recovery_in {
    uint8_t mcucsr;      /* reset cause as read at start-up */
    uint8_t valid;       /* record CRC and magic good */
    uint8_t last_state;
    uint16_t last_fault;
    uint8_t rearms;
    uint8_t ref_abs;
    int16_t phi;
    int16_t wheel_rpm;
    uint8_t auto_rearm;  /* parameter: allowed consecutive automatic re-arms */
    int16_t phi_limit;   /* parameter */
    int16_t wheel_arm;   /* parameter */
};

struct recovery_out {
    uint8_t state;       /* boot state for supervisor_boot() */
    uint16_t fault;      /* latched reasons for supervisor_boot() */
    uint8_t rearms;      /* for supervisor_boot() */
    uint8_t restore;     /* 1: preset phi, alpha (tilt_restore, gimbal_zero_for) and
                          * the flywheel (flywheel_resume) from the record */
    uint8_t rule;        /* 1..6: which rule decided (reported, and for HIL) */
};

void recovery_decide(const struct recovery_in *in, struct recovery_out *out);

#endif
