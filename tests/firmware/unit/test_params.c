/*
 * test_params.c - the parameter store generated from param_table.h: the
 * metadata in its table, field access by id, range checks at the edges of
 * every parameter, the layout hash, and staging/commit.  Generic over the
 * table: nothing here names an entry.
 */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "logic/params.h"
#include "logic/frame.h"

struct entry {
    const char *name;
    int unit;                   /* index into unit_text */
    long min, max, def;
    int type, q, cls;
};

static const char *const unit_text[] = {
#define U_(UNIT_ID, TEXT) TEXT,
    PARAM_UNITS(U_)
#undef U_
};
#define N_UNITS ((int)(sizeof unit_text / sizeof unit_text[0]))

static const struct entry table[] = {
#define E_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS) \
    {NAME, PARAM_UNIT_##UNIT, MIN, MAX, DEF, TYPE, Q, PARAM_CLASS_##CLASS},
    PARAM_TABLE(E_)
#undef E_
};
#define N ((int)(sizeof table / sizeof table[0]))

static long type_min(int t) { return t == PT_I16 ? -32768L : 0L; }
static long type_max(int t) { return t == PT_U8 ? 255L : t == PT_U16 ? 65535L : 32767L; }

static void test_metadata(void)
{
    CHECK_EQ_INT(PARAM_COUNT, N, "PARAM_COUNT is the table's length");
    int good = 0, unique = 1;
    for (int id = 0; id < N; id++) {
        struct param_desc d;
        params_desc((uint8_t)id, &d);
        const struct entry *e = &table[id];
        good += strcmp(d.name, e->name) == 0 && strcmp(d.unit, unit_text[e->unit]) == 0 && d.min == e->min &&
                d.max == e->max && d.def == e->def && d.type == e->type && d.q == e->q &&
                d.cls == e->cls && params_class((uint8_t)id) == e->cls &&
                d.name[0] != 0 && d.min <= d.def && d.def <= d.max;
        for (int j = 0; j < id; j++)
            unique &= strcmp(table[j].name, e->name) != 0;
    }
    CHECK_EQ_INT(good, N, "every description matches its table entry and is consistent");
    CHECK(unique, "names are unique");
    /* each unit text once: the table shares it, flash holds it once */
    int units_unique = N_UNITS == PARAM_UNITS_N;
    for (int u = 0; u < N_UNITS; u++)
        for (int j = 0; j < u; j++)
            units_unique &= strcmp(unit_text[j], unit_text[u]) != 0;
    CHECK(units_unique, "unit texts are unique");
}

/* Each field of struct params is reached by its id (offset and type right). */
static void test_fields(void)
{
    struct params p;
    memset(&p, 0, sizeof p);
    int ok = 0;
#define F_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS)                                  \
    p.ID = (PARAM_CTYPE_##TYPE)(MAX);                                               \
    ok += params_get(&p, PARAM_##ID) == (MAX);                                      \
    params_put(&p, PARAM_##ID, (MIN));                                              \
    ok += p.ID == (PARAM_CTYPE_##TYPE)(MIN) && params_get(&p, PARAM_##ID) == (MIN);
    PARAM_TABLE(F_)
#undef F_
    CHECK_EQ_INT(ok, 2 * N, "get/put by id reach the named field at min and max");

    /* writing one parameter leaves all others alone */
    int isolated = 0;
    for (int id = 0; id < N; id++) {
        struct params a, b;
        params_defaults(&a);
        b = a;
        params_put(&b, (uint8_t)id, params_get(&a, (uint8_t)id) == table[id].max ? table[id].min : table[id].max);
        int others = 1;
        for (int j = 0; j < N; j++)
            if (j != id)
                others &= params_get(&a, (uint8_t)j) == params_get(&b, (uint8_t)j);
        isolated += others && (params_get(&b, (uint8_t)id) != params_get(&a, (uint8_t)id) || table[id].min == table[id].max);
    }
    CHECK_EQ_INT(isolated, N, "a put changes only its own parameter");
}

static void test_ranges(void)
{
    int ok = 0;
    for (int id = 0; id < N; id++) {
        const struct entry *e = &table[id];
        int r = params_in_range((uint8_t)id, e->min) && params_in_range((uint8_t)id, e->max) &&
                params_in_range((uint8_t)id, e->def);
        if (e->min > type_min(e->type))
            r &= !params_in_range((uint8_t)id, e->min - 1);
        if (e->max < type_max(e->type))
            r &= !params_in_range((uint8_t)id, e->max + 1);
        /* wire values: every 16-bit pattern maps into the type, range decides */
        long lo = 1000000, hi = -1000000;
        for (long raw = 0; raw <= 0xFFFF; raw++) {
            int32_t v = params_from_wire((uint8_t)id, (uint16_t)raw);
            if (params_in_range((uint8_t)id, v)) {
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
            }
            if (e->type == PT_I16)
                r &= v == (raw >= 0x8000 ? raw - 65536 : raw);
            else
                r &= v == raw;
        }
        r &= lo == e->min && hi == e->max;
        if (!r)
            printf("# parameter %d (%s) range checks fail\n", id, e->name);
        ok += r;
    }
    CHECK_EQ_INT(ok, N, "ranges enforced at both edges of every parameter, over every wire value");

    struct params p;
    params_defaults(&p);
    CHECK(params_all_in_range(&p), "the defaults are in range");
    int caught = 0, tested = 0;
    for (int id = 0; id < N; id++) {
        const struct entry *e = &table[id];
        if (e->max < type_max(e->type)) {
            struct params q = p;
            params_put(&q, (uint8_t)id, e->max + 1);
            caught += !params_all_in_range(&q);
            tested++;
        }
    }
    CHECK_EQ_INT(caught, tested, "params_all_in_range finds one bad value (%d cases)", tested);
}

static void test_defaults(void)
{
    struct params p;
    memset(&p, 0xA5, sizeof p);
    params_defaults(&p);
    int ok = 0;
    for (int id = 0; id < N; id++)
        ok += params_get(&p, (uint8_t)id) == table[id].def;
    CHECK_EQ_INT(ok, N, "params_defaults sets every default");
}

/* The hash recomputed from the documented definition: count, then each name with its NUL, type, q. */
static void test_hash(void)
{
    uint8_t n = (uint8_t)N;
    uint16_t h = frame_crc(0, &n, 1);
    for (int id = 0; id < N; id++) {
        uint8_t tq[2] = {(uint8_t)table[id].type, (uint8_t)table[id].q};
        h = frame_crc(h, (const uint8_t *)table[id].name, (uint8_t)(strlen(table[id].name) + 1));
        h = frame_crc(h, tq, 2);
    }
    CHECK_EQ_INT(params_table_hash(), h, "table hash as documented");
    CHECK(params_table_hash() == params_table_hash(), "table hash is stable");
}

static void test_stage_commit(void)
{
    params_defaults(&params_live);
    struct params before = params_live;
    CHECK(!params_pending(), "nothing pending at first");
    params_commit_pending();
    CHECK(memcmp(&before, &params_live, sizeof before) == 0, "commit with nothing pending changes nothing");

    struct params *s = params_stage_begin();
    CHECK(memcmp(s, &params_live, sizeof *s) == 0, "staged copy starts from the live values");
    uint8_t last = (uint8_t)(N - 1);
    int32_t v = params_get(&params_live, 0) == table[0].max ? table[0].min : table[0].max;
    int32_t w = params_get(&params_live, last) == table[last].max ? table[last].min : table[last].max;
    params_put(s, 0, v);
    params_put(s, last, w);
    CHECK(memcmp(&before, &params_live, sizeof before) == 0, "staging does not touch the live values");
    params_stage_submit();
    CHECK(params_pending(), "pending after submit");
    CHECK(memcmp(&before, &params_live, sizeof before) == 0, "still old values before the tick");
    params_commit_pending();
    CHECK(!params_pending(), "commit clears pending");
    CHECK(params_get(&params_live, 0) == v && params_get(&params_live, last) == w, "both values in force together");
}

int main(void)
{
    test_metadata();
    test_fields();
    test_ranges();
    test_defaults();
    test_hash();
    test_stage_commit();
    return check_done();
}
