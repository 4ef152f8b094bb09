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

#endif
