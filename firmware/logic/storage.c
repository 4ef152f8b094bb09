/*
 * storage.c - the A/B EEPROM record (storage.h, docs/protocol.md).
 *
 * Save order: commit byte -> 0xFF, bytes 1..end (CRC last), commit -> 0x5A.
 * Until the final byte the target slot has no commit byte, so it is ignored
 * and the other slot (never touched by this save) still gives the old set.
 */
#include "logic/storage.h"

#include <util/crc16.h>

#include "hal.h"

static uint16_t slot_addr(uint8_t slot)
{
    return (uint16_t)(STORAGE_BASE + (slot ? STORAGE_STRIDE : 0u));
}

typedef char storage_check_fits[(STORAGE_RECORD_LEN <= STORAGE_STRIDE) ? 1 : -1];

/* Byte i (1 <= i < STORAGE_RECORD_LEN - 2) of the record for values/seq. */
static uint8_t record_byte(const struct params *values, uint16_t seq, uint16_t hash, uint8_t i)
{
    switch (i) {
    case 1: return STORAGE_FORMAT;
    case 2: return PARAM_COUNT;
    case 3: return (uint8_t)hash;
    case 4: return (uint8_t)(hash >> 8);
    case 5: return (uint8_t)seq;
    case 6: return (uint8_t)(seq >> 8);
    default: {
        uint8_t k = (uint8_t)(i - 7u);
        uint16_t raw = (uint16_t)params_get(values, (uint8_t)(k / 2u));
        return (k & 1u) ? (uint8_t)(raw >> 8) : (uint8_t)raw;
    }
    }
}

enum storage_slot_state storage_read_slot(uint8_t slot, struct params *out, uint16_t *seq)
{
    uint16_t a = slot_addr(slot);
    uint8_t blank = 1;
    for (uint8_t i = 0; i < STORAGE_RECORD_LEN; i++)
        if (hal_ee_read((uint16_t)(a + i)) != 0xFFu)
            blank = 0;
    if (blank)
        return SLOT_BLANK;
    if (hal_ee_read(a) != STORAGE_COMMIT)
        return SLOT_CORRUPT;

    uint16_t crc = 0;
    for (uint8_t i = 1; i < STORAGE_RECORD_LEN - 2u; i++)
        crc = _crc_xmodem_update(crc, hal_ee_read((uint16_t)(a + i)));
    uint16_t stored = (uint16_t)(hal_ee_read((uint16_t)(a + STORAGE_RECORD_LEN - 2u)) |
                                 ((uint16_t)hal_ee_read((uint16_t)(a + STORAGE_RECORD_LEN - 1u)) << 8));
    if (crc != stored)
        return SLOT_CORRUPT;   /* the CRC is checked before anything it covers is trusted */

    uint16_t hash = (uint16_t)(hal_ee_read((uint16_t)(a + 3u)) | ((uint16_t)hal_ee_read((uint16_t)(a + 4u)) << 8));
    if (hal_ee_read((uint16_t)(a + 1u)) != STORAGE_FORMAT || hal_ee_read((uint16_t)(a + 2u)) != PARAM_COUNT ||
        hash != params_table_hash())
        return SLOT_OTHER;

    struct params v;
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        uint16_t at = (uint16_t)(a + 7u + 2u * id);
        uint16_t raw = (uint16_t)(hal_ee_read(at) | ((uint16_t)hal_ee_read((uint16_t)(at + 1u)) << 8));
        int32_t x = params_from_wire(id, raw);
        if (!params_in_range(id, x))
            return SLOT_CORRUPT;  /* a valid CRC over a value this firmware refuses */
        params_put(&v, id, x);
    }
    if (out)
        *out = v;
    if (seq)
        *seq = (uint16_t)(hal_ee_read((uint16_t)(a + 5u)) | ((uint16_t)hal_ee_read((uint16_t)(a + 6u)) << 8));
    return SLOT_VALID;
}

static uint8_t state_flag(enum storage_slot_state s)
{
    switch (s) {
    case SLOT_BLANK: return BOOT_EE_BLANK;
    case SLOT_OTHER: return BOOT_EE_OTHER;
    case SLOT_CORRUPT: return BOOT_EE_CORRUPT;
    default: return 0;
    }
}

