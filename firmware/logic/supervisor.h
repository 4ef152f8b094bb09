/*
 * supervisor.h - the cart's state machine, one step per control tick.
 * Pure C99, host-tested transition by transition (tests/firmware/unit/test_supervisor.c);
 * the table of states, transitions and fault reactions is docs/control.md.
 *
 *   INIT --SPIN--> SPINUP --wheel >= wheel_arm--> READY --ARM--> BALANCING
 *   BALANCING --|phi| >= phi_limit--> FALLEN --CLEAR--> READY
 *   any state --fault condition--> FAULT --CLEAR (conditions gone)--> INIT
 *
 * Motors: the gimbal is driven only in BALANCING and braked (LMD18201 BRAKE:
 * winding shorted) in every other state; the flywheel runs (ramp, then
 * speed loop) in SPINUP, READY, BALANCING and FALLEN and coasts in INIT and
 * FAULT.  Why brake and not coast: docs/control.md, "Fault reactions".
 */
#ifndef GYROCART_SUPERVISOR_H
#define GYROCART_SUPERVISOR_H

#include <stdint.h>

#include "logic/mul16.h"      /* TICK_INLINE */
#include "logic/saturate.h"

enum sup_state {
    SUP_INIT = 0,
    SUP_SPINUP = 1,
    SUP_READY = 2,
    SUP_BALANCING = 3,
    SUP_FALLEN = 4,
    SUP_FAULT = 5,
    SUP_NSTATES
};

/* Commands from the protocol, at most one per tick. */
enum sup_cmd {
    SUP_CMD_NONE = 0,
    SUP_CMD_SPIN = 1,     /* INIT -> SPINUP: start the flywheel */
    SUP_CMD_ARM = 2,      /* READY -> BALANCING */
    SUP_CMD_DISARM = 3,   /* BALANCING -> READY (flywheel keeps running) */
    SUP_CMD_STOP = 4,     /* SPINUP/READY/BALANCING/FALLEN -> INIT (flywheel coasts) */
    SUP_CMD_CLEAR = 5,    /* FAULT -> INIT, FALLEN -> READY; elsewhere nothing is latched: a no-op */
    SUP_NCMDS
};

/* What happened to this tick's command (SUP_R_NONE if there was none). */
enum sup_result {
    SUP_R_NONE = 0,
    SUP_R_OK = 1,           /* done (or already so) */
    SUP_R_BAD_STATE = 2,    /* not allowed in this state */
    SUP_R_NO_INDEX = 3,     /* ARM: tilt index not seen, no absolute upright */
    SUP_R_WHEEL_SLOW = 4,   /* ARM: flywheel below wheel_arm (or not measured yet) */
    SUP_R_TILT = 5,         /* ARM: |phi| >= phi_limit */
    SUP_R_GIMBAL = 6,       /* ARM: |alpha| > alpha_limit */
    SUP_R_FAULT_ACTIVE = 7, /* a fault is present: CLEAR refused / command pre-empted */
    SUP_R_BAD_CMD = 8       /* unknown command code */
};

/* Latched reasons, bit flags; reported, cleared only by an accepted CLEAR
 * (SUP_F_FALLEN also by STOP). */
#define SUP_F_FALLEN         0x0001u  /* |phi| reached phi_limit while balancing */
#define SUP_F_GIMBAL_LIMIT   0x0002u  /* |alpha| beyond alpha_limit while balancing */
#define SUP_F_THERMAL_GIMBAL 0x0004u  /* gimbal LMD18201 thermal flag */
#define SUP_F_THERMAL_WHEEL  0x0008u  /* flywheel LMD18201 thermal flag */
#define SUP_F_ENC_TILT       0x0010u  /* tilt encoder: illegal transitions > enc_err_max
                                         (or its counter saturated: 65535 since start-up) */
