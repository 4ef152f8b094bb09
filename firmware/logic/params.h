/*
 * params.h - the parameter store, generated from the X-macro table in
 * param_table.h: the live values the control code reads, their metadata in
 * flash, range validation, and the staged set that the control interrupt
 * commits atomically at a tick boundary.
 *
 * Concurrency (single core, main loop + control interrupt):
 *  - Only params_commit_pending() writes params_live (and storage_boot()
 *    before interrupts are enabled); the control code only reads it.
 *  - The control interrupt reads params_live freely and calls
 *    params_commit_pending() first thing in each tick.  That call never
 *    waits: it copies the staged set into params_live if one is pending.
 *  - The main loop (dispatcher) fills the staged set with
 *    params_stage_begin() ... params_stage_submit(), and reads params_live
 *    only while no set is pending (params_pending() == 0): then the
 *    interrupt does not write it, so 16-bit reads cannot tear.
 */
#ifndef GYROCART_PARAMS_H
#define GYROCART_PARAMS_H

#include <stdint.h>

#include "logic/param_table.h"

/* Raw storage types; the numbers are the wire codes (docs/protocol.md). */
#define PT_U8   1
#define PT_U16  2
#define PT_I16  3

/* Classes (param_table.h, CLASS); the numbers are the wire codes (PARAM_DESC). */
#define PARAM_CLASS_LIVE  0u  /* may change while BALANCING */
#define PARAM_CLASS_IDLE  1u  /* a change while BALANCING is refused (E_LOCKED) */

#define PARAM_CTYPE_PT_U8   uint8_t
#define PARAM_CTYPE_PT_U16  uint16_t
#define PARAM_CTYPE_PT_I16  int16_t

#define PARAM_NAME_MAX  16  /* bytes including the NUL */
#define PARAM_UNIT_MAX  12

/* PARAM_<ID>: the wire id (position in the table). */
enum param_id {
#define PARAM_ENUM_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS) PARAM_##ID,
    PARAM_TABLE(PARAM_ENUM_)
#undef PARAM_ENUM_
    PARAM_COUNT
};

/* One field per parameter, named like its ID: params_live.K_ALPHA. */
struct params {
#define PARAM_FIELD_(ID, NAME, TYPE, UNIT, MIN, MAX, DEF, Q, CLASS) PARAM_CTYPE_##TYPE ID;
    PARAM_TABLE(PARAM_FIELD_)
#undef PARAM_FIELD_
};

/* The values in force. */
extern struct params params_live;

/* PARAM_UNIT_<UNIT_ID>: a unit's index in PARAM_UNITS (param_table.h). */
enum param_unit {
#define PARAM_UNIT_ENUM_(UNIT_ID, TEXT) PARAM_UNIT_##UNIT_ID,
    PARAM_UNITS(PARAM_UNIT_ENUM_)
#undef PARAM_UNIT_ENUM_
    PARAM_UNITS_N
};

/* A parameter's metadata, as params_desc() assembles it from the compact
 * tables in flash (params.c). */
struct param_desc {
    char name[PARAM_NAME_MAX];
    char unit[PARAM_UNIT_MAX];
    int32_t min, max, def;      /* raw */
    uint8_t type;               /* PT_* */
    uint8_t q;                  /* value = raw / 2^q */
    uint8_t offset;             /* of the field in struct params */
    uint8_t cls;                /* PARAM_CLASS_* */
};

/* The metadata of parameter id (< PARAM_COUNT), out of flash; name and unit
 * NUL-padded to their arrays' ends. */
void params_desc(uint8_t id, struct param_desc *out);

/* Hash of the table's layout (names, types, Q, count): versions the EEPROM record. */
uint16_t params_table_hash(void);

/* Raw value of parameter id in p, widened to int32 (signed for i16). */
int32_t params_get(const struct params *p, uint8_t id);
/* Store v (must already be valid) into p. */
void params_put(struct params *p, uint8_t id, int32_t v);

/* Interpret a 16-bit wire value in the parameter's type (i16: signed). */
int32_t params_from_wire(uint8_t id, uint16_t raw);
/* 1 if v is within the parameter's [min, max]. */
uint8_t params_in_range(uint8_t id, int32_t v);
/* The parameter's class: PARAM_CLASS_LIVE or PARAM_CLASS_IDLE. */
uint8_t params_class(uint8_t id);

void params_defaults(struct params *p);
/* 1 if every value of p is within its range. */
uint8_t params_all_in_range(const struct params *p);

/* ---- staging (main loop) and commit (control interrupt) ---------------- */

/* 1 while a staged set waits for the control interrupt. */
uint8_t params_pending(void);
/* Start a set: returns the staged copy, initialised from params_live.
 * Only when params_pending() == 0. */
struct params *params_stage_begin(void);
/* Hand the staged set to the control interrupt. */
void params_stage_submit(void);
/* The first (lowest) id of class PARAM_CLASS_IDLE whose staged value differs
 * from the one in force, or PARAM_COUNT if the staged set changes none. */
uint8_t params_staged_idle_change(void);
/* The staged set, read-only, while params_pending(): lets the main loop
 * derive what depends on it before the interrupt commits it. */
const struct params *params_staged_values(void);
/* Control interrupt, at the start of a tick: apply a pending set (never waits). */
void params_commit_pending(void);

#endif
