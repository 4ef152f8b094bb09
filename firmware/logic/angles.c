#include "logic/angles.h"

#include "logic/saturate.h"

/* Wrapping arithmetic on counts: done in uint16, converted back (gcc and
 * avr-gcc convert modulo 2^16). */
static int16_t wrap(uint16_t v)
{
    return (int16_t)v;
}

static uint16_t signed_by(int8_t sign, uint16_t v)
{
    return sign < 0 ? (uint16_t)(0u - v) : v;
}

void angles_configure(struct angle_config *c, int16_t tilt_sign, int16_t tilt_trim,
                      int16_t gimbal_sign)
{
    c->tilt_sign = (int8_t)(tilt_sign < 0 ? -1 : 1);
    c->tilt_trim = tilt_trim;
    c->gimbal_sign = (int8_t)(gimbal_sign < 0 ? -1 : 1);
}

void tilt_init(struct tilt *t, int16_t raw_now)
{
    t->ref = raw_now;
    t->ref_state = TILT_REF_NONE;
    t->slips = 0;
    t->last_slip = 0;
    t->rejected = 0;
    t->errors_at_ref = 0;
}

void tilt_index(struct tilt *t, const struct angle_config *c, int16_t raw_at_index, uint16_t errors)
{
    /* where the index reads in the current reference, without the trim */
    int16_t slip = wrap(signed_by(c->tilt_sign, (uint16_t)raw_at_index - (uint16_t)t->ref));
    if (t->ref_state == TILT_REF_INDEX) {
        if (slip >= -TILT_SLIP_TOL && slip <= TILT_SLIP_TOL)
            return;
        /* Counts are lost only by illegal transitions (quadrature.h): with
         * none since the latch the upright is still where it was, and an
         * edge elsewhere is a glitch - however near.  Judged from the
         * latch, not from the last edge taken, so glitches cannot walk the
         * reference away window by window. */
        if (errors == t->errors_at_ref || slip < -TILT_INDEX_WINDOW || slip > TILT_INDEX_WINDOW) {
            SAT_INC8(t->rejected);
            return;
        }
        SAT_INC8(t->slips);
    }
    t->last_slip = t->ref_state == TILT_REF_NONE ? 0 : slip;
    t->ref = raw_at_index;
    t->errors_at_ref = errors;
    t->ref_state = TILT_REF_INDEX;
}

void tilt_restore(struct tilt *t, const struct angle_config *c, int16_t raw_now, int16_t phi)
{
    /* phi = s*(raw - ref) + trim  =>  ref = raw - s*(phi - trim) */
    uint16_t off = signed_by(c->tilt_sign, (uint16_t)phi - (uint16_t)c->tilt_trim);
    t->ref = wrap((uint16_t)((uint16_t)raw_now - off));
    t->ref_state = TILT_REF_RESTORED;
    t->last_slip = 0;
}

int16_t tilt_phi(const struct tilt *t, const struct angle_config *c, int16_t raw)
{
    return tilt_phi_step(t, c, raw);
}

int16_t gimbal_alpha(const struct angle_config *c, int16_t raw, int16_t zero)
{
    return gimbal_alpha_step(c, raw, zero);
}

int16_t gimbal_zero_for(const struct angle_config *c, int16_t raw_now, int16_t alpha)
{
    return wrap((uint16_t)((uint16_t)raw_now - signed_by(c->gimbal_sign, (uint16_t)alpha)));
}
