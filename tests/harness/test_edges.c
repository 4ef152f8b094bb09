/* Host test of hil/edges.c: where the harness puts each encoder state change. */
#include <math.h>
#include <stdint.h>

#include "check.h"
#include "edges.h"

static struct edge_list l;
static char err[256];

static int plan1(double *u, uint32_t step, uint32_t off, double pos, double scale)
{
    return edges_plan(&l, 0, u, scale, 1000, step, &off, &pos, 1, err, sizeof err);
}

int main(void)
{
    double u = 0.5;
    /* 0.5 -> 10.5 over 1000 cycles: state k is reached at (k - 0.5) * 100 cycles */
    CHECK_EQ_INT(plan1(&u, 1000, 1000, 10.5, 1.0), 0, "ramp up planned");
    CHECK_EQ_INT(l.n, 10, "ten changes");
    int ok = 1;
    for (size_t i = 0; i < l.n; i++)
        ok &= l.ev[i].cycle == 1000 + 50 + 100 * i && l.ev[i].state == (int64_t)i + 1;
    CHECK(ok, "each change at the first cycle at or after its exact crossing");
    CHECK(u == 10.5, "position carried to the end of the step");

    /* down 10.5 -> 7.25 over 325 cycles (100 cycles per state): leaves state 10 when
     * u < 10, i.e. just after 50 cycles -> 51; then 151, 251 */
    edges_clear(&l);
    CHECK_EQ_INT(plan1(&u, 325, 325, 7.25, 1.0), 0, "ramp down planned");
    CHECK_EQ_INT(l.n, 3, "three changes");
    CHECK(l.n == 3 && l.ev[0].cycle == 1051 && l.ev[0].state == 9 &&
          l.ev[1].cycle == 1151 && l.ev[1].state == 8 &&
          l.ev[2].cycle == 1251 && l.ev[2].state == 7, "downward crossings and states");

    /* negative positions: floor, not truncation */
    edges_clear(&l);
    u = 0.5;
    CHECK_EQ_INT(plan1(&u, 200, 200, -1.5, 1.0), 0, "through zero");
    CHECK(l.n == 2 && l.ev[0].state == -1 && l.ev[1].state == -2, "states -1, -2");
    CHECK_EQ_INT(edges_state(-0.25), -1, "floor of -0.25");

    /* offset 0 sets the position: one jump, at the step start */
    edges_clear(&l);
    CHECK_EQ_INT(plan1(&u, 100, 0, 5.5, 1.0), 0, "jump planned");
    CHECK(l.n == 1 && l.ev[0].cycle == 1000 && l.ev[0].state == 5, "a jump is one change at the start");

    /* tach scale: 2 states per pulse; 3 pulses = 6 changes */
    edges_clear(&l);
    u = 0.0;
    CHECK_EQ_INT(plan1(&u, 600, 600, 3.0 * 2.0 / 2.0, 2.0), 0, "tach planned");
    CHECK_EQ_INT(l.n, 6, "two changes per pulse");

    /* several samples: piecewise linear, and sorting across channels keeps ties in order */
    edges_clear(&l);
    {
        double v = 0.0, g = 0.0;
        uint32_t off[3] = { 100, 100, 300 };
        double pos[3] = { 1.0, 1.0, 3.0 };
        CHECK_EQ_INT(edges_plan(&l, 0, &v, 1.0, 0, 300, off, pos, 3, err, sizeof err), 0, "three samples");
        uint32_t off2[1] = { 100 };
        double pos2[1] = { 1.0 };
        CHECK_EQ_INT(edges_plan(&l, 1, &g, 1.0, 0, 300, off2, pos2, 1, err, sizeof err), 0, "second channel");
        edges_sort(&l);
        CHECK(l.n == 4 && l.ev[0].cycle == 100 && l.ev[0].chan == 0 && l.ev[1].cycle == 100 &&
              l.ev[1].chan == 1 && l.ev[2].cycle == 200 && l.ev[3].cycle == 300, "merged in time, ties by creation");
    }

    /* bad requests: nothing appended, message given */
    edges_clear(&l);
    u = 0.0;
    {
        uint32_t off[2] = { 50, 40 };
        double pos[2] = { 1.0, 2.0 };
        CHECK(edges_plan(&l, 2, &u, 1.0, 0, 100, off, pos, 2, err, sizeof err) == -1 && l.n == 0 && u == 0.0,
              "offsets out of order refused: %s", err);
    }
    CHECK(plan1(&u, 100, 101, 1.0, 1.0) == -1 && l.n == 0, "offset beyond the step refused: %s", err);
    CHECK(plan1(&u, 100, 10, NAN, 1.0) == -1 && l.n == 0, "NaN refused: %s", err);
    CHECK(plan1(&u, 100, 10, 1e300, 1.0) == -1 && l.n == 0, "huge position refused: %s", err);
    CHECK(plan1(&u, 100, 10, 3e6, 1.0) == -1 && l.n == 0, "too many changes refused: %s", err);

    edges_free(&l);
    return check_done();
}
