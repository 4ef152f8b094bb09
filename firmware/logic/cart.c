#include "logic/cart.h"

#include "config.h"   /* THERMAL_DEBOUNCE_TICKS */

#if THERMAL_DEBOUNCE_TICKS < 1 || THERMAL_DEBOUNCE_TICKS > 8
#error "THERMAL_DEBOUNCE_TICKS must be 1..8 (one byte of history)"
#endif
#define TH_MASK ((uint8_t)((1u << THERMAL_DEBOUNCE_TICKS) - 1u))

void cart_configure(struct cart_config *cfg, const struct params *p)
{
    control_configure(&cfg->ctl, p->K_ALPHA, p->C_ALPHA, p->K_PHI, p->K_PHIDOT, p->M2,
                      p->RATE_CUTOFF, p->DUTY_MAX, p->GMOTOR_SIGN);
    friction_configure(&cfg->ctl.fric, p->FF_COULOMB, p->FF_WIDTH, p->FF_VISCOUS, p->DITHER,
                       p->DITHER_TICKS);
    observer_configure(&cfg->ctl.fric.obs, p->OBS_HZ, p->OBS_K5, p->OBS_CM, p->OBS_H, p->OBS_MAX);
    sched_configure(&cfg->sched, p);
    supervisor_configure(&cfg->sup, p->PHI_LIMIT, p->ALPHA_LIMIT, p->ENC_ERR_MAX, p->WHEEL_ARM);
    supervisor_set_sag(&cfg->sup, p->WHEEL_SAG);
    angles_configure(&cfg->ang, p->TILT_SIGN, p->TILT_TRIM, p->GIMBAL_SIGN);
    flywheel_configure(&cfg->fw, p->WHEEL_CPR, p->WHEEL_SIGN, p->WHEEL_RPM, p->WHEEL_RAMP,
                       p->WHEEL_KP, p->WHEEL_KI, p->WHEEL_DUTY, p->WMOTOR_SIGN,
                       p->WHEEL_STALL, p->WHEEL_STALL_T);
    cfg->wheel_cpr = p->WHEEL_CPR;
    cfg->auto_rearm = p->AUTO_REARM;
}

/* inline in the tick (angles.h: the _step forms), a call elsewhere */
TICK_INLINE void angles_now(const struct cart *c, const struct cart_config *cfg,
                            const struct cart_in *in, struct ctl_input *a)
{
    a->phi = tilt_phi_step(&c->tilt, &cfg->ang, in->tilt_raw);
    a->alpha = gimbal_alpha_step(&cfg->ang, in->gimbal_raw, c->gimbal_zero);
}

void cart_init(struct cart *c, const struct cart_config *cfg, const struct cart_in *in)
{
    tilt_init(&c->tilt, in->tilt_raw);
    c->gimbal_zero = in->gimbal_raw;
    c->index_count = 0;
    c->wheel_count = 0;
    c->gains_gen = 0;           /* the first tick computes the gains */
    c->th_hist[0] = c->th_hist[1] = 0;
    supervisor_init(&c->sup);
    flywheel_init(&c->fw, 0);
    struct ctl_input a;
    angles_now(c, cfg, in, &a);
    control_reset(&c->ctl, &a);
    c->last = (struct cart_out){0};
    c->last.gimbal_mode = supervisor_gimbal_mode(SUP_INIT);
    c->last.wheel_mode = supervisor_wheel_mode(SUP_INIT);
}

uint8_t cart_recover(struct cart *c, const struct cart_config *cfg, const struct cart_in *in,
                     uint8_t mcucsr, const struct recovery_record *rec)
{
    struct recovery_in ri = {0};
    struct recovery_out ro;
    ri.mcucsr = mcucsr;
    ri.valid = rec != 0;
    if (rec) {
        ri.last_state = rec->state;
        ri.last_fault = rec->fault;
        ri.rearms = rec->rearms;
        ri.ref_abs = rec->ref_abs;
        ri.phi = rec->phi;
        ri.wheel_rpm = rec->wheel_rpm;
    }
    ri.auto_rearm = cfg->auto_rearm;
    ri.phi_limit = cfg->sup.phi_limit;
    ri.wheel_arm = cfg->sup.wheel_arm;
    recovery_decide(&ri, &ro);
    if (ro.restore && rec) {
        tilt_restore(&c->tilt, &cfg->ang, in->tilt_raw, rec->phi);
        c->gimbal_zero = gimbal_zero_for(&cfg->ang, in->gimbal_raw, rec->alpha);
        flywheel_resume(&c->fw, &cfg->fw, cfg->wheel_cpr, c->wheel_count, rec->wheel_rpm,
                        rec->wheel_duty);
        struct ctl_input a;
        angles_now(c, cfg, in, &a);
        control_reset(&c->ctl, &a);
    }
    supervisor_boot(&c->sup, ro.state, ro.fault, ro.rearms);
    c->last.state = ro.state;
    c->last.fault = ro.fault;
    c->last.gimbal_mode = supervisor_gimbal_mode(ro.state);
    c->last.wheel_mode = supervisor_wheel_mode(ro.state);
    return ro.rule;
}

void cart_record(const struct cart *c, struct recovery_record *rec)
{
    rec->state = c->sup.state;
    rec->rearms = c->sup.rearms;
    rec->fault = c->sup.fault;
    rec->ref_abs = c->tilt.ref_state == TILT_REF_INDEX;
    rec->phi = c->last.phi;
    rec->alpha = c->last.alpha;
    rec->wheel_rpm = c->fw.rpm;
    rec->wheel_duty = c->fw.u;
}

/* Out of line: one tick in 16 at most, and inline its interpolation took
 * every call-saved register, whose saves every tick paid. */
