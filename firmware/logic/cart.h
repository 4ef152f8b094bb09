/*
 * cart.h - one control tick of the whole cart, composed from the pure
 * modules: encoder counts -> angles (angles.h) -> balance law (control.h),
 * flywheel speed and drive (flywheel.h), supervisor (supervisor.h), and
 * what the motors must do.  Pure C99 and host-tested, so the control
 * interrupt itself (firmware/app.c) only gathers the sensor snapshot, calls
 * cart_tick() and hands the result to the motor drivers.
 *
 * Configuration is derived from the parameters by cart_configure(), which
 * may divide and take time: it runs in the main loop, never in the tick.
 * The tick switches to a new configuration atomically (app.c).
 */
#ifndef GYROCART_CART_H
#define GYROCART_CART_H

#include <stdint.h>

#include "logic/angles.h"
#include "logic/control.h"
#include "logic/flywheel.h"
#include "logic/params.h"
#include "logic/recovery.h"
#include "logic/schedule.h"
#include "logic/supervisor.h"

struct cart_config {
    struct ctl_config ctl;
    struct sup_config sup;
    struct angle_config ang;
    struct fw_config fw;
    uint16_t wheel_cpr;
    uint8_t auto_rearm;
    struct sched sched;      /* gains against flywheel speed (ctl.g is point 0); last: small offsets above */
};

/* Sensor snapshot of one tick, as the drivers give it. */
struct cart_in {
    int16_t tilt_raw;        /* tilt count since start-up (wraps) */
    int16_t tilt_at_index;   /* tilt count latched at the last index edge */
    uint8_t index_count;     /* index edges seen so far, modulo 256 */
    uint16_t tilt_errors;    /* illegal transitions since start-up, saturating (quadrature.h) */
    int16_t gimbal_raw;      /* gimbal count since start-up (wraps) */
    uint16_t gimbal_errors;
    uint8_t wheel_edges;     /* flywheel tach edges during the last tick */
    uint8_t thermal;         /* SUP_TH_* as read this tick (cart_tick debounces them) */
    uint8_t deadline_missed; /* previous tick was late or overran */
    uint8_t cmd;             /* enum sup_cmd, SUP_CMD_NONE mostly */
};

/* What the tick decided. */
struct cart_out {
    uint8_t gimbal_mode;     /* enum gimbal_mode */
    int16_t gimbal_duty;     /* signed duty for gimbal_drive() when DRIVE */
    uint8_t wheel_mode;      /* enum wheel_mode */
    int16_t wheel_duty;      /* signed duty for flywheel_drive() when RUN */
    uint8_t state;           /* enum sup_state */
    uint16_t fault;          /* latched SUP_F_* */
    uint8_t result;          /* enum sup_result of this tick's command */
    uint8_t tilt_ref;        /* TILT_REF_* */
    int16_t phi, alpha;      /* counts */
    int16_t phi_rate, alpha_rate; /* counts/tick Q8 */
    int16_t u;               /* law output, duty (paper's M_u sense) */
    int16_t wheel_rpm;
};

struct cart {
    struct tilt tilt;
    int16_t gimbal_zero;
    uint8_t index_count;     /* index edges already taken into tilt */
    int16_t wheel_count;     /* tach edges accumulated (wraps) */
    struct ctl_state ctl;
    struct supervisor sup;
    struct flywheel fw;
    /* after the others: they keep their offsets (small offsets are cheaper on the AVR) */
    struct ctl_gains gains;  /* in force this tick: the schedule's at the measured speed */
    int16_t gains_rpm;       /* ... computed for this speed */
    uint8_t gains_gen;       /* ... and this configuration (sched.gen); 0: not yet */
    uint8_t th_hist[2];      /* THERMAL FLAG samples, newest in bit 0 (gimbal, wheel) */
    struct cart_out last;    /* the HIL watches it (its offset from the ELF's debug information) */
};

/* Parameters -> configuration (main loop: divides). */
void cart_configure(struct cart_config *cfg, const struct params *p);

/* Power-up: angles referenced to the counts now, INIT, flywheel at rest. */
void cart_init(struct cart *c, const struct cart_config *cfg, const struct cart_in *in);

/* After cart_init(): apply the reset policy (recovery.h) to the record kept
 * through the reset.  rec may be NULL (no valid record).  Returns the rule
 * that decided (recovery_out.rule). */
uint8_t cart_recover(struct cart *c, const struct cart_config *cfg, const struct cart_in *in,
                     uint8_t mcucsr, const struct recovery_record *rec);

/* The record to keep in .noinit RAM for cart_recover() after a reset. */
void cart_record(const struct cart *c, struct recovery_record *rec);

/* One control tick; the result is in c->last (no copy: the tick is tight). */
void cart_tick(struct cart *c, const struct cart_config *cfg, const struct cart_in *in);

#endif