#define SUP_F_ENC_GIMBAL     0x0020u  /* gimbal encoder: likewise */
#define SUP_F_DEADLINE       0x0040u  /* a control tick missed its deadline */
#define SUP_F_WHEEL_STALL    0x0080u  /* flywheel stalled (flywheel.h) */
#define SUP_F_WHEEL_SLOW     0x0100u  /* flywheel fell below wheel_arm while balancing */
#define SUP_F_RESET          0x0200u  /* reset while balancing, not re-armed (recovery.h) */
/* A warning, not latched and no change of state: balancing with the flywheel
 * below wheel_arm (the gain schedule's lowest point, whose gains are held)
 * but not yet below wheel_arm - wheel_sag.  Set in sup_output.fault while it
 * lasts; never in supervisor.fault. */
#define SUP_F_WHEEL_LOW      0x0400u

/* Thermal flag inputs */
#define SUP_TH_GIMBAL 0x01u
#define SUP_TH_WHEEL  0x02u

enum gimbal_mode { GIMBAL_BRAKE = 0, GIMBAL_DRIVE = 1, GIMBAL_COAST = 2 };
enum wheel_mode { WHEEL_COAST = 0, WHEEL_RUN = 1 };

/* Continuous balancing that counts as "recovered": resets the re-arm count. */
#define SUP_STABLE_TICKS 2000u

struct sup_config {
    int16_t phi_limit;      /* counts, > 0 */
    int16_t alpha_limit;    /* counts, > 0 */
    uint16_t enc_err_max;   /* illegal transitions allowed per encoder since the last CLEAR */
    int16_t wheel_arm;      /* rpm: minimum flywheel speed to arm (the schedule's lowest point) */
    int16_t wheel_floor;    /* rpm: balancing below it is the WHEEL_SLOW fault:
                               wheel_arm - max(wheel_sag, SUP_WHEEL_HYST_RPM) */
};

/* Hysteresis between arming and the WHEEL_SLOW fault.  Without it a wheel
 * armed just above wheel_arm faults on its next measurement: the speed is
 * quantized (one window count is 9.4 rpm at wheel_cpr 100) and lags by half a
 * window (32 ms), and the speed loop taking over a coasting wheel, which is
 * READY at once, settles from there (found in HIL: an ARM right after READY
 * on a wheel coasting through wheel_arm faulted and the cart fell). */
#define SUP_WHEEL_HYST_RPM 100

struct sup_input {
    int16_t phi;            /* counts (angles.h) */
    int16_t alpha;          /* counts */
    uint8_t index_seen;     /* 1: tilt reference is the index (absolute) */
    uint8_t thermal;        /* SUP_TH_* flags, as read this tick */
    uint16_t tilt_errors;   /* struct quad .errors of the tilt encoder, as is (wrapping) */
    uint16_t gimbal_errors; /* likewise, gimbal */
    uint8_t deadline_missed;/* 1 if the previous tick overran */
    int16_t wheel_rpm;      /* flywheel.h */
    uint8_t wheel_valid;    /* 1 once the speed measurement is valid */
    uint8_t wheel_stalled;  /* flywheel.h stall flag */
    uint8_t cmd;            /* enum sup_cmd */
};

struct sup_output {
    uint8_t state;          /* enum sup_state */
    uint16_t fault;         /* latched SUP_F_* */
    uint8_t gimbal;         /* enum gimbal_mode */
    uint8_t wheel;          /* enum wheel_mode */
    uint8_t result;         /* enum sup_result for this tick's command */
};

struct supervisor {
    uint8_t state;
    uint16_t fault;
    uint16_t tilt_err_last, gimbal_err_last;    /* counters seen last tick */
    uint16_t tilt_err_total, gimbal_err_total;  /* since the last CLEAR, saturating */
    uint8_t rearms;          /* consecutive automatic re-arms (recovery.h) */
    uint16_t balanced_ticks; /* continuous ticks in BALANCING, saturating */
};

/* wheel_floor = wheel_arm - SUP_WHEEL_HYST_RPM until supervisor_set_sag(). */
void supervisor_configure(struct sup_config *c, int16_t phi_limit, int16_t alpha_limit,
                          uint16_t enc_err_max, uint16_t wheel_arm);

/* Allow the flywheel to sag wheel_sag rpm below wheel_arm while balancing
 * (warning SUP_F_WHEEL_LOW) before the WHEEL_SLOW fault: wheel_floor =
 * max(0, wheel_arm - max(wheel_sag, SUP_WHEEL_HYST_RPM)) (the parameter's range
 * starts at the hysteresis; this does not rely on it).  Call after
 * supervisor_configure(). */
