/*
 * handoff.h - how a staged parameter set and the configuration derived from it
 * reach the control tick together (app.c).  Pure C99, host-tested
 * (tests/firmware/unit/test_handoff.c).
 *
 * The protocol stages a set: params_pending() (params.h) is 1 from its submit
 * to its commit.  The main loop derives the configuration from the staged set
 * into the buffer the tick does not use, then sets next_ready.  The tick, seeing
 * next_ready and a pending set, commits the set, switches to that buffer and
 * clears next_ready, all in one tick.  Only the main loop sets next_ready, only
 * the tick clears it.
 *
 * Why the main loop reads next_ready before params_pending(): in the other
 * order a tick can run between the two reads, commit the pending set and clear
 * next_ready; the main loop then derives a second configuration from the set
 * just committed and marks it ready with nothing pending, and the next set is
 * committed with that stale configuration - acknowledged with its new values,
 * the old ones in force (an M_2 set while balancing had no effect in the HIL).
 * In this order a tick between the reads commits nothing (next_ready is 0), so
 * a pending set read afterwards is still pending.  The tick's reads may come in
 * either order: the main loop does not run during the tick.
 *
 * `pending` is params_pending; a parameter so that the host test can run a tick
 * between the reads.  Inlined with a constant, it is a direct call.
 */
#ifndef GYROCART_HANDOFF_H
#define GYROCART_HANDOFF_H

#include <stdint.h>

/* Main loop: 1 if the staged set needs its configuration derived now. */
static inline uint8_t handoff_prepare_due(const volatile uint8_t *next_ready, uint8_t (*pending)(void))
{
    if (*next_ready)
        return 0;
    return pending();
}

/* Tick: 1 if the staged set and its configuration are to be put in force now. */
static inline uint8_t handoff_commit_due(const volatile uint8_t *next_ready, uint8_t (*pending)(void))
{
    if (!*next_ready)
        return 0;
    return pending();
}

#endif
