/*
 * params.c - the parameter store generated from param_table.h (params.h).
 */
#include "logic/params.h"

#include <stddef.h>
#include <string.h>

#include "logic/frame.h"
#include "logic/progmem.h"

/* Compile-time checks of the table: a bad entry breaks the build. */
#define PARAM_TYPE_MIN_PT_U8   0L
#define PARAM_TYPE_MAX_PT_U8   255L
#define PARAM_TYPE_MIN_PT_U16  0L
#define PARAM_TYPE_MAX_PT_U16  65535L
#define PARAM_TYPE_MIN_PT_I16  (-32768L)
#define PARAM_TYPE_MAX_PT_I16  32767L
#define PARAM_CHECK_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS)                      \
    typedef char param_check_##ID[                                                \
        ((long)(MIN) <= (long)(DEF) && (long)(DEF) <= (long)(MAX) &&              \
         (long)(MIN) >= PARAM_TYPE_MIN_##TYPE && (long)(MAX) <= PARAM_TYPE_MAX_##TYPE && \
         sizeof(NAME) <= PARAM_NAME_MAX && sizeof(NAME) > 1 &&                   \
         (Q) >= 0 && (Q) < 16 &&                                                  \
         (PARAM_CLASS_##CLASS == PARAM_CLASS_LIVE || PARAM_CLASS_##CLASS == PARAM_CLASS_IDLE)) ? 1 : -1];
PARAM_TABLE(PARAM_CHECK_)
#undef PARAM_CHECK_
#define PARAM_UNIT_CHECK_(UNIT_ID, TEXT) \
    typedef char param_unit_check_##UNIT_ID[sizeof(TEXT) <= PARAM_UNIT_MAX ? 1 : -1];
PARAM_UNITS(PARAM_UNIT_CHECK_)
#undef PARAM_UNIT_CHECK_
/* Ids are one byte on the wire, and the EEPROM slot has room for 59. */
typedef char param_check_count[(PARAM_COUNT >= 1 && PARAM_COUNT <= 59) ? 1 : -1];

/* The description in flash, compact: what PARAM_DESC sends is 44 bytes of
 * struct param_desc per parameter, most of it padding and repeated units.
 * Flash holds per parameter one param_entry (the numbers: min, max and default
 * in the 16 bits the wire gives them, a U16's unsigned, an I16's or U8's
 * signed, as params_from_wire() reads them), its name in param_names and its
 * unit's text once in param_units (NUL-terminated strings back to back, in id
 * and unit order).  params_desc() assembles the struct param_desc from them. */
struct param_entry {
    uint16_t min, max, def;     /* raw, 16 bits (params_from_wire) */
    uint8_t meta;               /* PARAM_META(): type, class and Q in one byte */
    uint8_t offset;             /* of the field in struct params */
    uint8_t unit;               /* PARAM_UNIT_*: index into param_units */
};

/* param_entry.meta: bits 0-1 the type (PT_*), bit 2 the class (PARAM_CLASS_*),
 * bits 4-7 Q (gyrocart.hil.fwparams reads them so from the ELF). */
#define PARAM_META(TYPE, Q, CLS)  ((uint8_t)((TYPE) | (CLS) << 2 | (Q) << 4))
#define META_TYPE(m)              ((uint8_t)((m) & 3u))
#define META_CLASS(m)             ((uint8_t)((m) >> 2 & 1u))
#define META_Q(m)                 ((uint8_t)((m) >> 4))
/* params_in_range() reads min and max as one 4-byte block */
typedef char param_check_minmax[offsetof(struct param_entry, max) ==
                                offsetof(struct param_entry, min) + sizeof(uint16_t) ? 1 : -1];
typedef char param_check_meta[(PT_U8 <= 3 && PT_U16 <= 3 && PT_I16 <= 3 &&
                               PARAM_CLASS_IDLE <= 1) ? 1 : -1];

static FLASH_CONST struct param_entry param_entries[PARAM_COUNT] = {
#define PARAM_ENTRY_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS) \
    { (uint16_t)(MIN), (uint16_t)(MAX), (uint16_t)(DEF), PARAM_META(TYPE, Q, PARAM_CLASS_##CLASS), \
      (uint8_t)offsetof(struct params, ID), PARAM_UNIT_##UNIT },
    PARAM_TABLE(PARAM_ENTRY_)
#undef PARAM_ENTRY_
};

static FLASH_CONST char param_names[] =
#define PARAM_NAME_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS) NAME "\0"
    PARAM_TABLE(PARAM_NAME_);
#undef PARAM_NAME_

static FLASH_CONST char param_units[] =
#define PARAM_UNIT_TEXT_(UNIT_ID, TEXT) TEXT "\0"
    PARAM_UNITS(PARAM_UNIT_TEXT_);
#undef PARAM_UNIT_TEXT_

struct params params_live;
static struct params params_staged;
static volatile uint8_t staged_pending;

/* The compiler must not move the staged copy's stores or loads across the
 * flag (single core: a compiler barrier is all the ordering needed). */
#define BARRIER() __asm__ __volatile__("" ::: "memory")

/* Copy the n-th of the NUL-terminated strings packed at s (in flash) into
 * out[size], NUL-padded (the table's checks keep every string shorter). */
static void copy_nth_str(const char *s, uint8_t n, char *out, uint8_t size)
{
    while (n)
        if (!flash_read_u8(s++))
            n--;
    char c = 1;
    for (uint8_t i = 0; i < size; i++) {
        if (c)
            c = i + 1u < size ? (char)flash_read_u8(s + i) : 0;
        out[i] = c;
    }
}

void params_desc(uint8_t id, struct param_desc *out)
{
    struct param_entry e;
    flash_memcpy(&e, &param_entries[id], sizeof e);
    copy_nth_str(param_names, id, out->name, sizeof out->name);
    copy_nth_str(param_units, e.unit, out->unit, sizeof out->unit);
    out->min = params_from_wire(id, e.min);
    out->max = params_from_wire(id, e.max);
    out->def = params_from_wire(id, e.def);
    out->type = META_TYPE(e.meta);
    out->q = META_Q(e.meta);
    out->offset = e.offset;
    out->cls = META_CLASS(e.meta);
}

/* A field of the entry of id in flash. */
static uint16_t entry_u16(const uint16_t *field)
{
    uint16_t v;
    flash_memcpy(&v, field, sizeof v);
    return v;
}

static uint8_t desc_type(uint8_t id)
{
    return META_TYPE(flash_read_u8(&param_entries[id].meta));
}

static uint8_t desc_offset(uint8_t id)
{
    return flash_read_u8(&param_entries[id].offset);
}

/* The hash only depends on the table in flash: computed once, on first use. */
static uint16_t table_hash;
static uint8_t table_hash_known;

uint16_t params_table_hash(void)
{
    if (table_hash_known)
        return table_hash;
    uint8_t n = PARAM_COUNT;
    uint16_t h = frame_crc(0, &n, 1);
    for (uint8_t id = 0; id < PARAM_COUNT; id++) {
        struct param_desc d;
        params_desc(id, &d);
        h = frame_crc(h, (const uint8_t *)d.name, (uint8_t)(strlen(d.name) + 1u));
        h = frame_crc(h, &d.type, 1);
        h = frame_crc(h, &d.q, 1);
    }
    table_hash = h;
    table_hash_known = 1;
    return h;
}

int32_t params_get(const struct params *p, uint8_t id)
{
    const uint8_t *field = (const uint8_t *)p + desc_offset(id);
    if (desc_type(id) == PT_U8)
        return *field;
    uint16_t v;
    memcpy(&v, field, sizeof v);
    return params_from_wire(id, v);     /* the 16-bit types: i16 signed, u16 not */
}

void params_put(struct params *p, uint8_t id, int32_t v)
{
    uint8_t *field = (uint8_t *)p + desc_offset(id);
    if (desc_type(id) == PT_U8) {
        *field = (uint8_t)v;
        return;
    }
    uint16_t x = (uint16_t)v;           /* an i16's two's complement bits, as int16_t stores them */
    memcpy(field, &x, sizeof x);
}

int32_t params_from_wire(uint8_t id, uint16_t raw)
{
    if (desc_type(id) == PT_I16)
        return raw >= 0x8000u ? (int32_t)raw - 65536L : (int32_t)raw;
    return raw;  /* u8 values above 255 are then out of range */
}

uint8_t params_in_range(uint8_t id, int32_t v)
{
    struct { uint16_t min, max; } lim;  /* both at once, as they lie in the entry */
    flash_memcpy(&lim, (const uint8_t *)&param_entries[id] + offsetof(struct param_entry, min), sizeof lim);
    return v >= params_from_wire(id, lim.min) && v <= params_from_wire(id, lim.max);
}

uint8_t params_class(uint8_t id)
{
    return META_CLASS(flash_read_u8(&param_entries[id].meta));
}

void params_defaults(struct params *p)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        params_put(p, id, params_from_wire(id, entry_u16(&param_entries[id].def)));
}

uint8_t params_all_in_range(const struct params *p)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        if (!params_in_range(id, params_get(p, id)))
            return 0;
    return 1;
}

uint8_t params_pending(void)
{
    return staged_pending;
}

struct params *params_stage_begin(void)
{
    params_staged = params_live;
    return &params_staged;
}

void params_stage_submit(void)
{
    BARRIER();
    staged_pending = 1;
}

uint8_t params_staged_idle_change(void)
{
    for (uint8_t id = 0; id < PARAM_COUNT; id++)
        if (params_class(id) == PARAM_CLASS_IDLE &&
            (uint16_t)params_get(&params_staged, id) != (uint16_t)params_get(&params_live, id))
            return id;      /* 16 bits hold every value (one type per id) */
    return PARAM_COUNT;
}

const struct params *params_staged_values(void)
{
    return &params_staged;
}

void params_commit_pending(void)
{
    if (!staged_pending)
        return;
    BARRIER();
    params_live = params_staged;
    BARRIER();
    staged_pending = 0;
}
