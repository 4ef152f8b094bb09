/* Every one of the 16 transitions of the x4 decoder, and whole revolutions. */
#include "check.h"
#include "logic/quadrature.h"

/* Counting-up order of (A << 1) | B. */
static const unsigned char gray_up[4] = {0, 1, 3, 2};

static int position(unsigned char s)
{
    for (int i = 0; i < 4; i++)
        if (gray_up[i] == s)
            return i;
    return -1;
}

int main(void)
{
    /* Expected step from the Gray-code order, independent of the table. */
    for (unsigned prev = 0; prev < 4; prev++) {
        for (unsigned cur = 0; cur < 4; cur++) {
            int diff = (position((unsigned char)cur) - position((unsigned char)prev) + 4) % 4;
            int expect = diff == 0 ? 0 : diff == 1 ? 1 : diff == 3 ? -1 : QUAD_ILLEGAL;
            CHECK_EQ_INT(quad_step((unsigned char)prev, (unsigned char)cur), expect,
                         "step %u%u -> %u%u", prev >> 1, prev & 1, cur >> 1, cur & 1);

            struct quad q;
            quad_init(&q, (unsigned char)prev);
            int r = quad_update(&q, (unsigned char)cur);
            CHECK_EQ_INT(r, expect, "update result %u -> %u", prev, cur);
            CHECK_EQ_INT(q.count, expect == QUAD_ILLEGAL ? 0 : expect, "count after %u -> %u", prev, cur);
            CHECK_EQ_INT(q.errors, expect == QUAD_ILLEGAL ? 1 : 0, "errors after %u -> %u", prev, cur);
            CHECK_EQ_INT(q.state, cur, "state follows the pins %u -> %u", prev, cur);
        }
    }

    /* The tilt encoder: 1800 lines x 4 = 7200 counts per revolution, forward then back. */
    struct quad q;
    quad_init(&q, gray_up[0]);
    for (int i = 1; i <= 7200; i++)
        quad_update(&q, gray_up[i % 4]);
    CHECK_EQ_INT(q.count, 7200, "one revolution forward");
    for (int i = 7199; i >= 0; i--)
        quad_update(&q, gray_up[i % 4]);
    CHECK_EQ_INT(q.count, 0, "and back");
    CHECK_EQ_INT(q.errors, 0, "without errors");

    /* The count wraps modulo 2^16 without undefined behaviour. */
    quad_init(&q, gray_up[0]);
    q.count = 32767;
    quad_update(&q, gray_up[1]);
    CHECK_EQ_INT(q.count, -32768, "wraps at +32767");
    quad_update(&q, gray_up[0]);
    CHECK_EQ_INT(q.count, 32767, "and back below -32768");

    /* Errors count past 255 and wrap modulo 2^16 (readers take differences). */
    quad_init(&q, 0);
    for (int i = 0; i < 600; i++)
        quad_update(&q, (i & 1) ? 0 : 3);
    CHECK_EQ_INT(q.errors, 600, "error counter past 255");
    CHECK_EQ_INT(q.count, 0, "illegal steps never count");
    for (long i = 0; i < 70000; i++)
        quad_update(&q, (i & 1) ? 0 : 3);
    CHECK_EQ_INT(q.errors, 70600 - 65536, "error counter wraps after 65535");
    quad_update(&q, 3);
    CHECK_EQ_INT(q.errors, 70601 - 65536, "and counts on");
    return check_done();
}
