/*
 * hil_loop.c - the per-millisecond loop in C (hil_lib.h, hil_lib_loop): for
 * each control tick of a cart running free, or held by the scenario before
 * its release, the step gyrocart.hil.runner makes, operation for operation in
 * the same order, so that both give the same numbers to the last bit:
 *   the bridges' inputs from the last step's pins (coupling.bridge_from), their
 *   current limit (BridgeMonitor.limit), the flywheel's supply, the plant step,
 *   the held pose or the ground, the junction temperatures (BridgeMonitor.after),
 *   the encoder path (n_sub points on the plant's Hermite curve - one, held -,
 *   Encoders, noise), the current-sense voltages, the MCU's step, the record.
 * Anything else (a step the bridges' monitor records, the ground, a reset) is
 * left to the caller: the loop stops before such a step, undoing the plant's
 * step if it had made it, or right after a step the caller must look at.
 * No -ffast-math, no FMA contraction (hil.mk): the operations are Python's.
 */
#include <math.h>
#include <setjmp.h>
#include <string.h>

#include "hil_lib.h"
#include "hil_parts.h"
#include "hil_proto.h"

static double supply_scale(const struct hil_loop_cfg *c, double t)
{
    if (c->supply_at < 0 || t < c->supply_at)
        return 1.0;
    if (c->supply_ramp <= 0 || t >= c->supply_at + c->supply_ramp)
        return c->supply_to;
    return 1.0 + (c->supply_to - 1.0) * (t - c->supply_at) / c->supply_ramp;
}

/* Plant.interpolate: the cubic Hermite position (index k of p0..v1) at fraction s. */
static double hermite(const struct hil_plant_view *v, int k, double s)
{
    double dt = v->dt;
    double s2 = s * s, s3 = s * s * s;
    double h00 = 2.0 * s3 - 3.0 * s2 + 1.0, h10 = s3 - 2.0 * s2 + s, h01 = -2.0 * s3 + 3.0 * s2,
           h11 = s3 - s2;
    return h00 * v->p0[k] + h10 * dt * v->v0[k] + h01 * v->p1[k] + h11 * dt * v->v1[k];
}

static uint16_t sense_mv(const struct hil_loop_cfg *c, double current)
{
    double mv = fabs(current) * c->sense_mv_per_a;
    return (uint16_t)(mv < 5000.0 ? mv : 5000.0);     /* int(): truncation of a value >= 0 */
}

static void bridge_from(const struct hil_loop_cfg *c, struct hil_loop_state *st,
                        const struct hil_step_out *o)
{
    double top1 = (double)o->pwm_top + 1.0;
    double g = (double)o->gimbal_high / top1, w = (double)o->wheel_high / top1;
    if (!(o->pins & HIL_PIN_GIMBAL_DIR))
        g = -g;
    if (!(o->pins & HIL_PIN_WHEEL_DIR))
        w = -w;
    if (c->rev_gimbal_motor)
        g = -g;
    if (c->rev_wheel_motor)
        w = -w;
    st->gimbal_duty = g;
    st->wheel_duty = w;
    st->gimbal_brake = (o->pins & HIL_PIN_GIMBAL_BRAKE) != 0;
    st->wheel_brake = (o->pins & HIL_PIN_WHEEL_BRAKE) != 0;
}

