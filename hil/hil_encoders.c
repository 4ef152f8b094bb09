/*
 * hil_encoders.c - the tilt and gimbal quadrature encoders (with the tilt's
 * index) and the flywheel's tachometer on the board's pins: each step's path
 * of positions becomes the exact cycles of the edges (edges.h), applied by a
 * cycle timer as the MCU runs; the harness's own truth about what it put on
 * the pins (illegal double transitions, the gimbal's edge rate) is counted.
 */
#include <stdint.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_cycle_timers.h>

#include "hil_parts.h"
#include "hil_proto.h"

static double chan_u[CH_COUNT];            /* current position of each channel, in states */
static const double chan_scale[CH_COUNT] = { 1.0, 1.0, 2.0 };
static struct edge_list events;
static size_t ev_next;                     /* first event not yet applied */

static int64_t tilt_now;                   /* tilt quadrature state on the pins */
static uint8_t ab_now[2];
static struct enc_counters cnt = { .gim_min_gap = UINT32_MAX };
static uint64_t gim_last_edge;
static int index_glitching;

/* Gray code of quadrature state s: 00 -> 01 -> 11 -> 10 counting up
 * (firmware/logic/quadrature.h); returns (A << 1) | B. */
static uint8_t quad_ab(int64_t s)
{
    static const uint8_t gray[4] = { 0, 1, 3, 2 };
    return gray[(uint64_t)s & 3u];
}

static void apply_state(uint8_t chan, int64_t s)
{
    switch (chan) {
    case CH_TILT: {
        uint8_t ab = quad_ab(s);
        if ((ab ^ ab_now[0]) == 3u)
            cnt.illegal[0]++;
        ab_now[0] = ab;
        pins_drive(IN_TILT_A, ab >> 1);
        pins_drive(IN_TILT_B, ab & 1);
        tilt_now = s;
        if (!index_glitching)
            pins_drive(IN_TILT_INDEX, s == opt.index_state);
        break;
    }
    case CH_GIMBAL: {
        uint8_t ab = quad_ab(s);
        uint8_t ch = (uint8_t)(ab ^ ab_now[1]);
        if (ch) {
            uint64_t gap = avr->cycle - gim_last_edge;
            if (gim_last_edge && gap < cnt.gim_min_gap)
                cnt.gim_min_gap = gap > UINT32_MAX ? UINT32_MAX : (uint32_t)gap;
            gim_last_edge = avr->cycle;
            if (cnt.gim_edges < 0xFFFEu)                 /* saturates */
                cnt.gim_edges = (uint16_t)(cnt.gim_edges + (ch == 3u ? 2u : 1u));
            if (ch == 3u)
                cnt.illegal[1]++;
        }
        ab_now[1] = ab;
        pins_drive(IN_GIMBAL_A, ab >> 1);
        pins_drive(IN_GIMBAL_B, ab & 1);
        break;
    }
    default:
        pins_drive(IN_WHEEL_TACH, ((uint64_t)s & 1u) == 0);   /* high in the first half of each pulse */
        break;
    }
}

void encoders_init(avr_t *a)
{
    (void)a;
    /* Power-up: every encoder at state 0 (A = B = 0, index per --index-state),
     * the tach in its high half. */
    for (unsigned ch = 0; ch < CH_COUNT; ch++)
        apply_state((uint8_t)ch, 0);
}

int encoders_plan(uint64_t start, uint32_t cycles, const struct hil_sample *samples,
                  const unsigned counts[CH_COUNT], char *err, size_t errlen)
{
    double u[CH_COUNT];
    memcpy(u, chan_u, sizeof u);
    edges_clear(&events);
    ev_next = 0;
    unsigned base = 0;
    for (unsigned ch = 0; ch < CH_COUNT; ch++) {
        uint32_t off[256];
        double pos[256];
        if (counts[ch] > 256) {
            snprintf(err, errlen, "more than 256 samples for one channel");
            return -1;
        }
        for (unsigned i = 0; i < counts[ch]; i++) {
            off[i] = samples[base + i].offset;
            pos[i] = samples[base + i].pos;
        }
        if (edges_plan(&events, (uint8_t)ch, &u[ch], chan_scale[ch], start, cycles,
                       off, pos, counts[ch], err, errlen) != 0)
            return -1;
        base += counts[ch];
    }
    edges_sort(&events);
    memcpy(chan_u, u, sizeof u);
    return 0;
}

void encoders_apply_due(void)
{
    while (ev_next < events.n && events.ev[ev_next].cycle <= avr->cycle) {
        apply_state(events.ev[ev_next].chan, events.ev[ev_next].state);
        ev_next++;
    }
}

static avr_cycle_count_t event_cb(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when; (void)param;
    encoders_apply_due();
    return ev_next < events.n ? events.ev[ev_next].cycle : 0;
}

void encoders_arm(void)
{
    avr_cycle_timer_cancel(avr, event_cb, NULL);
    if (ev_next < events.n) {
        uint64_t c = events.ev[ev_next].cycle;
        avr_cycle_timer_register(avr, c > avr->cycle ? c - avr->cycle : 0, event_cb, NULL);
    }
}

/* A glitch on the index line: high for HIL_INDEX_GLITCH_CYCLES, then back
 * to the level the tilt state gives. */
static avr_cycle_count_t glitch_off_cb(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when; (void)param;
    index_glitching = 0;
    pins_drive(IN_TILT_INDEX, tilt_now == opt.index_state);
    return 0;
}

static avr_cycle_count_t glitch_on_cb(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when; (void)param;
    index_glitching = 1;
    pins_drive(IN_TILT_INDEX, 1);
    avr_cycle_timer_register(avr, HIL_INDEX_GLITCH_CYCLES, glitch_off_cb, NULL);
    return 0;
}

void encoders_glitch(uint32_t at)
{
    avr_cycle_timer_register(avr, at, glitch_on_cb, NULL);
}

void encoders_glitch_cancel(void)
{
    avr_cycle_timer_cancel(avr, glitch_on_cb, NULL);
}

void encoders_reset(void)
{
    if (index_glitching)             /* its end was a cycle timer: gone with the reset */
        glitch_off_cb(avr, 0, NULL);
}

void encoders_take(struct enc_counters *c)
{
    *c = cnt;
    cnt.gim_min_gap = UINT32_MAX;
    cnt.gim_edges = 0;
}
