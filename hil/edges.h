/*
 * edges.h - turn piecewise-linear encoder positions into the exact cycles
 * at which the encoder's output state changes.  Pure C (no simavr): the
 * harness feeds the events to the simulated pins.
 *
 * A channel's position u is in "states" (quadrature: one state per x4 count;
 * tach: two states per pulse, high then low); its state is floor(u).  Moving
 * linearly from (c0, u0) to (c1, u1), the state becomes k at the first
 * cycle >= the exact crossing time of k (upwards) or of k + 1 (downwards).
 */
#ifndef GYROCART_HIL_EDGES_H
#define GYROCART_HIL_EDGES_H

#include <stddef.h>
#include <stdint.h>

struct edge_ev {
    uint64_t cycle;
    int64_t state;      /* floor(u) after the change */
    uint32_t seq;       /* order of creation: ties on cycle keep it */
    uint8_t chan;
};

struct edge_list {
    struct edge_ev *ev;
    size_t n, cap;
    uint32_t seq;
};

/* Largest state change a single step may ask for (guards against garbage). */
#define EDGES_MAX_PER_STEP 2000000u

/*
 * Append the changes of channel `chan` for one step starting at absolute
 * cycle `start`: a path through the points (offset[i], pos[i]) * scale,
 * starting from *u (in states) at `start`.  A point at offset 0 sets the
 * position without interpolation.  *u is updated to the last point.
 * Offsets must be non-decreasing and <= step; returns 0, or -1 with a
 * message in err (nothing appended then).
 */
int edges_plan(struct edge_list *out, uint8_t chan, double *u, double scale,
               uint64_t start, uint32_t step, const uint32_t *offset,
               const double *pos, unsigned n, char *err, size_t errlen);

/* Sort by cycle, ties in creation order. */
void edges_sort(struct edge_list *l);

void edges_clear(struct edge_list *l);
void edges_free(struct edge_list *l);

/* floor() of a position in states, as an integer. */
int64_t edges_state(double u);

#endif