/* One step; HIL_LOOP_DONE to go on, else why it stopped (*ran: the step was made). */
static int loop_step(const struct hil_loop_cfg *c, struct hil_loop_state *st, const struct hil_plant *pl,
                     const double *z, struct hil_loop_rec *rec, size_t k, size_t *uart_used, int *ran)
{
    struct hil_plant_view v;
    uint32_t n_cyc = c->cycles;
    uint64_t c0 = ls.nominal;
    double dt = (double)n_cyc / (double)F_CPU;
    double t0 = (double)(int64_t)(c0 - c->origin) / (double)F_CPU;
    double tm = t0 + 0.5 * dt;
    *ran = 0;
    if (*uart_used + 0xFFFFu > rec->uart_cap)
        return HIL_LOOP_FULL;

    /* BridgeMonitor.limit: a step in thermal shutdown or at the current limit is the caller's */
    if (st->temp[0] >= c->t_shutdown || st->temp[1] >= c->t_shutdown)
        return HIL_LOOP_MONITOR;
    pl->view(pl->ctx, &v);
    if (fabs(v.alphadot) * c->kg > c->emf_g &&
        fabs(pl->current(pl->ctx, 0, st->gimbal_duty, st->gimbal_brake)) >= c->i_limit)
        return HIL_LOOP_MONITOR;
    if (fabs(v.Omega) * c->kw > c->emf_w &&
        fabs(pl->current(pl->ctx, 1, st->wheel_duty, st->wheel_brake)) >= c->i_limit)
        return HIL_LOOP_MONITOR;

    double gd = st->gimbal_duty, wd = st->wheel_duty * supply_scale(c, tm);
    int gb = st->gimbal_brake, wb = st->wheel_brake;
    pl->save(pl->ctx);
    pl->step(pl->ctx, gd, gb, wd, wb, st->F_d, dt);
    if (st->held) {
        /* the runner's held pose at the step's end */
        double x = (double)(int64_t)(c0 + n_cyc - c->move_start) / (double)(int64_t)(c->move_end - c->move_start);
        double y = x > 0.0 ? x : 0.0;
        double s_end = y < 1.0 ? y : 1.0;
        double phi_h = c->tilt_start + (c->phi0 - c->tilt_start) * s_end;
        pl->hold(pl->ctx, phi_h, phi_h, c->alpha0 * s_end, 0.0, 0.0);
    }
    pl->view(pl->ctx, &v);
    if (!st->held && fabs(v.phi) >= c->ground) {
        pl->restore(pl->ctx);
        return HIL_LOOP_GROUND;
    }
    /* BridgeMonitor.after, its common step: nothing new to record */
    double ig = v.i_gimbal, iw = v.i_wheel;
    double tg = st->temp[0] + (c->t_ambient + c->mon_kp * ig * ig - st->temp[0]) * c->mon_a;
    double tw = st->temp[1] + (c->t_ambient + c->mon_kp * iw * iw - st->temp[1]) * c->mon_a;
    if (!(fabs(ig) <= st->quiet[0] && fabs(iw) <= st->quiet[1] && tg <= st->quiet[2] &&
          tw <= st->quiet[3])) {
        pl->restore(pl->ctx);
        return HIL_LOOP_MONITOR;
    }
    st->temp[0] = tg;
    st->temp[1] = tw;
    uint8_t levels = st->levels;
    st->levels = HIL_LVL_GIMBAL_THERMAL | HIL_LVL_WHEEL_THERMAL;

    /* the encoder path: n_sub points, the last one the plant's state itself */
    unsigned n = st->held || !c->n_sub ? 1 : c->n_sub;
    struct hil_sample smp[3 * 256];
    if (n > 256)
        die("at most 256 encoder points per step");
    struct hil_sample *ts = smp, *gs = smp + n, *ws = smp + 2 * n;
    for (unsigned j = 1; j <= n; j++) {
        double ti, al, th;
        uint32_t off;
        if (j < n) {
            double s = (double)j / (double)n;
            al = hermite(&v, 1, s);
            th = hermite(&v, 2, s);
            ti = hermite(&v, 3, s);
            off = (uint32_t)((uint64_t)n_cyc * j / n);
        } else {
            ti = v.tilt;
            al = v.alpha;
            th = v.theta;
            off = n_cyc;
        }
        ts[j - 1] = (struct hil_sample){ off, c->s_tilt * (ti + c->off_tilt) * c->k_tilt + st->jump_tilt };
        gs[j - 1] = (struct hil_sample){ off, c->s_gimbal * (al + c->off_gimbal) * c->k_gimbal + st->jump_gimbal };
        ws[j - 1] = (struct hil_sample){ off, (c->theta_base + th) * c->k_tach };
    }
    if (c->noise_tilt != 0.0)
        for (unsigned j = 0; j < n; j++)
            ts[j].pos = ts[j].pos + *z++ * c->noise_tilt;
    if (c->noise_gimbal != 0.0)
        for (unsigned j = 0; j < n; j++)
            gs[j].pos = gs[j].pos + *z++ * c->noise_gimbal;

    struct step_in in = {
        .cycles = n_cyc, .adc_mv = { sense_mv(c, ig), sense_mv(c, iw) }, .levels = levels,
        .samples = smp, .counts = { n, n, n },
    };
    hil_step(&in);
    *ran = 1;
    struct hil_step_out o;
    hil_step_result(&o, c0);

    rec->cycle[k] = o.cycle;        /* the actual cycle (a step ends after the instruction reaching its end) */
    rec->phi[k] = v.phi;
    rec->tilt[k] = v.tilt;
    rec->alpha[k] = v.alpha;
    rec->phidot[k] = v.phidot;
    rec->alphadot[k] = v.alphadot;
    rec->Omega[k] = v.Omega;
    rec->tilt_pos[k] = ts[n - 1].pos;
    rec->gimbal_pos[k] = gs[n - 1].pos;
    rec->pins[k] = o.pins;
    rec->flags[k] = o.flags;
    rec->undriven[k] = o.undriven;
    rec->floating[k] = o.floating;
    rec->illegal_tilt[k] = o.illegal_tilt;
    rec->illegal_gimbal[k] = o.illegal_gimbal;
    rec->pwm_top[k] = o.pwm_top;
    rec->gimbal_high[k] = o.gimbal_high;
    rec->wheel_high[k] = o.wheel_high;
    rec->resets[k] = o.resets;
    rec->hold_left[k] = o.hold_left;
    rec->gimbal_min_gap[k] = o.gimbal_min_gap;
    rec->reset_offset[k] = o.reset_offset;
    rec->gimbal_edges[k] = o.gimbal_edges;
    rec->n_uart[k] = o.n_uart;
    for (size_t i = 0; i < uout_n; i++)
        rec->uart[(*uart_used)++] = uout[i].b;
    uart_out_clear();
    uint8_t *w = rec->watch + k * watch_len;
    for (unsigned i = 0; i < n_watch; i++) {
        memcpy(w, avr->data + watches[i].addr, watches[i].len);
        w += watches[i].len;
    }
    /* the bridges' inputs over the next step; the row shows them (runner: after the reply) */
    bridge_from(c, st, &o);
    rec->gimbal_duty[k] = st->gimbal_duty;
    rec->wheel_duty[k] = st->wheel_duty;
    rec->gimbal_brake[k] = (uint8_t)st->gimbal_brake;
    rec->wheel_brake[k] = (uint8_t)st->wheel_brake;
    if ((o.flags & (HIL_OUT_RESET | HIL_OUT_STOPPED)) || o.hold_left || o.floating)
        return HIL_LOOP_EVENT;
    if (st->stop_on_uart && o.n_uart)
        return HIL_LOOP_UART;
    return HIL_LOOP_DONE;
}

int hil_lib_loop(const struct hil_loop_cfg *cfg, struct hil_loop_state *st,
                 const struct hil_plant *plant, uint32_t max_steps, const double *z,
                 struct hil_loop_rec *rec, size_t *uart_used, int *stop)
{
    volatile uint32_t k = 0;
    *uart_used = 0;
    *stop = HIL_LOOP_DONE;
    if (lib_check() != 0)
        return -1;
    if (setjmp(lib_jmp)) {
        lib_mark_broken();
        return -1;
    }
    size_t n = st->held || !cfg->n_sub ? 1 : cfg->n_sub;
    size_t per_step = (size_t)(cfg->noise_tilt != 0.0) * n + (size_t)(cfg->noise_gimbal != 0.0) * n;
    while (k < max_steps) {
        int ran;
        int why = loop_step(cfg, st, plant, z ? z + (size_t)k * per_step : NULL, rec, k, uart_used, &ran);
        if (ran)
            k++;
        if (why != HIL_LOOP_DONE) {
            *stop = why;
            break;
        }
    }
    return (int)k;
}
