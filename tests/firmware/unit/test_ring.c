/* Host tests of firmware/logic/ring.c: FIFO order, full/empty, wrap of the free-running indices. */
#include <stdint.h>

#include "check.h"
#include "logic/ring.h"

static volatile uint8_t buf[16];

int main(void)
{
    struct ring r;
    volatile uint8_t big[256];

    CHECK(!ring_init(&r, buf, 0), "size 0 refused");
    CHECK(!ring_init(&r, buf, 12), "size 12 (not a power of two) refused");
    CHECK(!ring_init(&r, big, 255), "size 255 refused");
    CHECK_EQ_INT(ring_space(&r), 0, "a refused ring has no space");
    CHECK(!ring_put(&r, 1), "a refused ring stores nothing");
    CHECK(ring_init(&r, big, 128), "size 128 accepted");
    for (int i = 0; i < 128; i++)
        ring_put(&r, (uint8_t)i);
    CHECK_EQ_INT(ring_count(&r), 128, "128 stored in a 128 ring");
    CHECK(!ring_put(&r, 0), "129th refused");
    CHECK_EQ_INT(ring_get(&r), 0, "oldest out first");

    CHECK(ring_init(&r, buf, 8), "size 8 accepted");
    CHECK_EQ_INT(ring_count(&r), 0, "new ring empty");
    CHECK_EQ_INT(ring_space(&r), 8, "new ring has 8 free");
    CHECK_EQ_INT(ring_get(&r), -1, "get on empty is -1");
    CHECK_EQ_INT(ring_peek(&r), -1, "peek on empty is -1");

    for (int i = 0; i < 8; i++)
        CHECK(ring_put(&r, (uint8_t)(0xA0 + i)), "put %d", i);
    CHECK(!ring_put(&r, 0xFF), "put on full refused");
    CHECK_EQ_INT(ring_count(&r), 8, "full count");
    CHECK_EQ_INT(ring_space(&r), 0, "full space");
    CHECK_EQ_INT(ring_peek(&r), 0xA0, "peek oldest");
    for (int i = 0; i < 8; i++)
        CHECK_EQ_INT(ring_get(&r), 0xA0 + i, "get %d in order", i);
    CHECK_EQ_INT(ring_get(&r), -1, "empty again");

    /* Run the indices round their 256 wrap many times with a varying fill level. */
    uint8_t next_in = 0, next_out = 0;
    int bad = 0, fill = 0;
    for (int round = 0; round < 2000; round++) {
        int n = (round * 7) % 9;
        for (int i = 0; i < n; i++) {
            bool ok = ring_put(&r, next_in);
            if (ok != (fill < 8)) bad++;
            if (ok) { next_in++; fill++; }
        }
        int m = (round * 5) % 9;
        for (int i = 0; i < m; i++) {
            int16_t v = ring_get(&r);
            if (fill == 0) { if (v != -1) bad++; continue; }
            if (v != next_out) bad++;
            next_out++; fill--;
        }
        if (ring_count(&r) != fill) bad++;
    }
    CHECK_EQ_INT(bad, 0, "order and counts kept across index wrap");

    ring_put(&r, 1);
    ring_put(&r, 2);
    ring_flush(&r);
    CHECK_EQ_INT(ring_count(&r), 0, "flush empties");
    CHECK(ring_put(&r, 3), "usable after flush");
    CHECK_EQ_INT(ring_get(&r), 3, "and in order");
    return check_done();
}
