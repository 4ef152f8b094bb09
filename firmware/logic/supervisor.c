#include "logic/supervisor.h"

#include "logic/mul16.h"   /* TICK_INLINE */
#include "logic/saturate.h"

void supervisor_configure(struct sup_config *c, int16_t phi_limit, int16_t alpha_limit,
                          uint16_t enc_err_max, uint16_t wheel_arm)
{
    c->phi_limit = phi_limit > 0 ? phi_limit : 1;
    c->alpha_limit = alpha_limit > 0 ? alpha_limit : 1;
    c->enc_err_max = enc_err_max;
    c->wheel_arm = (int16_t)(wheel_arm > INT16_MAX ? INT16_MAX : wheel_arm);
    c->wheel_floor = (int16_t)(c->wheel_arm > SUP_WHEEL_HYST_RPM ? c->wheel_arm - SUP_WHEEL_HYST_RPM : 0);
}

/* The sag band is never narrower than the hysteresis (supervisor.h). */
void supervisor_set_sag(struct sup_config *c, uint16_t wheel_sag)
{
    uint16_t sag = wheel_sag < SUP_WHEEL_HYST_RPM ? SUP_WHEEL_HYST_RPM : wheel_sag;
    int32_t f = (int32_t)c->wheel_arm - (int32_t)sag;
    c->wheel_floor = (int16_t)(f < 0 ? 0 : f);
}

void supervisor_init(struct supervisor *s)
{
    supervisor_boot(s, SUP_INIT, 0, 0);
}

void supervisor_boot(struct supervisor *s, uint8_t state, uint16_t fault, uint8_t rearms)
{
    s->state = state < SUP_NSTATES ? state : SUP_FAULT;
    s->fault = fault;
    s->tilt_err_last = 0;
    s->gimbal_err_last = 0;
    s->tilt_err_total = 0;
    s->gimbal_err_total = 0;
    s->rearms = rearms;
    s->balanced_ticks = 0;
}

TICK_INLINE uint8_t gimbal_mode(uint8_t state)
{
    return state == SUP_BALANCING ? GIMBAL_DRIVE : GIMBAL_BRAKE;
}

/* SPINUP, READY, BALANCING, FALLEN run the flywheel: states 1..4 */
TICK_INLINE uint8_t wheel_mode(uint8_t state)
{
    return (uint8_t)(state - 1u) < 4u ? WHEEL_RUN : WHEEL_COAST;
}

uint8_t supervisor_gimbal_mode(uint8_t state)
{
    return gimbal_mode(state);
}

uint8_t supervisor_wheel_mode(uint8_t state)
{
    return wheel_mode(state);
}

TICK_INLINE uint16_t abs16(int16_t v)
{
    return v < 0 ? (uint16_t)(-(int32_t)v) : (uint16_t)v;
}

/* Count new illegal transitions from a counter read as-is (quadrature.h:
 * since start-up, wrapping modulo 2^16: the difference is exact for fewer
 * than 65536 new errors per tick); the total since the last CLEAR saturates. */
TICK_INLINE void count_errors(uint16_t now, uint16_t *last, uint16_t *total)
{
    uint16_t d = (uint16_t)(now - *last);
    if (d) {
        *last = now;
        *total = sat_add16(*total, d);
    }
}

/* Conditions that are faults in every state.  For CLEAR (clearing = 1) the
 * encoder counts do not stand in the way, since CLEAR restarts them. */
TICK_INLINE uint16_t standing_faults(const struct supervisor *s, const struct sup_config *c,
                                const struct sup_input *in, int clearing)
{
    uint16_t f = 0;
    if (in->thermal | in->deadline_missed | in->wheel_stalled) {
        if (in->thermal & SUP_TH_GIMBAL)
            f |= SUP_F_THERMAL_GIMBAL;
        if (in->thermal & SUP_TH_WHEEL)
            f |= SUP_F_THERMAL_WHEEL;
        if (in->deadline_missed)
            f |= SUP_F_DEADLINE;
        if (in->wheel_stalled)
            f |= SUP_F_WHEEL_STALL;
    }
    if (!clearing && s->tilt_err_total > c->enc_err_max)
        f |= SUP_F_ENC_TILT;
    if (!clearing && s->gimbal_err_total > c->enc_err_max)
        f |= SUP_F_ENC_GIMBAL;
    return f;
}

static uint8_t try_arm(const struct sup_config *c, const struct sup_input *in)
{
    if (!in->index_seen)
        return SUP_R_NO_INDEX;
    if (!in->wheel_valid || in->wheel_rpm < c->wheel_arm)
        return SUP_R_WHEEL_SLOW;
    if (abs16(in->phi) >= (uint16_t)c->phi_limit)
        return SUP_R_TILT;
    if (abs16(in->alpha) > (uint16_t)c->alpha_limit)
        return SUP_R_GIMBAL;
    return SUP_R_OK;
}

TICK_INLINE void enter(struct supervisor *s, uint8_t state)
{
    if (state != s->state)
        s->balanced_ticks = 0;
    s->state = state;
}

uint16_t supervisor_encoder_errors(const struct supervisor *s)
{
    return sat_add16(s->tilt_err_total, s->gimbal_err_total);
}

