/*
 * hil_lib.h - the HIL harness as a shared library (hil/build/libgyrocart-hil.so),
 * loaded in-process by gyrocart.hil.inproc through ctypes: the same harness as
 * the gyrocart-hil program, speaking the same wire format (hil_proto.h) through
 * memory instead of pipes.  The harness keeps its state in the library's own
 * globals: one harness per loaded copy of the library.
 *
 * Every call returns -1 after an error (the harness's message: hil_lib_error());
 * the instance is then finished, as the program would have exited, with its
 * EEPROM image saved.
 */
#ifndef GYROCART_HIL_LIB_H
#define GYROCART_HIL_LIB_H

#include <stddef.h>
#include <stdint.h>

/* The library is built with -fvisibility=hidden: it exports these, and the C plant's
 * functions (hil/plant/plant_c.h) it links. */
#define HIL_API __attribute__((visibility("default")))

/* Start the harness with the program's options (argv[0] is ignored); *hello
 * points to its hello (struct hil_hello) until the next call. */
HIL_API int hil_lib_open(int argc, char **argv, const uint8_t **hello, size_t *hello_len);

/* One request (a STEP or QUIT, as on the program's stdin); *reply points to
 * its reply until the next call.  1 after QUIT, else 0. */
HIL_API int hil_lib_step(const uint8_t *req, size_t len, const uint8_t **reply, size_t *reply_len);

/* The message of the error that ended the instance. */
HIL_API const char *hil_lib_error(void);

/* Save the EEPROM image (as QUIT does) and free the simulated MCU. */
HIL_API int hil_lib_close(void);

/* ---- the per-millisecond loop (hil_loop.c) ----------------------------------
 * Control ticks run here, in C, without a return to the caller per step: the
 * bridge read from the MCU's pins, the bridges' protection, the plant step, the
 * encoder path, the MCU's run and the recording of each step.  The caller runs
 * the loop in chunks up to its next event (a request on the serial line, a
 * fault, a push, the hand, the end), and does every other step itself over
 * hil_lib_step(): the loop stops, leaving the step to the caller, wherever a
 * step would need more than a cart running free or held by the scenario (see
 * enum hil_loop_stop).
 * Each step does exactly what gyrocart.hil.runner does for such a step; both
 * give the same run bit for bit with the same plant. */

/* What the loop needs of the plant (SI units).  gyrocart.model.plant.Plant and
 * the generated C plant (hil/plant) both have it. */
struct hil_plant_view {
    double phi, alpha, phidot, alphadot, Omega, theta, tilt;
    /* positions (phi, alpha, theta, tilt) and rates at both ends of the last step, its dt */
    double p0[4], v0[4], p1[4], v1[4], dt;
    double i_gimbal, i_wheel;   /* winding currents over the last step, A */
};
struct hil_plant {
    void *ctx;
    void (*step)(void *ctx, double gimbal_duty, int gimbal_brake, double wheel_duty,
                 int wheel_brake, double F_d, double dt);
    void (*view)(void *ctx, struct hil_plant_view *v);
    /* the winding current (A) at the present state with these inputs (motor 0 the
     * gimbal, 1 a wheel motor): for the bridges' current limit */
    double (*current)(void *ctx, int motor, double duty, int brake);
    void (*save)(void *ctx);       /* keep the state ...                    */
    void (*restore)(void *ctx);    /* ... and go back to it (a step undone) */
    /* the cart held (set up by hand before the release): the pose after a step */
    void (*hold)(void *ctx, double phi, double tilt, double alpha, double phidot, double alphadot);
};

/* The generated C plant (hil/plant/plant_c.h: its plant_state and plant_params,
 * which stay the caller's) as a struct hil_plant. */
HIL_API void hil_plant_c(struct hil_plant *table, void *plant_state, const void *plant_params);

