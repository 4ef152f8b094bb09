/*
 * The capture (logic/capture.c): it records the chosen channels of every
 * decimate-th tick, in mask order, from the first tick after the start, and
 * exactly as many records as asked; it refuses bad requests and a start while
 * one runs without changing anything; a stop (mask 0) ends it with what it took; the
 * read gives the values in chunks and nothing past them; and it never writes
 * outside its buffer (guard values around it; ASan too).
 */
#include <string.h>

#include "check.h"
#include "logic/capture.h"
#include "logic/proto.h"

#define CAP_VALUES 40
#define GUARD 0x5A5A

static int16_t ram[CAP_VALUES + 2];         /* guard, buffer, guard */
static int16_t chan[CAP_NCH];               /* the channels' sources */
static const int16_t *src[CAP_NCH];
static struct capture cap;
static uint32_t ticks;

static void setup(void)
{
    memset(&cap, 0, sizeof cap);
    for (int k = 0; k < CAP_VALUES + 2; k++)
        ram[k] = GUARD;
    for (int k = 0; k < CAP_NCH; k++)
        src[k] = &chan[k];
    capture_init(&cap, ram + 1, CAP_VALUES);
    ticks = 100;
}

/* One tick as app.c runs it: new channel values (channel k = 1000 k + tick),
 * then the capture if it records. */
static void tick(void)
{
    ticks++;
    for (int k = 0; k < CAP_NCH; k++)
        chan[k] = (int16_t)(1000 * k + (int)(ticks % 1000u));
    if (cap.st.state == CAP_RUNNING)
        capture_tick(&cap, ticks);
}

static void test_records_in_mask_order(void)
{
    setup();
    /* channels 1, 2 and 7: alpha, gimbal_duty, phi_rate_q8 */
    CHECK_EQ_INT(capture_start(&cap, 0x86, 1, 5, src), ST_OK, "start");
    CHECK_EQ_INT(cap.st.state, CAP_RUNNING, "running");
    for (int i = 0; i < 8; i++)
        tick();
    CHECK_EQ_INT(cap.st.state, CAP_DONE, "done after its 5 records");
    CHECK_EQ_INT(cap.st.count, 5, "5 records");
    CHECK_EQ_INT(cap.st.first_tick, 101, "the first record is the next tick's");
    int ok = 1;
    for (int r = 0; r < 5; r++) {
        int t = 101 + r;
        ok &= ram[1 + 3 * r] == 1000 + t && ram[2 + 3 * r] == 2000 + t && ram[3 + 3 * r] == 7000 + t;
    }
    CHECK(ok, "record r holds channels 1, 2, 7 of tick 101 + r, in that order");
    CHECK_EQ_INT(ram[1 + 15], GUARD, "nothing written after the last record");
    CHECK_EQ_INT(ram[0], GUARD, "nor before the buffer");
}

static void test_decimation(void)
{
    setup();
    CHECK_EQ_INT(capture_start(&cap, 0x01, 3, 4, src), ST_OK, "start, decimate 3");
    int ticks_run = 0;
    while (cap.st.state == CAP_RUNNING && ticks_run < 100) {
        tick();
        ticks_run++;
    }
    CHECK_EQ_INT(ticks_run, 10, "4 records every 3rd tick: ticks 1, 4, 7, 10");
    int ok = 1;
    for (int r = 0; r < 4; r++)
        ok &= ram[1 + r] == 101 + 3 * r;
    CHECK(ok, "record r is tick 101 + 3 r");
    CHECK_EQ_INT(ram[1 + 4], GUARD, "nothing after them");
}

