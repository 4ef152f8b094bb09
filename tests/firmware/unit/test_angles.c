/*
 * test_angles.c - tilt index/trim/sign and gimbal zero/sign
 * (firmware/logic/angles.c), including wrap-around of the raw counts.
 */
#include <stdint.h>

#include "check.h"
#include "logic/angles.h"

static void test_tilt(void)
{
    struct angle_config c;
    struct tilt t;
    angles_configure(&c, 1, 0, 1);
    tilt_init(&t, 0);
    CHECK(t.ref_state == TILT_REF_NONE, "power-up: no absolute reference");
    CHECK_EQ_INT(tilt_phi(&t, &c, 37), 37, "before the index phi is relative to power-up");
    tilt_index(&t, &c, 120, 0);
    CHECK(t.ref_state == TILT_REF_INDEX && t.last_slip == 0, "index seen: absolute");
    CHECK_EQ_INT(tilt_phi(&t, &c, 120), 0, "phi = 0 at the index");
    CHECK_EQ_INT(tilt_phi(&t, &c, 420), 300, "15 degrees = 300 counts past the index");
    angles_configure(&c, -1, 0, 1);
    CHECK_EQ_INT(tilt_phi(&t, &c, 420), -300, "tilt_sign -1 reverses phi");
    angles_configure(&c, -1, 7, 1);
    CHECK_EQ_INT(tilt_phi(&t, &c, 420), -293, "trim is added after the sign");
    CHECK_EQ_INT(tilt_phi(&t, &c, 120), 7, "at the index phi reads the trim");
    angles_configure(&c, 0, 0, 0);
    CHECK(c.tilt_sign == 1 && c.gimbal_sign == 1, "sign 0 reads +1");

    /* re-latching: within the tolerance nothing changes */
    angles_configure(&c, 1, 0, 1);
    tilt_index(&t, &c, 121, 3);
    CHECK(t.ref == 120 && t.slips == 0, "index 1 count off (edge direction): not re-latched");
    tilt_index(&t, &c, 119, 3);
    CHECK(t.ref == 120 && t.slips == 0, "-1 count: not re-latched");
    tilt_index(&t, &c, 125, 3);
    CHECK(t.ref == 125 && t.slips == 1 && t.last_slip == 5,
          "5 lost counts (with illegal transitions): re-latched, slip counted and reported");
    angles_configure(&c, -1, 0, 1);
    tilt_index(&t, &c, 115, 4);
    CHECK(t.ref == 115 && t.slips == 2 && t.last_slip == 10, "slip is reported in phi units (sign applied)");

    /* wrap-around of the raw counter */
    angles_configure(&c, 1, 0, 1);
    tilt_init(&t, 0);
    tilt_index(&t, &c, 32760, 65535);
    CHECK_EQ_INT(tilt_phi(&t, &c, -32766), 10, "raw wrapping 32767 -> -32768 keeps phi continuous");
    tilt_index(&t, &c, -32760, 0);
    CHECK(t.slips == 1 && t.last_slip == 16, "a slip across the wrap is measured right (%d)", t.last_slip);
    angles_configure(&c, -1, 200, 1);
    CHECK_EQ_INT(tilt_phi(&t, &c, (int16_t)(uint16_t)(65536 - 32760 - 600)), 800, "sign -1, trim 200, 600 counts back: 800");
    /* extreme differences: wraps, no undefined behaviour */
    t.ref = INT16_MIN;
    angles_configure(&c, -1, -200, -1);
    int16_t p = tilt_phi(&t, &c, INT16_MAX);
    CHECK_EQ_INT(p, -199, "extreme raw/ref differences wrap modulo 2^16");

    /* restore after a reset */
    angles_configure(&c, -1, 13, 1);
    tilt_init(&t, 0);
    tilt_restore(&t, &c, 0, 42);
    CHECK(t.ref_state == TILT_REF_RESTORED && tilt_phi(&t, &c, 0) == 42, "restore: the current count reads the recorded phi");
    CHECK_EQ_INT(tilt_phi(&t, &c, 10), 32, "and moves with the counts (sign -1)");
    /* estimate: ref = 0 - (-1)*(42 - 13) = 29; the true index is at 25,
     * i.e. the cart was really 4 counts further (in phi) than recorded */
    tilt_index(&t, &c, 25, 9);
    CHECK(t.ref_state == TILT_REF_INDEX && t.ref == 25 && t.slips == 0 && t.last_slip == 4,
          "first index after a restore re-references and reports the estimate's error (%d)", t.last_slip);
}

