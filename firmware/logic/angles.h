/*
 * angles.h - encoder counts to the control law's angles: signs, the tilt
 * index and trim, the gimbal zero.  Pure C99; counts are the wrapping int16
 * counts of quadrature.h, read as differences.
 *
 * Tilt (1800 lines, x4 = 7200 counts/rev = 20 counts/degree):
 *   phi = tilt_sign * (raw - ref) + tilt_trim
 * ref is the count latched at the encoder's index, which marks the upright;
 * tilt_trim corrects where the index sits.  Until the index has been seen
 * ref is the power-up count and the reference is TILT_REF_NONE: phi is
 * relative to wherever the cart was at power-up, the supervisor refuses to
 * arm, and the status says so.  After a reset recovery the reference is
 * TILT_REF_RESTORED (estimated from the .noinit record) until the next index.
 * The index is re-latched on a pass that disagrees by more than
 * TILT_SLIP_TOL counts (lost counts) if the decoder has counted illegal
 * transitions since the latch - the only way counts are lost; each such
 * slip is counted.
 *
 * Gimbal: alpha = gimbal_sign * (raw - zero); zero is the count at power-up
 * (the gimbal is where it rests then: braked, see supervisor.h), so alpha is
 * relative to the power-up position.  Counts per revolution and gearing
 * (GIMBAL_CPR, GIMBAL_GEAR) convert gains on the host; the firmware works in
 * counts throughout.
 */
#ifndef GYROCART_ANGLES_H
#define GYROCART_ANGLES_H

#include <stdint.h>

#include "logic/mul16.h"   /* TICK_INLINE */

#define TILT_REF_NONE     0   /* no index yet: no absolute reference */
#define TILT_REF_INDEX    1   /* referenced at the index */
#define TILT_REF_RESTORED 2   /* estimated from the reset record; not absolute */

/* An index pulse is latched on one edge, so the two directions of passage
 * see it one count apart; re-latch only beyond this. */
#define TILT_SLIP_TOL 1

/* Once referenced, an index that reads further than this from the reference
 * (2 deg) is not the index but a glitch on its line (INT0 is sensed
 * asynchronously: a spike triggers it): it is rejected and counted, not
 * latched, even after illegal transitions.  A real slip that large comes
 * with so many of them that the supervisor faults on the encoder.  Nearer
 * edges are glitches too unless the decoder has counted illegal transitions
 * since the latch (tilt_index). */
#define TILT_INDEX_WINDOW 40

struct angle_config {
    int8_t tilt_sign;    /* +1 or -1 */
    int16_t tilt_trim;   /* counts, added after the sign */
    int8_t gimbal_sign;  /* +1 or -1 */
};

struct tilt {
    int16_t ref;         /* raw count at the upright (index) */
    uint8_t ref_state;   /* TILT_REF_* */
    uint8_t slips;       /* index re-latches beyond the tolerance, saturating */
    int16_t last_slip;   /* phi-counts of the last correction (restored: the estimate's error) */
    uint8_t rejected;    /* index edges not latched (glitches), saturating */
    uint16_t errors_at_ref; /* the decoder's illegal-transition count at the latch */
};

void angles_configure(struct angle_config *c, int16_t tilt_sign, int16_t tilt_trim,
                      int16_t gimbal_sign);

/* Power-up: reference at the current count, no index. */
void tilt_init(struct tilt *t, int16_t raw_now);

/* The index was seen; raw_at_index is the count latched with it, errors the
 * tilt decoder's illegal-transition counter as it reads now (as is: it
 * wraps, quadrature.h).  Once referenced, an edge off the reference by more
 * than TILT_SLIP_TOL is taken (a slip) only if the counter has moved since
 * the latch and the edge is within TILT_INDEX_WINDOW; else it is rejected. */
void tilt_index(struct tilt *t, const struct angle_config *c, int16_t raw_at_index, uint16_t errors);

/* Reset recovery: choose ref so that the current count reads phi. */
void tilt_restore(struct tilt *t, const struct angle_config *c, int16_t raw_now, int16_t phi);

int16_t tilt_phi(const struct tilt *t, const struct angle_config *c, int16_t raw);

int16_t gimbal_alpha(const struct angle_config *c, int16_t raw, int16_t zero);

/* The same two, inline, for the control tick (one implementation: the
 * functions above call these; a call from the tick costs a register save). */
TICK_INLINE int16_t tilt_phi_step(const struct tilt *t, const struct angle_config *c, int16_t raw)
{
    /* wrapping arithmetic in uint16, converted back (modulo 2^16) */
    uint16_t d = (uint16_t)raw - (uint16_t)t->ref;
    if (c->tilt_sign < 0)
        d = (uint16_t)(0u - d);
    return (int16_t)(uint16_t)(d + (uint16_t)c->tilt_trim);
}

TICK_INLINE int16_t gimbal_alpha_step(const struct angle_config *c, int16_t raw, int16_t zero)
{
    uint16_t d = (uint16_t)raw - (uint16_t)zero;
    if (c->gimbal_sign < 0)
        d = (uint16_t)(0u - d);
    return (int16_t)d;
}

/* Reset recovery: the zero for which the current count reads alpha. */
int16_t gimbal_zero_for(const struct angle_config *c, int16_t raw_now, int16_t alpha);

#endif
