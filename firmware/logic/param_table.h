/*
 * param_table.h - every tunable parameter of the firmware, once.
 *
 * This table is the single source of truth: the firmware builds its
 * parameter store, validation, EEPROM record and the self-description it
 * sends over the wire (name, type, unit, min, max, default, scale) from it,
 * and the host discovers parameters from that description instead of
 * repeating them.
 *
 * X(ID, NAME, TYPE, UNIT, MIN, MAX, DEFAULT, Q, CLASS)
 *   ID       C identifier; PARAM_<ID> is its index (the wire id, 0-based, in order)
 *   NAME     wire name (<= 15 characters), lower case
 *   TYPE     PT_I16, PT_U16 or PT_U8 (raw storage type)
 *   UNIT     unit of the *scaled* value (raw / 2^Q): a UNIT_ID of PARAM_UNITS below
 *   MIN, MAX, DEFAULT  in raw units
 *   Q        fixed-point scale: value = raw / 2^Q
 *   CLASS    LIVE: may change while BALANCING (the gains and trims one tunes
 *            while watching the cart); IDLE: a PARAM_SET that would change it
 *            while BALANCING is refused whole (E_LOCKED).  IDLE is for what
 *            changes the meaning of a measurement or an output (signs, encoder
 *            geometry), the flywheel's speed and the supervisor's limits and
 *            thresholds: a new value there drops a balancing cart by itself
 *            (a flipped sign inverts the feedback, a raised wheel_arm or
 *            wheel_stall or a lowered phi_limit or duty_max faults or starves
 *            the law) - set them in READY, where nothing is driven.  Each
 *            group below says why its entries are in their class.
 *
 * Units in firmware terms: "count" is an encoder count (tilt: tilt_cpr per
 * revolution, 7200 = 20 per degree; gimbal: gimbal_cpr x gimbal_gear per
 * gimbal revolution), "tick" is one control period (1/CONTROL_HZ),
 * "duty" is a PWM step out of BOARD TOP (799 = 100 %).  The host converts the
 * paper's SI gains to these through the motor, H-bridge and encoder models.
 *
 * The wire's min, max and default are 16 bits, and so are they in flash: a
 * U16 entry's are unsigned, an I16 or U8 entry's signed.
 *
 * Append new parameters at the end where possible: ids are positions, and
 * the EEPROM record is versioned by a hash of this table's layout.
 */
#ifndef GYROCART_PARAM_TABLE_H
#define GYROCART_PARAM_TABLE_H

/* Q formats of the control law are derived in docs/control.md: the law sums
 * K*angle (Q12 gains x Q0 counts) and K*rate (Q6 gains x Q8 counts/tick) in a
 * Q11 duty accumulator.  The default gains balance the scaled cart of the
 * paper as modelled in host/gyrocart/data/scaled-cart.toml and bring it to
 * rest against its gearhead's friction with the default compensation: the LQR
 * design of `gyrocart model design --max-alpha 10` (K_alpha = -0.31145 N m/rad,
 * C_alpha = 0.048773 N m s/rad, K_phi = 2.90987 N m/rad) and the disturbance
 * observer on the gimbal axis (obs_*): obs_hz 160, its estimate limited to
 * obs_max 0.2 N m, its model (obs_k5, obs_cm, obs_h) the cart file's k5, C_m and H
 * at 5000 rpm.  Measured (docs/friction.md), it rests the cart at 0.5-2x the cart
 * file's friction (that friction is ASSUMED, not measured) and with the sharp
 * friction law, needing neither the friction's size nor its shape, at about a
 * ninth of the RMS duty of the 0.2 N m dither that was the default before (the
 * winding's current goes with it).  The dither (dither, dither_ticks) is 0 by
 * default and stays available (dither_ticks keeps its 10 ticks per half period) -
 * the conversion of gyrocart.model.compensation.FIRMWARE_DEFAULT for that cart,
 * which a test checks.  (`design` chooses a cart's compensation by its cost, the
 * least RMS gimbal duty of those at rest on every friction, and for this cart file
 * takes this observer: docs/model.md.)  No
 * Coulomb or viscous feedforward (the gimbal rate estimate cannot resolve the friction band,
 * docs/control.md); converted to firmware units for 11800 gimbal and 7200 tilt
 * counts per revolution and 1.284e-3 N m per duty step (the motor and H-bridge
 * model), as hil/scenarios/balance.toml shows. */