static void test_gimbal(void)
{
    struct angle_config c;
    angles_configure(&c, 1, 0, 1);
    CHECK_EQ_INT(gimbal_alpha(&c, 500, 0), 500, "alpha = raw - zero");
    angles_configure(&c, 1, 0, -1);
    CHECK_EQ_INT(gimbal_alpha(&c, 500, 100), -400, "gimbal_sign -1 reverses alpha");
    CHECK_EQ_INT(gimbal_alpha(&c, -32768, 32767), -1, "wrap: -32768 - 32767 = +1 count, reversed");
    int16_t z = gimbal_zero_for(&c, 1234, -777);
    CHECK_EQ_INT(gimbal_alpha(&c, 1234, z), -777, "gimbal_zero_for makes the current count read the recorded alpha");
    angles_configure(&c, 1, 0, 1);
    z = gimbal_zero_for(&c, -32768, 30000);
    CHECK_EQ_INT(gimbal_alpha(&c, -32768, z), 30000, "and across the wrap");
}

/* Once referenced, an index far from the reference is a glitch on its line:
 * rejected and counted, never latched; within the window it is a slip if
 * the decoder has counted illegal transitions since the latch, else a
 * glitch too. */
static void test_index_window(void)
{
    struct angle_config c;
    struct tilt t;
    angles_configure(&c, 1, 0, 1);
    tilt_init(&t, 0);
    tilt_index(&t, &c, 1000 + TILT_INDEX_WINDOW + 60, 7);
    CHECK(t.ref == 1000 + TILT_INDEX_WINDOW + 60 && t.rejected == 0, "the first index is taken wherever it is");
    tilt_init(&t, 0);
    tilt_index(&t, &c, 100, 7);
    tilt_index(&t, &c, 100 + TILT_INDEX_WINDOW + 1, 8);
    CHECK(t.ref == 100 && t.slips == 0 && t.rejected == 1, "beyond the window: rejected, not latched");
    tilt_index(&t, &c, 100 - TILT_INDEX_WINDOW - 1, 8);
    CHECK(t.ref == 100 && t.rejected == 2, "on the other side too");
    tilt_index(&t, &c, 100 + TILT_INDEX_WINDOW, 8);
    CHECK(t.ref == 100 + TILT_INDEX_WINDOW && t.slips == 1 && t.rejected == 2, "at the window's edge: a slip, re-latched");
    for (int k = 0; k < 300; k++)
        tilt_index(&t, &c, 5000, 9);
    CHECK_EQ_INT(t.rejected, 255, "the count saturates");
}

/* Glitches on the index line inside the window, with no illegal transition
 * (no count can have been lost): none moves the reference, however many,
 * and each is counted.  Before, each one taken re-referenced the tilt and
 * the next was judged from there, so they walked the upright away. */
static void test_index_glitches_do_not_walk(void)
{
    struct angle_config c;
    struct tilt t;
    angles_configure(&c, -1, 5, 1);
    tilt_init(&t, 0);
    tilt_index(&t, &c, 400, 1234);
    for (int k = 1; k <= 20; k++) {
        /* 2..TILT_INDEX_WINDOW counts off, either side; then one the same
         * way off the last */
        int16_t off = (int16_t)(TILT_SLIP_TOL + 1 + (7 * k) % (TILT_INDEX_WINDOW - TILT_SLIP_TOL));
        int16_t g = (int16_t)(k % 2 ? 400 + off : 400 - off);
        tilt_index(&t, &c, g, 1234);
        tilt_index(&t, &c, (int16_t)(g + (k % 2 ? TILT_SLIP_TOL + 1 : -TILT_SLIP_TOL - 1)), 1234);
    }
    CHECK(t.ref == 400 && t.slips == 0 && t.last_slip == 0, "glitches in the window leave the upright (ref %d)", t.ref);
    CHECK_EQ_INT(t.rejected, 40, "and are counted as rejected");
    tilt_index(&t, &c, 401, 1234);
    CHECK(t.ref == 400 && t.rejected == 40, "the index itself (1 count off) is neither");
    /* the counter wraps: a change is a change */
    tilt_index(&t, &c, 412, 1235);
    CHECK(t.ref == 412 && t.slips == 1 && t.last_slip == -12, "after an illegal transition a slip is taken");
    tilt_index(&t, &c, 420, 1235);
    CHECK(t.ref == 412 && t.rejected == 41, "and the next edge is judged from the new latch's count");
}

int main(void)
{
    test_index_window();
    test_index_glitches_do_not_walk();
    test_tilt();
    test_gimbal();
    return check_done();
}