static void test_refusals_change_nothing(void)
{
    setup();
    CHECK_EQ_INT(capture_start(&cap, 0, 1, 5, src), ST_OK, "mask 0: a stop, with nothing to stop");
    CHECK_EQ_INT(capture_start(&cap, 1, 0, 5, src), ST_E_BAD_VALUE, "decimate 0");
    CHECK_EQ_INT(capture_start(&cap, 1, 1, 0, src), ST_E_BAD_VALUE, "no records");
    CHECK_EQ_INT(capture_start(&cap, 0x0F, 1, CAP_VALUES / 4 + 1, src), ST_E_BAD_VALUE,
                 "4 channels: one record more than the buffer holds");
    CHECK_EQ_INT(capture_start(&cap, 0x07, 1, CAP_VALUES / 3 + 1, src), ST_E_BAD_VALUE,
                 "3 channels: 42 values in a buffer of 40");
    CHECK_EQ_INT(capture_start(&cap, 0x01, 1, CAP_VALUES + 1, src), ST_E_BAD_VALUE,
                 "1 channel: one value more than the buffer holds");
    CHECK_EQ_INT(capture_start(&cap, 0xFF, 1, 0xFFFF, src), ST_E_BAD_VALUE, "far more");
    CHECK_EQ_INT(cap.st.state, CAP_IDLE, "still never started");
    CHECK_EQ_INT(cap.st.mask, 0, "nothing taken from the refused ones");
    CHECK_EQ_INT(capture_start(&cap, 0x0F, 1, CAP_VALUES / 4, src), ST_OK, "exactly full");
    tick();
    CHECK_EQ_INT(capture_start(&cap, 0x01, 1, 2, src), ST_E_BUSY, "a start while one runs");
    CHECK_EQ_INT(cap.st.mask, 0x0F, "the running one is kept");
    for (int i = 0; i < CAP_VALUES; i++)
        tick();
    CHECK_EQ_INT(cap.st.count, CAP_VALUES / 4, "it filled the buffer");
    CHECK_EQ_INT(ram[1 + CAP_VALUES], GUARD, "and not one value more");
    CHECK_EQ_INT(ram[1 + CAP_VALUES - 1], 3000 + 100 + CAP_VALUES / 4, "its last value is channel 3 of the last record");
}

static void test_stop_and_read(void)
{
    setup();
    CHECK_EQ_INT(capture_start(&cap, 0x03, 1, 20, src), ST_OK, "start");
    for (int i = 0; i < 7; i++)
        tick();
    uint8_t out[2 * 50];
    CHECK_EQ_INT(capture_start(&cap, 0, 0, 0, src), ST_OK, "mask 0 stops it");
    CHECK_EQ_INT(cap.st.state, CAP_DONE, "a stop ends it");
    CHECK_EQ_INT(cap.st.count, 7, "with the 7 records taken");
    tick();
    CHECK_EQ_INT(cap.st.count, 7, "and no more after it");
    memset(out, 0xEE, sizeof out);
    CHECK_EQ_INT(capture_read(&cap, 0, out, 4), 4, "a chunk of 4");
    int16_t v[4];
    memcpy(v, out, sizeof v);
    CHECK(v[0] == 101 && v[1] == 1101 && v[2] == 102 && v[3] == 1102, "the first two records");
    CHECK_EQ_INT(capture_read(&cap, 10, out, 46), 4, "from value 10: the 4 left of 14");
    memcpy(v, out, sizeof v);
    CHECK(v[0] == 106 && v[3] == 1107, "the last two records");
    CHECK_EQ_INT(out[8], 0xEE, "nothing copied past them");
    CHECK_EQ_INT(capture_read(&cap, 14, out, 46), 0, "nothing at the end");
    CHECK_EQ_INT(capture_read(&cap, 0xFFFF, out, 46), 0, "nor beyond it");
    capture_stop(&cap);
    CHECK_EQ_INT(cap.st.state, CAP_DONE, "a stop when done changes nothing");
    CHECK_EQ_INT(capture_start(&cap, 0x01, 1, 3, src), ST_OK, "a new one after it");
    CHECK_EQ_INT(cap.st.count, 0, "starts from nothing");
}

int main(void)
{
    test_records_in_mask_order();
    test_decimation();
    test_refusals_change_nothing();
    test_stop_and_read();
    return check_done();
}
