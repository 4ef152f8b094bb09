/*
 * test_storage.c - the A/B EEPROM record: blank and corrupt EEPROMs, a
 * record of another table, the record's bytes against the documented
 * layout, save-reboot-read many times in a row, and a reset after every
 * byte of a save (clean and with the interrupted byte torn): the load must
 * give the old set or the new one, never a mix.
 */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "fake_hal.h"
#include "logic/frame.h"
#include "logic/params.h"
#include "logic/storage.h"

/* ---- the EEPROM: fake_hal's, writes only into the record slots -------------- */
static uint32_t rng = 99u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* A torn byte: random, from the test's own sequence. */
static uint8_t torn_byte(void)
{
    return (uint8_t)rnd();
}

static void breach(const char *what, unsigned long value)
{
    CHECK(0, "%s: %lu", what, value);
}

static void ee_setup(void)
{
    fake_hal_reset();
    fake_hal_breach = breach;
    fake_hal.ee_write_lo = STORAGE_BASE;
    fake_hal.ee_write_hi = STORAGE_BASE + 2 * STORAGE_STRIDE;
    fake_hal.ee_torn_byte = torn_byte;
}

static void ee_blank(void)
{
    memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
}

/* ---- helpers ---------------------------------------------------------------- */
static void random_values(struct params *p)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct param_desc d;
        params_desc(id, &d);
        params_put(p, id, d.min + (int32_t)(rnd() % (uint32_t)(d.max - d.min + 1)));
    }
}

static int same(const struct params *a, const struct params *b)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        if (params_get(a, id) != params_get(b, id))
            return 0;
    return 1;
}

/* A whole save, as the main loop runs it; returns the final step result. */
static enum storage_step save_all(const struct params *p)
{
    storage_save_begin(p);
    enum storage_step r;
    int guard = 0;
    while ((r = storage_save_step()) == STORAGE_BUSY && guard++ < 1000) {
    }
    CHECK(!storage_saving(), "save finished");
    return r;
}

/* ---- tests ------------------------------------------------------------------- */
static void test_blank(void)
{
    ee_blank();
    struct params p;
    memset(&p, 0x5A, sizeof p);
    struct params before = p;
    uint8_t flags = 0xAA;
    uint16_t seq = 77;
    CHECK_EQ_INT(storage_load(&p, &flags, &seq), STORAGE_NO_SLOT, "blank EEPROM: no record");
    CHECK_EQ_INT(flags, BOOT_EE_BLANK, "blank reported");
    CHECK_EQ_INT(seq, 0, "seq 0 without a record");
    CHECK(memcmp(&p, &before, sizeof p) == 0, "values untouched when there is no record");

    memset(fake_hal.ee, 0x00, sizeof fake_hal.ee);   /* never-programmed chips are 0xFF; all zero is corrupt */
    CHECK_EQ_INT(storage_load(&p, &flags, &seq), STORAGE_NO_SLOT, "zeroed EEPROM: no record");
    CHECK_EQ_INT(flags, BOOT_EE_CORRUPT, "zeroed EEPROM reported corrupt");
}