void supervisor_step(struct supervisor *s, const struct sup_config *c,
                     const struct sup_input *in, struct sup_output *out)
{
    uint8_t cmd = in->cmd;
    uint8_t res = cmd == SUP_CMD_NONE ? SUP_R_NONE : cmd >= SUP_NCMDS ? SUP_R_BAD_CMD : SUP_R_OK;
    const int bad_cmd = res == SUP_R_BAD_CMD;

    count_errors(in->tilt_errors, &s->tilt_err_last, &s->tilt_err_total);
    count_errors(in->gimbal_errors, &s->gimbal_err_last, &s->gimbal_err_total);

    /* 1. faults, in any state; a command in the same tick is pre-empted */
    const int clearing = s->state == SUP_FAULT && cmd == SUP_CMD_CLEAR;
    uint16_t f = standing_faults(s, c, in, clearing);
    if (s->state == SUP_BALANCING) {
        if (abs16(in->alpha) > (uint16_t)c->alpha_limit)
            f |= SUP_F_GIMBAL_LIMIT;
        if (in->wheel_valid && in->wheel_rpm < c->wheel_floor)
            f |= SUP_F_WHEEL_SLOW;
    }
    if (f && !clearing) {
        enter(s, SUP_FAULT);
        s->fault |= f;
        if (res == SUP_R_OK)
            res = SUP_R_FAULT_ACTIVE;
        goto done;
    }

    /* 2. the fall, a fact that beats any command */
    if (s->state == SUP_BALANCING && abs16(in->phi) >= (uint16_t)c->phi_limit) {
        enter(s, SUP_FALLEN);
        s->fault |= SUP_F_FALLEN;
        if (res == SUP_R_OK)
            res = SUP_R_BAD_STATE;
        goto done;
    }

    /* 3. the command */
    if (!bad_cmd && cmd != SUP_CMD_NONE) {
        switch (s->state) {
        case SUP_INIT:
            /* A cart lying beyond phi_limit could not be armed once the wheel
             * is up: refuse before spinning it, not after (the wheel would be
             * left running, READY, for nothing). */
            if (cmd == SUP_CMD_SPIN && abs16(in->phi) >= (uint16_t)c->phi_limit)
                res = SUP_R_TILT;
            else if (cmd == SUP_CMD_SPIN)
                enter(s, SUP_SPINUP);
            else if (cmd == SUP_CMD_ARM)
                res = SUP_R_WHEEL_SLOW;
            else if (cmd != SUP_CMD_STOP && cmd != SUP_CMD_CLEAR)
                res = SUP_R_BAD_STATE;      /* DISARM: nothing is armed */
            break;
        case SUP_SPINUP:
            if (cmd == SUP_CMD_STOP)
                enter(s, SUP_INIT);
            else if (cmd == SUP_CMD_ARM)
                res = SUP_R_WHEEL_SLOW;
            else if (cmd != SUP_CMD_SPIN && cmd != SUP_CMD_CLEAR)
                res = SUP_R_BAD_STATE;      /* CLEAR: nothing latched, a no-op */
            break;
        case SUP_READY:
            if (cmd == SUP_CMD_ARM) {
                res = try_arm(c, in);
                if (res == SUP_R_OK)
                    enter(s, SUP_BALANCING);
            } else if (cmd == SUP_CMD_STOP) {
                enter(s, SUP_INIT);
            } else if (cmd != SUP_CMD_SPIN && cmd != SUP_CMD_DISARM && cmd != SUP_CMD_CLEAR) {
                res = SUP_R_BAD_STATE;      /* CLEAR: nothing latched, a no-op */
            }
            break;
        case SUP_BALANCING:
            if (cmd == SUP_CMD_DISARM)
                enter(s, SUP_READY);
            else if (cmd == SUP_CMD_STOP)
                enter(s, SUP_INIT);
            else if (cmd != SUP_CMD_ARM && cmd != SUP_CMD_SPIN && cmd != SUP_CMD_CLEAR)
                res = SUP_R_BAD_STATE;      /* CLEAR: nothing latched, a no-op */
            break;
        case SUP_FALLEN:
            if (cmd == SUP_CMD_CLEAR || cmd == SUP_CMD_STOP) {
                s->fault &= (uint16_t)~SUP_F_FALLEN;
                enter(s, cmd == SUP_CMD_CLEAR ? SUP_READY : SUP_INIT);
            } else {
                res = SUP_R_BAD_STATE;
            }
            break;
        case SUP_FAULT:
        default:
            if (cmd != SUP_CMD_CLEAR) {
                res = SUP_R_BAD_STATE;
            } else if (f) {
                s->fault |= f;              /* still there: stays latched */
                res = SUP_R_FAULT_ACTIVE;
            } else {
                s->fault = 0;
                s->tilt_err_total = 0;
                s->gimbal_err_total = 0;
                enter(s, SUP_INIT);
            }
            break;
        }
    }

    /* 4. automatic transitions on the flywheel speed */
    if (s->state == SUP_SPINUP && in->wheel_valid && in->wheel_rpm >= c->wheel_arm)
        enter(s, SUP_READY);
    else if (s->state == SUP_READY && !(in->wheel_valid && in->wheel_rpm >= c->wheel_arm))
        enter(s, SUP_SPINUP);

    if (s->state == SUP_BALANCING) {
        SAT_INC16(s->balanced_ticks);
        if (s->balanced_ticks >= SUP_STABLE_TICKS)
            s->rearms = 0;
    }

done:
    out->state = s->state;
    out->fault = s->fault;
    /* the sag warning: still balancing, on the lowest point's gains */
    if (s->state == SUP_BALANCING && in->wheel_valid && in->wheel_rpm < c->wheel_arm)
        out->fault |= SUP_F_WHEEL_LOW;
    out->gimbal = gimbal_mode(s->state);
    out->wheel = wheel_mode(s->state);
    out->result = res;
}