/* The coupling (gyrocart.hil.coupling), fixed for a run. */
struct hil_loop_cfg {
    uint32_t cycles;             /* per step: the control tick */
    uint32_t n_sub;              /* encoder points per step */
    uint64_t origin;             /* cycle of scenario time 0 */
    /* encoder states: s (angle + offset) k + jump; tach pulses: (theta_base + theta) k */
    double k_tilt, s_tilt, off_tilt;
    double k_gimbal, s_gimbal, off_gimbal;
    double k_tach, theta_base;
    double noise_tilt, noise_gimbal;    /* standard deviations in states (0: none) */
    int32_t rev_gimbal_motor, rev_wheel_motor;
    double ground;               /* |phi| at which the cart lies on the ground, rad */
    /* the hold before the release: the pose moves from (tilt_start, 0) to (phi0, alpha0)
     * between the cycles move_start and move_end */
    uint64_t move_start, move_end;
    double tilt_start, phi0, alpha0;
    double sense_mv_per_a;       /* the current-sense pins */
    double supply_at, supply_to, supply_ramp;   /* the flywheel's supply (s, fraction, s) */
    /* the bridges' protection (coupling.BridgeMonitor) */
    double t_ambient, t_shutdown, i_limit, mon_kp, mon_a;
    double emf_g, emf_w, kg, kw;
};

/* What changes from chunk to chunk: in and out. */
struct hil_loop_state {
    double gimbal_duty, wheel_duty;   /* the bridges' inputs for the next step */
    int32_t gimbal_brake, wheel_brake;
    double temp[2];                   /* the bridges' junctions, deg C */
    double quiet[4];                  /* BridgeMonitor's: below these a step records nothing */
    double jump_tilt, jump_gimbal;    /* injected count errors (faults) */
    double F_d;                       /* the push, held for the chunk (N) */
    int32_t held;                     /* the cart is held (one encoder point per step) */
    int32_t stop_on_uart;             /* stop after a step in which the MCU sent bytes */
    uint8_t levels;                   /* HIL_LVL_* thermal flags for the next step */
};

/* The recording, in arrays of at least `max_steps` rows the caller allocated. */
struct hil_loop_rec {
    uint64_t *cycle;             /* the simulated cycle at the step's end (StepOut.cycle) */
    double *phi, *tilt, *alpha, *phidot, *alphadot, *Omega;
    double *gimbal_duty, *wheel_duty;     /* the inputs the bridges held over the step */
    uint8_t *gimbal_brake, *wheel_brake;
    double *tilt_pos, *gimbal_pos;        /* the last encoder point (states, noise included) */
    /* the reply's fields (struct hil_step_out) */
    uint8_t *pins, *flags, *undriven, *floating, *illegal_tilt, *illegal_gimbal;
    uint32_t *resets, *hold_left, *gimbal_min_gap, *reset_offset;
    uint16_t *pwm_top, *gimbal_high, *wheel_high, *gimbal_edges, *n_uart;
    uint8_t *watch;              /* watch_len bytes per step */
    uint8_t *uart;               /* the bytes the MCU sent, step after step */
    size_t uart_cap;             /* capacity of `uart`; the loop stops before it could overflow */
};

enum hil_loop_stop {
    HIL_LOOP_DONE = 0,           /* max_steps done */
    HIL_LOOP_EVENT = 1,          /* after a step the caller must look at: an MCU reset, the MCU
                                  * stopped or held in reset, floating bridge inputs */
    HIL_LOOP_GROUND = 2,         /* before a step in which the cart reaches the ground */
    HIL_LOOP_MONITOR = 3,        /* before a step the bridges' monitor records (limit, flag, a
                                  * new largest current or temperature) */
    HIL_LOOP_FULL = 4,           /* before a step whose UART bytes might not fit */
    HIL_LOOP_UART = 5,           /* after a step with UART bytes (stop_on_uart: a reply the
                                  * caller answers at the next step may be in them) */
};

/* Run up to max_steps steps; z: the noise draws, per step n_sub for the tilt (if
 * its noise is on) then n_sub for the gimbal (if on).  Returns the steps done
 * (*stop says why it ended), or -1 after an error. */
HIL_API int hil_lib_loop(const struct hil_loop_cfg *cfg, struct hil_loop_state *st,
                         const struct hil_plant *plant, uint32_t max_steps, const double *z,
                         struct hil_loop_rec *rec, size_t *uart_used, int *stop);

#endif