static __attribute__((noinline)) void update_gains(struct cart *c, const struct cart_config *cfg)
{
    sched_gains(&cfg->sched, c->fw.rpm, &c->gains);
    c->gains_rpm = c->fw.rpm;
    c->gains_gen = cfg->sched.gen;
}

/* The ticks supervisor_quiet_at() declines (commands, faults, the states
 * before BALANCING): the supervisor's rules on its input gathered in memory,
 * and what they decide into c->last. */
static __attribute__((noinline)) void supervise(struct cart *c, const struct cart_config *cfg,
                                                const struct cart_in *in, const struct ctl_input *a,
                                                const struct ctl_output *co, uint8_t thermal,
                                                int16_t wduty)
{
    static struct sup_input si;
    static struct sup_output so;
    si.phi = a->phi;
    si.alpha = a->alpha;
    si.index_seen = c->tilt.ref_state == TILT_REF_INDEX;
    si.thermal = thermal;
    si.tilt_errors = in->tilt_errors;
    si.gimbal_errors = in->gimbal_errors;
    si.deadline_missed = in->deadline_missed;
    si.wheel_rpm = c->fw.rpm;
    si.wheel_valid = c->fw.valid;
    si.wheel_stalled = c->fw.stalled;
    si.cmd = in->cmd;
    supervisor_step(&c->sup, &cfg->sup, &si, &so);

    struct cart_out *out = &c->last;
    const uint8_t drive = so.gimbal == GIMBAL_DRIVE;
    out->gimbal_mode = so.gimbal;
    out->gimbal_duty = drive ? co->duty : 0;
    out->wheel_mode = so.wheel;
    out->wheel_duty = so.wheel == WHEEL_RUN ? wduty : 0;
    out->state = so.state;
    out->fault = so.fault;
    out->result = so.result;
    out->u = drive ? co->u : 0;
}

void cart_tick(struct cart *c, const struct cart_config *cfg, const struct cart_in *in)
{
    struct cart_out *out = &c->last;

    /* A new index edge re-references the tilt (the latch is the count at the edge). */
    if (in->index_count != c->index_count) {
        c->index_count = in->index_count;
        tilt_index(&c->tilt, &cfg->ang, in->tilt_at_index, in->tilt_errors);
    }
    c->wheel_count = (int16_t)(uint16_t)((uint16_t)c->wheel_count + in->wheel_edges);

    /* The tick's scratch is static (cart_tick is never re-entered, and one
     * call's values are dead at its return): off the stack, the function
     * needs no frame, whose set-up and removal run with interrupts off. */
    static struct ctl_input a;
    angles_now(c, cfg, in, &a);
    /* gains for the flywheel speed measured so far (updated every 16 ticks) */
    /* (kept in struct cart, not on the tick's stack; recomputed only when the
     * speed measurement or the configuration changes) */
    if (c->fw.rpm != c->gains_rpm || cfg->sched.gen != c->gains_gen)
        update_gains(c, cfg);
    /* the dither's k counts from the first driven tick (s = +1 there): restart it
     * while the last tick did not drive the gimbal */
    if (out->gimbal_mode != GIMBAL_DRIVE)
        friction_restart(&c->ctl.fric);
    static struct ctl_output co;
    control_tick_gains(&cfg->ctl, &c->gains, &c->ctl, &a, &co);

    /* The flywheel runs in the states the supervisor decided last tick. */
    int16_t wduty = flywheel_tick_step(&c->fw, &cfg->fw, c->wheel_count, out->wheel_mode == WHEEL_RUN);

    /* THERMAL FLAG, debounced: a bridge is hot once its flag has read low on
     * THERMAL_DEBOUNCE_TICKS ticks in a row. */
    uint8_t thermal = 0;
    if (in->thermal | c->th_hist[0] | c->th_hist[1]) {     /* mostly all 0: skip */
        uint8_t hg = (uint8_t)((uint8_t)(c->th_hist[0] << 1) | ((in->thermal & SUP_TH_GIMBAL) ? 1u : 0u));
        uint8_t hw = (uint8_t)((uint8_t)(c->th_hist[1] << 1) | ((in->thermal & SUP_TH_WHEEL) ? 1u : 0u));
        c->th_hist[0] = hg;
        c->th_hist[1] = hw;
        thermal = (uint8_t)((((hg & TH_MASK) == TH_MASK) ? SUP_TH_GIMBAL : 0u) |
                            (((hw & TH_MASK) == TH_MASK) ? SUP_TH_WHEEL : 0u));
    }
    /* The all-clear balancing tick straight from the values at hand; the
     * supervisor's rules, out of line, for the others (supervise()). */
    uint16_t fault;
    if (supervisor_quiet_at(&c->sup, &cfg->sup, (uint8_t)(in->cmd | thermal | in->deadline_missed | c->fw.stalled),
                            in->tilt_errors, in->gimbal_errors, a.phi, a.alpha, c->fw.valid, c->fw.rpm,
                            &fault)) {
        out->gimbal_mode = GIMBAL_DRIVE;
        out->gimbal_duty = co.duty;
        out->wheel_mode = WHEEL_RUN;
        out->wheel_duty = wduty;
        out->state = SUP_BALANCING;
        out->fault = fault;
        out->result = SUP_R_NONE;
        out->u = co.u;
    } else {
        supervise(c, cfg, in, &a, &co, thermal, wduty);
    }
    out->tilt_ref = c->tilt.ref_state;
    out->phi = a.phi;
    out->alpha = a.alpha;
    out->phi_rate = co.phi_rate;
    out->alpha_rate = co.alpha_rate;
    out->wheel_rpm = c->fw.rpm;
}