/* Newest valid slot (STORAGE_NO_SLOT if none), with its values and seq.
 * The slots are judged first without keeping their values, then the chosen
 * one is read again into *out: two decoded copies of struct params on the
 * stack would make this boot path the deepest of the firmware. */
static uint8_t newest(struct params *out, uint16_t *seq, uint8_t *flags)
{
    uint16_t s[2] = {0, 0};
    enum storage_slot_state st[2];
    for (uint8_t k = 0; k < 2u; k++)
        st[k] = storage_read_slot(k, 0, &s[k]);
    uint8_t f = 0;
    if (st[0] == SLOT_BLANK && st[1] == SLOT_BLANK)
        f = BOOT_EE_BLANK;
    else
        f = (uint8_t)((st[0] == SLOT_BLANK ? 0 : state_flag(st[0])) |
                      (st[1] == SLOT_BLANK ? 0 : state_flag(st[1])));
    if (flags)
        *flags = f;
    uint8_t pick;
    if (st[0] == SLOT_VALID && st[1] == SLOT_VALID)
        pick = (int16_t)(s[1] - s[0]) > 0 ? 1u : 0u;   /* modulo-65536 compare */
    else if (st[0] == SLOT_VALID)
        pick = 0;
    else if (st[1] == SLOT_VALID)
        pick = 1;
    else
        return STORAGE_NO_SLOT;
    if (out)
        (void)storage_read_slot(pick, out, 0);   /* valid a moment ago: the same bytes */
    if (seq)
        *seq = s[pick];
    return pick;
}

uint8_t storage_load(struct params *out, uint8_t *flags, uint16_t *seq)
{
    uint16_t s = 0;
    uint8_t slot = newest(out, &s, flags);
    if (seq)
        *seq = slot == STORAGE_NO_SLOT ? 0 : s;
    return slot;
}

/* The save in progress. */
static struct {
    struct params values;
    uint16_t seq, hash, crc;
    uint8_t slot;
    uint8_t next;       /* step: 0 = clear commit, 1..LEN-1 = byte i, LEN = commit, LEN+1 = verify */
    uint8_t active;
} save;

void storage_save_begin(const struct params *values)
{
    uint16_t seq = 0;
    uint8_t cur = newest(0, &seq, 0);
    save.values = *values;
    save.slot = cur == STORAGE_NO_SLOT ? 0u : (uint8_t)(cur ^ 1u);
    save.seq = cur == STORAGE_NO_SLOT ? 1u : (uint16_t)(seq + 1u);
    save.hash = params_table_hash();
    save.crc = 0;
    save.next = 0;
    save.active = 1;
}

uint8_t storage_saving(void)
{
    return save.active;
}

uint8_t storage_save_slot(void)
{
    return save.slot;
}

uint16_t storage_save_seq(void)
{
    return save.seq;
}

enum storage_step storage_save_step(void)
{
    if (!save.active)
        return STORAGE_DONE;
    uint16_t a = slot_addr(save.slot);
    uint8_t i = save.next;
    if (i == 0) {
        hal_ee_write(a, 0xFFu);
    } else if (i < STORAGE_RECORD_LEN - 2u) {
        uint8_t b = record_byte(&save.values, save.seq, save.hash, i);
        save.crc = _crc_xmodem_update(save.crc, b);
        hal_ee_write((uint16_t)(a + i), b);
    } else if (i == STORAGE_RECORD_LEN - 2u) {
        hal_ee_write((uint16_t)(a + i), (uint8_t)save.crc);
    } else if (i == STORAGE_RECORD_LEN - 1u) {
        hal_ee_write((uint16_t)(a + i), (uint8_t)(save.crc >> 8));
    } else if (i == STORAGE_RECORD_LEN) {
        hal_ee_write(a, STORAGE_COMMIT);
    }
    if (i <= STORAGE_RECORD_LEN) {
        save.next++;
        return STORAGE_BUSY;
    }
    /* A step of its own, once the commit byte's write has finished (the
     * caller waits for hal_ee_ready()): read the whole record back. */
    save.active = 0;
    struct params back;
    uint16_t seq = 0;
    if (storage_read_slot(save.slot, &back, &seq) != SLOT_VALID || seq != save.seq)
        return STORAGE_FAILED;
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        if (params_get(&back, id) != params_get(&save.values, id))
            return STORAGE_FAILED;
    return STORAGE_DONE;
}