/* U(UNIT_ID, TEXT): every unit a parameter has, once (TEXT <= 11 characters, as
 * PARAM_DESC sends it).  Units repeat across the table; flash holds each text once
 * and an entry its unit's index.  Append here too: the order is not on the wire,
 * but keeping it keeps the image's bytes comparable. */
#define PARAM_UNITS(U) \
    U(DUTY_PER_COUNT,      "duty/count") \
    U(DUTY_TICK_PER_COUNT, "duty*tk/cnt") \
    U(DUTY,                "duty") \
    U(HZ,                  "Hz") \
    U(COUNT,               "count") \
    U(SIGN,                "sign") \
    U(COUNT_PER_REV,       "count/rev") \
    U(RATIO,               "ratio") \
    U(RPM,                 "rpm") \
    U(RPM_PER_S,           "rpm/s") \
    U(DUTY_PER_RPM,        "duty/rpm") \
    U(DUTY_PER_RPM_S,      "duty/rpm/s") \
    U(MS,                  "ms") \
    U(COUNT_PER_TICK,      "count/tick") \
    U(TICK,                "tick") \
    U(DUTY_TICK2_PER_COUNT, "duty*tk2/ct")

#define PARAM_TABLE(X) \
    /* control law: u = -K_alpha*alpha - C_alpha*alpha_rate + K_phi*phi + K_phidot*phi_rate + M_2. \
     * Gains, the trim M_2 and the rate filter's corner: LIVE (what tuning moves). \
     * duty_max, the command's clamp: IDLE (lowered in flight it starves the law). */ \
    X(K_ALPHA,      "k_alpha",      PT_I16, DUTY_PER_COUNT,  -32768, 32767,   -529, 12, LIVE) \
    X(C_ALPHA,      "c_alpha",      PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,   1011,  6, LIVE) \
    X(K_PHI,        "k_phi",        PT_I16, DUTY_PER_COUNT,  -32768, 32767,   8101, 12, LIVE) \
    X(K_PHIDOT,     "k_phidot",     PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,      0,  6, LIVE) \
    X(M2,           "m2",           PT_I16, DUTY,            -799,   799,      0,  0, LIVE) \
    X(RATE_CUTOFF,  "rate_cutoff",  PT_U16, HZ,                 1,   400,     40,  0, LIVE) \
    X(DUTY_MAX,     "duty_max",     PT_U16, DUTY,               0,   799,    600,  0, IDLE) \
    /* supervisor: the limits and the error budget decide when the cart is dropped: IDLE. \
     * auto_rearm only acts at the next reset: LIVE. */ \
    X(PHI_LIMIT,    "phi_limit",    PT_I16, COUNT,             20,   600,    300,  0, IDLE) \
    X(ALPHA_LIMIT,  "alpha_limit",  PT_I16, COUNT,             10, 30000,   3000,  0, IDLE) \
    X(ENC_ERR_MAX,  "enc_err_max",  PT_U16, COUNT,              1,   254,     10,  0, IDLE) \
    X(AUTO_REARM,   "auto_rearm",   PT_U8,  COUNT,              0,     3,      1,  0, LIVE) \
    /* sensors and wiring: signs and geometry give the measurements their meaning: IDLE \
     * (a flipped tilt_sign inverts the feedback).  tilt_trim is a trim: LIVE. */ \
    X(TILT_SIGN,    "tilt_sign",    PT_I16, SIGN,              -1,     1,      1,  0, IDLE) \
    X(TILT_TRIM,    "tilt_trim",    PT_I16, COUNT,           -200,   200,      0,  0, LIVE) \
    X(GIMBAL_SIGN,  "gimbal_sign",  PT_I16, SIGN,              -1,     1,      1,  0, IDLE) \
    X(GIMBAL_CPR,   "gimbal_cpr",   PT_U16, COUNT_PER_REV,        4, 65535,   2000,  0, IDLE) \
    X(GIMBAL_GEAR,  "gimbal_gear",  PT_U16, RATIO,            256, 65535,   1510,  8, IDLE) \
    X(GMOTOR_SIGN,  "gmotor_sign",  PT_I16, SIGN,              -1,     1,      1,  0, IDLE) \
    /* flywheel: its speed set point, ramp, duty clamp, arming and stall thresholds: \
     * IDLE (below wheel_arm or above wheel_stall the supervisor faults).  Its \
     * speed loop's gains wheel_kp, wheel_ki: LIVE.  Geometry and sign: IDLE. */ \
    X(WHEEL_CPR,    "wheel_cpr",    PT_U16, COUNT_PER_REV,        1, 10000,    100,  0, IDLE) \
    X(WHEEL_SIGN,   "wheel_sign",   PT_I16, SIGN,              -1,     1,      1,  0, IDLE) \
    X(WHEEL_RPM,    "wheel_rpm",    PT_U16, RPM,                0,  9000,   5000,  0, IDLE) \
    X(WHEEL_ARM,    "wheel_arm",    PT_U16, RPM,                0,  9000,   4000,  0, IDLE) \
    X(WHEEL_RAMP,   "wheel_ramp",   PT_U16, RPM_PER_S,           10, 10000,    800,  0, IDLE) \
    X(WHEEL_KP,     "wheel_kp",     PT_U16, DUTY_PER_RPM,         0, 32767,   2560,  8, LIVE) \
    X(WHEEL_KI,     "wheel_ki",     PT_U16, DUTY_PER_RPM_S,       0,  7999,    800,  8, LIVE) \
    X(WHEEL_DUTY,   "wheel_duty",   PT_U16, DUTY,               0,   799,    799,  0, IDLE) \
    X(WMOTOR_SIGN,  "wmotor_sign",  PT_I16, SIGN,              -1,     1,      1,  0, IDLE) \
    X(WHEEL_STALL,  "wheel_stall",  PT_U16, RPM,                0,  9000,    300,  0, IDLE) \
    X(WHEEL_STALL_T,"wheel_stall_t",PT_U16, MS,               100, 60000,   2000,  0, IDLE) \
    /* the tilt encoder as wired: for the host's unit conversions only; geometry: IDLE */ \
    X(TILT_CPR,     "tilt_cpr",     PT_U16, COUNT_PER_REV,      360, 65535,   7200,  0, IDLE) \
    /* gain schedule on flywheel speed (logic/schedule.h, docs/control.md): point 0 is \
     * (wheel_arm, k_alpha, c_alpha, k_phi, k_phidot) - the arming speed is the lowest \
     * point - and points 1..sched_n-1 follow, speeds strictly increasing, >= 256 rpm \
     * apart.  sched_n = 1 (the default) is the single gain set.  Balancing below \
     * wheel_arm holds point 0's gains (warning WHEEL_LOW); below wheel_arm - \
     * wheel_sag the supervisor faults (WHEEL_SLOW).  The points' gains: LIVE; \
     * sched_n, the speeds and wheel_sag (where each gain set applies, when the \
     * supervisor faults): IDLE. */ \
    X(SCHED_N,      "sched_n",      PT_U8,  COUNT,              1,     4,      1,  0, IDLE) \
    X(WHEEL_SAG,    "wheel_sag",    PT_U16, RPM,              100,  9000,    100,  0, IDLE) \
    X(SCHED1_RPM,   "sched1_rpm",   PT_U16, RPM,                0,  9000,      0,  0, IDLE) \
    X(SCHED1_KA,    "sched1_k_alpha", PT_I16, DUTY_PER_COUNT, -32768, 32767,    0, 12, LIVE) \
    X(SCHED1_CA,    "sched1_c_alpha", PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,   0,  6, LIVE) \
    X(SCHED1_KP,    "sched1_k_phi", PT_I16, DUTY_PER_COUNT,  -32768, 32767,      0, 12, LIVE) \
    X(SCHED1_KPD,   "sched1_k_phidot", PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,  0,  6, LIVE) \
    X(SCHED2_RPM,   "sched2_rpm",   PT_U16, RPM,                0,  9000,      0,  0, IDLE) \
    X(SCHED2_KA,    "sched2_k_alpha", PT_I16, DUTY_PER_COUNT, -32768, 32767,    0, 12, LIVE) \
    X(SCHED2_CA,    "sched2_c_alpha", PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,   0,  6, LIVE) \
    X(SCHED2_KP,    "sched2_k_phi", PT_I16, DUTY_PER_COUNT,  -32768, 32767,      0, 12, LIVE) \
    X(SCHED2_KPD,   "sched2_k_phidot", PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,  0,  6, LIVE) \
    X(SCHED3_RPM,   "sched3_rpm",   PT_U16, RPM,                0,  9000,      0,  0, IDLE) \
    X(SCHED3_KA,    "sched3_k_alpha", PT_I16, DUTY_PER_COUNT, -32768, 32767,    0, 12, LIVE) \
    X(SCHED3_CA,    "sched3_c_alpha", PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,   0,  6, LIVE) \
    X(SCHED3_KP,    "sched3_k_phi", PT_I16, DUTY_PER_COUNT,  -32768, 32767,      0, 12, LIVE) \
    X(SCHED3_KPD,   "sched3_k_phidot", PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,  0,  6, LIVE) \
    /* gimbal friction compensation, added to the law's output (logic/friction.h): \
     * M_c = ff_coulomb clamp(alpha_rate / ff_width, -1, 1) + ff_viscous alpha_rate \
     * + dither s(k), s a square wave of dither_ticks ticks per half period from the \
     * first balancing tick.  Tuned like the gains: LIVE. */ \
    X(FF_COULOMB,   "ff_coulomb",   PT_U16, DUTY,               0,  4095,      0,  4, LIVE) \
    X(FF_WIDTH,     "ff_width",     PT_U16, COUNT_PER_TICK,     128,  8191,    385, 12, LIVE) \
    X(FF_VISCOUS,   "ff_viscous",   PT_U16, DUTY_TICK_PER_COUNT,      0, 32767,      0,  6, LIVE) \
    X(DITHER,       "dither",       PT_U16, DUTY,               0, 12784,      0,  4, LIVE) \
    X(DITHER_TICKS, "dither_ticks", PT_U8,  TICK,               1,   255,     10,  0, LIVE) \
    /* disturbance observer on the gimbal axis, added like M_c (logic/observer.h): \
     * f^ of the torque the model obs_k5 alphadd = u - obs_cm alpha_rate + obs_h \
     * phi_rate does not explain, low-passed at obs_hz (0: off), |f^| <= obs_max. \
     * Tuned like the gains: LIVE. */ \
    X(OBS_HZ,       "obs_hz",       PT_U16, HZ,                 0,   500,    160,  0, LIVE) \
    X(OBS_K5,       "obs_k5",       PT_U16, DUTY_TICK2_PER_COUNT, 0, 32767,  7231,  4, LIVE) \
    X(OBS_CM,       "obs_cm",       PT_U16, DUTY_TICK_PER_COUNT,  0, 32767,    71,  4, LIVE) \
    X(OBS_H,        "obs_h",        PT_I16, DUTY_TICK_PER_COUNT, -32768, 32767,  3017, 4, LIVE) \
    X(OBS_MAX,      "obs_max",      PT_U16, DUTY,               0, 12784,   2492,  4, LIVE)

#endif
