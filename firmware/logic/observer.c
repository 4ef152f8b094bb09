#include "logic/observer.h"

#include "config.h"   /* CONTROL_HZ */
#include "logic/filter.h"

void observer_configure(struct obs_config *c, uint16_t obs_hz, uint16_t obs_k5, uint16_t obs_cm,
                        int16_t obs_h, uint16_t obs_max)
{
    uint16_t hz = obs_hz > OBS_HZ_MAX ? OBS_HZ_MAX : obs_hz;
    uint32_t k5 = obs_k5 > 32767u ? 32767u : obs_k5;
    c->on = hz != 0;
    c->cm = (int16_t)(obs_cm > 32767u ? 32767u : obs_cm);
    c->h = obs_h;
    c->lim = (int32_t)(obs_max > OBS_MAX_MAX ? OBS_MAX_MAX : obs_max) * 256;   /* Q4 -> Q12 */
    c->a = 0;               /* off: a and G are what the formulas give at f_Q = 0 */
    c->g = 0;
    if (!hz)
        return;
    c->a = rate_coef(hz, CONTROL_HZ);
    /* G = (1 - a) k5 w, w = 2 pi f_Q / f_tick, in 32 bits: k5 (1 - a) Q4 (floor, so
     * <= 32767) x w Q14 (floor, <= 2 pi 2^13 for f_Q <= f_tick / 2) < 2^31; Q18 -> Q4
     * is >> 14, rounded.  G <= k5 / e (the maximum of x exp(-x)): <= OBS_G_MAX, the
     * bound observer_step's proof uses (the clamp is the last line). */
    uint32_t ka = (k5 * (65536u - c->a)) >> 16;
    uint32_t w = ((TWO_PI_Q28 / CONTROL_HZ) * hz) >> 14;
    uint32_t g = (ka * w + 8192u) >> 14;
    c->g = (int16_t)(g > OBS_G_MAX ? OBS_G_MAX : g);
}
