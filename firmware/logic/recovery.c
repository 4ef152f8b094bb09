#include "logic/recovery.h"

#include "logic/supervisor.h"

static void result(struct recovery_out *out, uint8_t state, uint16_t fault, uint8_t rearms,
                   uint8_t restore, uint8_t rule)
{
    out->state = state;
    out->fault = fault;
    out->rearms = rearms;
    out->restore = restore;
    out->rule = rule;
}

void recovery_decide(const struct recovery_in *in, struct recovery_out *out)
{
    if ((in->mcucsr & RC_PORF) || !in->valid) {
        result(out, SUP_INIT, 0, 0, 0, 1);
        return;
    }
    switch (in->last_state) {
    case SUP_FAULT:
    case SUP_FALLEN:
        result(out, SUP_FAULT, (uint16_t)(in->last_fault | SUP_F_RESET), in->rearms, 0, 2);
        return;
    case SUP_INIT:
    case SUP_SPINUP:
    case SUP_READY:
        result(out, SUP_INIT, 0, 0, 0, 3);
        return;
    case SUP_BALANCING:
        break;
    default:
        result(out, SUP_FAULT, SUP_F_RESET, in->rearms, 0, 6);
        return;
    }
    int32_t aphi = in->phi < 0 ? -(int32_t)in->phi : in->phi;
    int ok = (in->mcucsr & (RC_WDRF | RC_BORF)) && !(in->mcucsr & (RC_EXTRF | RC_JTRF)) &&
             in->rearms < in->auto_rearm && in->ref_abs && in->wheel_rpm >= in->wheel_arm &&
             aphi < in->phi_limit;
    if (ok)
        result(out, SUP_BALANCING, 0, (uint8_t)(in->rearms + 1u), 1, 4);
    else
        result(out, SUP_FAULT, SUP_F_RESET, in->rearms, 0, 5);
}