/* The bytes of slot A after the first save, built from the documented layout. */
static void test_layout(void)
{
    ee_blank();
    struct params p;
    random_values(&p);
    fake_hal.ee_writes = 0;
    CHECK_EQ_INT(save_all(&p), STORAGE_DONE, "first save done");
    CHECK_EQ_INT(fake_hal.ee_writes, STORAGE_RECORD_LEN + 1, "one write per record byte plus the commit byte");
    uint8_t want[STORAGE_RECORD_LEN];
    uint16_t hash = params_table_hash();
    want[0] = STORAGE_COMMIT;
    want[1] = 1;                      /* format */
    want[2] = PARAM_COUNT;
    want[3] = (uint8_t)hash;
    want[4] = (uint8_t)(hash >> 8);
    want[5] = 1;                      /* seq of the first save, little-endian */
    want[6] = 0;
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        uint16_t raw = (uint16_t)params_get(&p, id);
        want[7 + 2 * id] = (uint8_t)raw;
        want[8 + 2 * id] = (uint8_t)(raw >> 8);
    }
    uint16_t crc = frame_crc(0, want + 1, (uint8_t)(STORAGE_RECORD_LEN - 3));
    want[STORAGE_RECORD_LEN - 2] = (uint8_t)crc;
    want[STORAGE_RECORD_LEN - 1] = (uint8_t)(crc >> 8);
    CHECK(memcmp(fake_hal.ee + STORAGE_BASE, want, sizeof want) == 0, "slot A holds exactly the documented record");
    int rest_blank = 1;
    for (int a = 0; a < FAKE_EE_SIZE; a++)
        if (a < (int)STORAGE_BASE || a >= (int)(STORAGE_BASE + STORAGE_RECORD_LEN))
            rest_blank &= fake_hal.ee[a] == 0xFF;
    CHECK(rest_blank, "nothing else written");
    CHECK_EQ_INT(storage_save_slot(), 0, "first save went to slot A");
    CHECK_EQ_INT(storage_save_seq(), 1, "with seq 1");
}

/* ODrive lost the third save in a row: save, reboot, read, many times. */
static void test_save_reboot_read(void)
{
    ee_blank();
    int ok = 0;
    const int rounds = 40;
    for (int k = 0; k < rounds; k++) {
        struct params p, q;
        random_values(&p);
        enum storage_step r = save_all(&p);
        /* "reboot": nothing but the EEPROM survives; load as at start-up */
        uint8_t flags;
        uint16_t seq;
        memset(&q, 0, sizeof q);
        uint8_t slot = storage_load(&q, &flags, &seq);
        int good = r == STORAGE_DONE && slot == (uint8_t)(k & 1) && seq == (uint16_t)(k + 1) && flags == 0 && same(&p, &q);
        if (!good)
            printf("# round %d: result %d slot %u seq %u flags %u same %d\n", k, r, slot, seq, flags, same(&p, &q));
        ok += good;
    }
    CHECK_EQ_INT(ok, rounds, "%d saves in a row, each read back after a reboot, slots alternating", rounds);
}

/* Reset after every byte of a save (and with that byte torn). */
static void test_reset_every_byte(void)
{
    struct params older, old, fresh;
    random_values(&older);
    random_values(&old);
    random_values(&fresh);
    static uint8_t image[FAKE_EE_SIZE];
    /* Cases: a blank EEPROM with one record, and one with both slots used. */
    for (int both = 0; both < 2; both++) {
        ee_blank();
        if (both)
            save_all(&older);
        save_all(&old);
        memcpy(image, fake_hal.ee, sizeof image);
        uint16_t old_seq;
        storage_load(0, 0, &old_seq);
        for (fake_hal.ee_tear = 0; fake_hal.ee_tear < 2; fake_hal.ee_tear++) {
            int old_seen = 0, new_seen = 0, bad = 0;
            long steps = STORAGE_RECORD_LEN + 1;
            for (long cut = 0; cut <= steps; cut++) {
                memcpy(fake_hal.ee, image, sizeof fake_hal.ee);
                fake_hal.ee_writes = 0;
                fake_hal.ee_powered = 1;
                fake_hal.ee_cut_at = cut;        /* cut == steps: the power stays on */
                storage_save_begin(&fresh);
                for (int guard = 0; guard < 1000 && fake_hal.ee_powered && storage_save_step() == STORAGE_BUSY; guard++) {
                }
                fake_hal.ee_powered = 1;
                fake_hal.ee_cut_at = -1;
                struct params got;
                uint8_t flags;
                uint16_t seq;
                uint8_t slot = storage_load(&got, &flags, &seq);
                int is_old = slot != STORAGE_NO_SLOT && seq == old_seq && same(&got, &old);
                int is_new = slot != STORAGE_NO_SLOT && seq == (uint16_t)(old_seq + 1) && same(&got, &fresh);
                old_seen += is_old;
                new_seen += is_new;
                /* writes 0..steps-1: commit cleared, bytes, commit set.  Cut before
                 * the last: the old set; the last cut clean: old; torn: either;
                 * not cut: the new set. */
                int want_old = cut < steps - 1 || (cut == steps - 1 && !fake_hal.ee_tear);
                int want_new = cut == steps;
                if (!(is_old || is_new) || (want_old && !is_old) || (want_new && !is_new)) {
                    bad++;
                    printf("# both %d tear %d cut %ld: slot %u seq %u old %d new %d\n", both, fake_hal.ee_tear, cut, slot, seq, is_old, is_new);
                }
                /* and the next save after the interrupted one works */
                if (cut == steps / 2) {
                    struct params again;
                    random_values(&again);
                    CHECK_EQ_INT(save_all(&again), STORAGE_DONE, "save after an interrupted save");
                    struct params q;
                    storage_load(&q, &flags, &seq);
                    CHECK(same(&q, &again) && seq == (uint16_t)(old_seq + 1), "it is read back, seq continues");
                }
            }
            CHECK_EQ_INT(bad, 0, "%s EEPROM, %s: old or new set after a reset at each of %ld writes",
                         both ? "two-record" : "one-record", fake_hal.ee_tear ? "torn byte" : "clean cut", steps);
            CHECK(old_seen > 0 && new_seen > 0, "both outcomes occur (old %d, new %d)", old_seen, new_seen);
        }
    }
    fake_hal.ee_tear = 0;
}

