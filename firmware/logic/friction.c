#include "logic/friction.h"

void friction_configure(struct fric_config *c, uint16_t ff_coulomb, uint16_t ff_width,
                        uint16_t ff_viscous, uint16_t dither, uint8_t dither_ticks)
{
    uint16_t mag = ff_coulomb > FRIC_COULOMB_MAX ? FRIC_COULOMB_MAX : ff_coulomb;
    uint16_t w = ff_width < FRIC_WIDTH_MIN ? FRIC_WIDTH_MIN
               : ff_width > FRIC_WIDTH_MAX ? FRIC_WIDTH_MAX : ff_width;
    /* Q4 -> Q11 */
    c->coulomb = (int32_t)mag * 128;
    c->dither = (int32_t)(dither > FRIC_DITHER_MAX ? FRIC_DITHER_MAX : dither) * 128;
    /* rate (Q8) / width (Q12) = 16 rate / w: the sign saturates at |rate| >= w / 16 */
    c->band = (int16_t)((w + 15u) / 16u);
    /* ff_coulomb 2^11 / ff_width, rounded: <= 4095 * 2^11 / 128 + 1/2 < 2^16 */
    c->slope = (uint16_t)(((uint32_t)mag * 2048u + w / 2u) / w);
    c->viscous = (int16_t)(ff_viscous > 32767u ? 32767u : ff_viscous);
    c->ticks = dither_ticks ? dither_ticks : 1u;
    c->terms = (uint8_t)((mag ? FRIC_T_COULOMB : 0u) | (c->viscous ? FRIC_T_VISCOUS : 0u));
}