void supervisor_set_sag(struct sup_config *c, uint16_t wheel_sag);

/* Power-up: INIT, no fault, encoder counters taken as starting at 0. */
void supervisor_init(struct supervisor *s);

/* Start in the state chosen by recovery_decide() (recovery.h). */
void supervisor_boot(struct supervisor *s, uint8_t state, uint16_t fault, uint8_t rearms);

/* One tick. */
void supervisor_step(struct supervisor *s, const struct sup_config *c,
                     const struct sup_input *in, struct sup_output *out);

/* Motor modes of a state (also used for the boot state before the first step). */
uint8_t supervisor_gimbal_mode(uint8_t state);
/* Illegal encoder transitions since the last CLEAR, tilt and gimbal together
 * (STATUS encoder_errors), saturating at 65535 like each of the two. */
uint16_t supervisor_encoder_errors(const struct supervisor *s);
uint8_t supervisor_wheel_mode(uint8_t state);

TICK_INLINE uint16_t sup_abs16(int16_t v)
{
    return v < 0 ? (uint16_t)(-(int32_t)v) : (uint16_t)v;
}

/* The all-clear tick while balancing - nine ticks in ten of a run: no
 * command, no fault input, no new encoder error, within every limit.  If
 * this is such a tick, do what supervisor_step() would do (count the
 * balanced tick) and return 1 with the tick's fault word (sup_output.fault:
 * the latched faults, and the sag warning) in *fault; the other outputs are
 * BALANCING's (GIMBAL_DRIVE, WHEEL_RUN, SUP_R_NONE).  Else change nothing and
 * return 0 (then call supervisor_step()).  The inputs one by one, as struct
 * sup_input has them, except events = cmd | thermal | deadline_missed |
 * wheel_stalled (all 0 on such a tick): the control tick has them at hand
 * and need not gather them into a struct first.  Inline, for the control
 * tick: no call, no copy of the rules' registers. */
TICK_INLINE uint8_t supervisor_quiet_at(struct supervisor *s, const struct sup_config *c, uint8_t events,
                                        uint16_t tilt_errors, uint16_t gimbal_errors, int16_t phi,
                                        int16_t alpha, uint8_t wheel_valid, int16_t wheel_rpm,
                                        uint16_t *fault)
{
    if (!(s->state == SUP_BALANCING && !events &&
          tilt_errors == s->tilt_err_last && gimbal_errors == s->gimbal_err_last &&
          s->tilt_err_total <= c->enc_err_max && s->gimbal_err_total <= c->enc_err_max &&
          sup_abs16(alpha) <= (uint16_t)c->alpha_limit && sup_abs16(phi) < (uint16_t)c->phi_limit))
        return 0;
    uint16_t f = s->fault;
    if (wheel_valid && wheel_rpm < c->wheel_arm) {
        if (wheel_rpm < c->wheel_floor)
            return 0;                           /* WHEEL_SLOW: a fault */
        f |= SUP_F_WHEEL_LOW;                   /* the sag warning */
    }
    SAT_INC16(s->balanced_ticks);
    if (s->balanced_ticks >= SUP_STABLE_TICKS)
        s->rearms = 0;
    *fault = f;
    return 1;
}

/* The same on struct sup_input, with the outputs in *out. */
TICK_INLINE uint8_t supervisor_quiet(struct supervisor *s, const struct sup_config *c,
                                     const struct sup_input *in, struct sup_output *out)
{
    uint16_t fault;
    if (!supervisor_quiet_at(s, c, (uint8_t)(in->cmd | in->thermal | in->deadline_missed | in->wheel_stalled),
                             in->tilt_errors, in->gimbal_errors, in->phi, in->alpha, in->wheel_valid,
                             in->wheel_rpm, &fault))
        return 0;
    out->state = SUP_BALANCING;
    out->fault = fault;
    out->gimbal = GIMBAL_DRIVE;
    out->wheel = WHEEL_RUN;
    out->result = SUP_R_NONE;
    return 1;
}

#endif
