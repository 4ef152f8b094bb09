/*
 * hil_plant_c.c - the generated C plant (hil/plant/plant_c.h) as the loop's
 * plant (struct hil_plant, hil_lib.h).  The state and the parameters stay the
 * caller's (gyrocart.hil.cloop keeps them in ctypes structs, which its Python
 * side steps with the same plant code between chunks).
 */
#include <string.h>

#include "hil_lib.h"
#include "plant_c.h"

struct plant_c_ctx {
    plant_state *s;
    const plant_params *p;
    plant_state saved;
};
static struct plant_c_ctx ctx;             /* one harness per loaded library: one plant */

static void pc_step(void *c, double gd, int gb, double wd, int wb, double F_d, double dt)
{
    struct plant_c_ctx *x = c;
    plant_step(x->s, x->p, gd, gb, wd, wb, F_d, dt);
}

static void pc_view(void *c, struct hil_plant_view *v)
{
    const plant_state *s = ((struct plant_c_ctx *)c)->s;
    v->phi = s->phi; v->alpha = s->alpha; v->phidot = s->phidot; v->alphadot = s->alphadot;
    v->Omega = s->Omega; v->theta = s->theta; v->tilt = s->tilt;
    memcpy(v->p0, s->p0, sizeof v->p0);
    memcpy(v->v0, s->v0, sizeof v->v0);
    memcpy(v->p1, s->p1, sizeof v->p1);
    memcpy(v->v1, s->v1, sizeof v->v1);
    v->dt = s->dt;
    v->i_gimbal = s->i_gimbal;
    v->i_wheel = s->i_wheel;
}

/* Plant._current(duty, brake, motor, emf), emf as BridgeMonitor.limit computes it */
static double pc_current(void *c, int motor, double duty, int brake)
{
    struct plant_c_ctx *x = c;
    double d = duty < 1.0 ? duty : 1.0;
    d = d > -1.0 ? d : -1.0;
    if (motor == 0) {
        const plant_motor *m = &x->p->gimbal;
        return plant_winding_current(d, brake, m->K_e * m->N * x->s->alphadot, m, &x->p->bridge);
    }
    const plant_motor *m = &x->p->wheel;
    return plant_winding_current(d, brake, m->K_e * x->s->Omega, m, &x->p->bridge);
}

static void pc_save(void *c)
{
    struct plant_c_ctx *x = c;
    x->saved = *x->s;
}

static void pc_restore(void *c)
{
    struct plant_c_ctx *x = c;
    *x->s = x->saved;
}

static void pc_hold(void *c, double phi, double tilt, double alpha, double phidot, double alphadot)
{
    plant_state *s = ((struct plant_c_ctx *)c)->s;
    s->phi = phi; s->tilt = tilt; s->alpha = alpha; s->phidot = phidot; s->alphadot = alphadot;
}

HIL_API void hil_plant_c(struct hil_plant *table, void *plant_state, const void *plant_params)
{
    ctx.s = plant_state;
    ctx.p = plant_params;
    *table = (struct hil_plant){ &ctx, pc_step, pc_view, pc_current, pc_save, pc_restore, pc_hold };
}