static void test_corrupt(void)
{
    struct params a, b, got;
    random_values(&a);
    random_values(&b);
    uint8_t flags;
    uint16_t seq;
    /* every single bit flip in the newer record falls back to the older one */
    int ok = 0, total = 0;
    for (int bit = 0; bit < (int)STORAGE_RECORD_LEN * 8; bit++) {
        ee_blank();
        save_all(&a);
        save_all(&b);                       /* slot B, seq 2 */
        fake_hal.ee[STORAGE_BASE + STORAGE_STRIDE + bit / 8] ^= (uint8_t)(1u << (bit % 8));
        uint8_t slot = storage_load(&got, &flags, &seq);
        ok += slot == 0 && seq == 1 && same(&got, &a) && (flags & (BOOT_EE_CORRUPT | BOOT_EE_OTHER)) != 0;
        total++;
    }
    CHECK_EQ_INT(ok, total, "each of %d bit flips in the newest record: the older record is used, reported", total);

    /* both slots corrupt */
    ee_blank();
    save_all(&a);
    save_all(&b);
    fake_hal.ee[STORAGE_BASE + 9] ^= 1;
    fake_hal.ee[STORAGE_BASE + STORAGE_STRIDE + 9] ^= 1;
    CHECK_EQ_INT(storage_load(&got, &flags, &seq), STORAGE_NO_SLOT, "both slots corrupt: no record");
    CHECK_EQ_INT(flags, BOOT_EE_CORRUPT, "reported corrupt");
}

/* Rewrite slot A's field at offset off (1 byte) and fix the CRC. */
static void patch(int off, uint8_t v)
{
    uint8_t *r = fake_hal.ee + STORAGE_BASE;
    r[off] = v;
    uint16_t crc = frame_crc(0, r + 1, (uint8_t)(STORAGE_RECORD_LEN - 3));
    r[STORAGE_RECORD_LEN - 2] = (uint8_t)crc;
    r[STORAGE_RECORD_LEN - 1] = (uint8_t)(crc >> 8);
}

