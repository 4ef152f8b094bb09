#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "edges.h"

int64_t edges_state(double u)
{
    return (int64_t)floor(u);
}

static int push(struct edge_list *l, uint64_t cycle, int64_t state, uint8_t chan)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 256;
        struct edge_ev *ev = realloc(l->ev, cap * sizeof *ev);
        if (!ev)
            return -1;
        l->ev = ev;
        l->cap = cap;
    }
    l->ev[l->n++] = (struct edge_ev){ cycle, state, l->seq++, chan };
    return 0;
}

int edges_plan(struct edge_list *out, uint8_t chan, double *u, double scale,
               uint64_t start, uint32_t step, const uint32_t *offset,
               const double *pos, unsigned n, char *err, size_t errlen)
{
    /* Validate everything first: nothing is appended for a bad request. */
    double total = 0, prev = *u;
    for (unsigned i = 0; i < n; i++) {
        double v = pos[i] * scale;
        if (!isfinite(v) || fabs(v) > 4e15) {
            snprintf(err, errlen, "channel %u sample %u: position %g is not a finite number in range", chan, i, pos[i]);
            return -1;
        }
        if (offset[i] > step || (i && offset[i] < offset[i - 1])) {
            snprintf(err, errlen, "channel %u sample %u: offset %u out of order or beyond the step (%u)", chan, i, offset[i], step);
            return -1;
        }
        if (offset[i] != 0)
            total += fabs((double)(edges_state(v) - edges_state(prev)));
        prev = v;
    }
    if (total > EDGES_MAX_PER_STEP) {
        snprintf(err, errlen, "channel %u: %.0f state changes in one step (limit %u)", chan, total, EDGES_MAX_PER_STEP);
        return -1;
    }

    size_t n0 = out->n;
    uint64_t c0 = start;
    double u0 = *u;
    for (unsigned i = 0; i < n; i++) {
        double u1 = pos[i] * scale;
        uint64_t c1 = start + offset[i];
        int64_t s0 = edges_state(u0), s1 = edges_state(u1);
        if (offset[i] == 0 || c1 == c0) {
            /* A jump: the state changes at once (several states at once is
             * what a real encoder cannot do; the decoder will see it). */
            if (s1 != s0 && push(out, c1, s1, chan))
                goto oom;
        } else if (s1 > s0) {
            double span = (double)(c1 - c0) / (u1 - u0);
            for (int64_t k = s0 + 1; k <= s1; k++) {
                uint64_t c = c0 + (uint64_t)ceil(((double)k - u0) * span);
                if (c > c1) c = c1;
                if (push(out, c, k, chan))
                    goto oom;
            }
        } else if (s1 < s0) {
            double span = (double)(c1 - c0) / (u0 - u1);
            for (int64_t k = s0; k > s1; k--) {
                /* leaves state k when u drops below k */
                double t = (u0 - (double)k) * span;
                uint64_t c = c0 + (uint64_t)floor(t) + 1u;
                if (c > c1) c = c1;
                if (push(out, c, k - 1, chan))
                    goto oom;
            }
        }
        c0 = c1;
        u0 = u1;
    }
    *u = u0;
    return 0;
oom:
    out->n = n0;
    snprintf(err, errlen, "out of memory planning channel %u", chan);
    return -1;
}

static int cmp_ev(const void *a, const void *b)
{
    const struct edge_ev *x = a, *y = b;
    if (x->cycle != y->cycle)
        return x->cycle < y->cycle ? -1 : 1;
    return x->seq < y->seq ? -1 : (x->seq > y->seq);
}

void edges_sort(struct edge_list *l)
{
    qsort(l->ev, l->n, sizeof *l->ev, cmp_ev);
}

void edges_clear(struct edge_list *l)
{
    l->n = 0;
}

void edges_free(struct edge_list *l)
{
    free(l->ev);
    l->ev = NULL;
    l->n = l->cap = 0;
}
