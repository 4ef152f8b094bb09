/*
 * test_handoff.c - the hand-off of a staged parameter set and its configuration
 * from the main loop to the tick (firmware/logic/handoff.h), with the tick run
 * at every point where it can interrupt the main loop: before the main loop's
 * poll, between its two reads (inside the read of the pending flag) and after it.
 *
 * A model of app.c's two buffers: a "set" is a version number; the staged set,
 * the committed one (live) and each buffer's configuration hold versions.  After
 * every tick the configuration in force must be the one derived from the set in
 * force: buf[active] == live.  With the reads in the other order (pending first),
 * a tick between them leaves a stale buffer marked ready and the next set is
 * committed with the old configuration: this test fails on that order.
 */
#include <stdint.h>

#include "check.h"
#include "logic/handoff.h"

static volatile uint8_t next_ready;
static uint8_t pend, active;
static unsigned staged, live, buf[2];
static unsigned fire_inside;    /* 1: the next read of the pending flag is interrupted by a tick */
static unsigned mismatches, ticks, commits;

static uint8_t raw_pending(void) { return pend; }

static void tick_body(void)
{
    ticks++;
    if (handoff_commit_due(&next_ready, raw_pending)) {
        live = staged;      /* params_commit_pending */
        pend = 0;
        active ^= 1u;
        next_ready = 0;
        commits++;
    }
    if (buf[active] != live)
        mismatches++;
}

/* params_pending as the main loop sees it: the value is read, then (when armed)
 * the tick interrupts before the main loop's next read. */
static uint8_t pending_interrupted(void)
{
    uint8_t v = pend;
    if (fire_inside) {
        fire_inside = 0;
        tick_body();
    }
    return v;
}

static void main_poll(void)
{
    if (handoff_prepare_due(&next_ready, pending_interrupted)) {
        buf[active ^ 1u] = staged;      /* cart_configure from the staged set */
        next_ready = 1;
    }
}

static void stage(unsigned v)
{
    staged = v;         /* do_set: params_stage_begin .. params_stage_submit */
    pend = 1;
}

static void reset(void)
{
    next_ready = 0;
    pend = 0;
    active = 0;
    staged = live = buf[0] = buf[1] = 0;
    fire_inside = 0;
    mismatches = ticks = commits = 0;
}

int main(void)
{
    /* Every schedule of up to 6 main-loop polls for each of 3 sets, each poll with the
     * tick before it, inside its read of the pending flag, after it, or not at all
     * (2 bits per poll: 4^6 schedules per set), each set staged only once the last one
     * is committed (the dispatcher waits for the commit before the next request). */
    unsigned schedules = 0, lost = 0;
    for (unsigned sched = 0; sched < 4096u; sched++) {
        reset();
        unsigned version = 0, stuck = 0;
        for (unsigned set = 0; set < 3 && !stuck; set++) {
            stage(++version);
            unsigned s = sched, polls = 0;
            while (pend) {
                unsigned how = polls < 6 ? (s & 3u) : 2u;   /* then: tick after each poll */
                s >>= 2;
                polls++;
                if (how == 0)
                    tick_body();
                if (how == 1)
                    fire_inside = 1;
                main_poll();
                fire_inside = 0;
                if (how == 2)
                    tick_body();
                if (polls > 40) {
                    stuck = 1;
                    break;
                }
            }
            /* a few idle rounds: nothing pending, the tick keeps running */
            for (unsigned k = 0; k < 3; k++) {
                if (k == 1)
                    fire_inside = 1;
                main_poll();
                fire_inside = 0;
                tick_body();
            }
        }
        schedules++;
        if (stuck || mismatches || live != version || commits != version)
            lost++;
    }
    CHECK(schedules == 4096u, "%u schedules run", schedules);
    CHECK(lost == 0, "the configuration in force is the committed set's after every tick, every set "
                     "committed once, in every schedule (%u of %u wrong)", lost, schedules);

    /* The interleaving that lost a set with the reads in the other order, by hand:
     * set 1 prepared; the main loop's next poll is interrupted by the tick that commits
     * it; then set 2. */
    reset();
    stage(1);
    main_poll();                    /* buf[1] = 1, ready */
    fire_inside = 1;
    main_poll();                    /* a tick inside the read (where there is one) */
    fire_inside = 0;
    tick_body();                    /* and the next tick: set 1 committed either way */
    CHECK(live == 1 && active == 1 && next_ready == 0, "set 1 in force, nothing ready after the "
          "interrupted poll (live %u active %u ready %u)", live, active, (unsigned)next_ready);
    stage(2);
    main_poll();
    tick_body();
    CHECK(live == 2 && buf[active] == 2 && mismatches == 0, "set 2 in force with its own "
          "configuration (live %u, configuration %u)", live, buf[active]);

    return check_done();
}