static void test_other_and_range(void)
{
    struct params a, got;
    random_values(&a);
    uint8_t flags;
    uint16_t seq;
    static const int offs[] = {1, 2, 3, 4};   /* format, count, hash */
    int ok = 0;
    for (int k = 0; k < 4; k++) {
        ee_blank();
        save_all(&a);
        patch(offs[k], (uint8_t)(fake_hal.ee[STORAGE_BASE + offs[k]] ^ 0x10));
        ok += storage_read_slot(0, 0, 0) == SLOT_OTHER && storage_load(&got, &flags, &seq) == STORAGE_NO_SLOT &&
              flags == BOOT_EE_OTHER;
    }
    CHECK_EQ_INT(ok, 4, "a record with another format, count or table hash is not loaded, reported as other");

    /* a value this firmware refuses, under a valid CRC */
    int found = 0, refused = 0;
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct param_desc d;
        params_desc(id, &d);
        long type_max = d.type == PT_I16 ? 32767 : d.type == PT_U8 ? 255 : 65535;
        if (d.max >= type_max)
            continue;
        found++;
        ee_blank();
        save_all(&a);
        uint16_t raw = (uint16_t)(d.max + 1);
        patch(7 + 2 * id, (uint8_t)raw);
        patch(8 + 2 * id, (uint8_t)(raw >> 8));
        refused += storage_load(&got, &flags, &seq) == STORAGE_NO_SLOT && flags == BOOT_EE_CORRUPT;
    }
    CHECK(refused == found, "out-of-range values refused on load (%d of %d)", refused, found);
}

static void test_seq_wrap(void)
{
    struct params a, b, got;
    random_values(&a);
    random_values(&b);
    ee_blank();
    save_all(&a);
    /* make slot A's seq 0xFFFF, then the next save must be seq 0 in B and win */
    patch(5, 0xFF);
    patch(6, 0xFF);
    save_all(&b);
    uint16_t seq;
    uint8_t slot = storage_load(&got, 0, &seq);
    CHECK(slot == 1 && seq == 0 && same(&got, &b), "seq wraps 0xFFFF -> 0 and the wrapped record is newest");
    save_all(&a);
    slot = storage_load(&got, 0, &seq);
    CHECK(slot == 0 && seq == 1 && same(&got, &a), "and the next save goes to A with seq 1");
}

static void test_verify_failure(void)
{
    struct params a;
    random_values(&a);
    ee_blank();
    fake_hal.ee_stuck = STORAGE_BASE + 8;   /* a worn cell in slot A */
    fake_hal.ee[fake_hal.ee_stuck] = 0x00;
    CHECK_EQ_INT(save_all(&a), STORAGE_FAILED, "a cell that does not take the write fails the read-back");
    fake_hal.ee_stuck = -1;
    CHECK_EQ_INT(save_all(&a), STORAGE_DONE, "the next save (other slot) succeeds");
}

/* The start-up's parameter boot: the newest valid record, else the defaults,
 * with what was found (the flags, slot and counter the BOOT frame reports). */
static void test_boot(void)
{
    struct params d, got, a, b;
    params_defaults(&d);
    ee_blank();
    memset(&got, 0x5A, sizeof got);
    struct storage_boot f = storage_boot(&got);
    CHECK(same(&got, &d) && f.flags == (BOOT_DEFAULTS | BOOT_EE_BLANK) && f.slot == STORAGE_NO_SLOT && f.seq == 0,
          "blank EEPROM: the defaults, reported blank, no slot, counter 0");

    random_values(&a);
    random_values(&b);
    save_all(&a);
    save_all(&b);                           /* slot B, seq 2 */
    f = storage_boot(&got);
    CHECK(same(&got, &b) && f.flags == 0 && f.slot == 1 && f.seq == 2, "two records: the newer, slot B, counter 2, no flags");

    fake_hal.ee[STORAGE_BASE + STORAGE_STRIDE + 9] ^= 1;
    f = storage_boot(&got);
    CHECK(same(&got, &a) && f.flags == BOOT_EE_CORRUPT && f.slot == 0 && f.seq == 1,
          "the newer corrupt: the older, slot A, reported corrupt, not the defaults");

    fake_hal.ee[STORAGE_BASE + 9] ^= 1;
    f = storage_boot(&got);
    CHECK(same(&got, &d) && f.flags == (BOOT_DEFAULTS | BOOT_EE_CORRUPT) && f.slot == STORAGE_NO_SLOT && f.seq == 0,
          "both corrupt: the defaults, reported corrupt and defaults");
}

int main(void)
{
    ee_setup();
    test_blank();
    test_layout();
    test_save_reboot_read();
    test_reset_every_byte();
    test_corrupt();
    test_other_and_range();
    test_seq_wrap();
    test_verify_failure();
    test_boot();
    return check_done();
}
