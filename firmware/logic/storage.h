/*
 * storage.h - the parameters' EEPROM record: two slots (A/B) with a save
 * counter, a commit byte, a format version, the table's layout hash and a
 * CRC (layout in docs/protocol.md), so a reset in the middle of a save leaves
 * the old set or the new one, never a mix.
 *
 * The module reads and writes the EEPROM only through hal.h, one byte at a
 * time, so the save can run incrementally in the main
 * loop (one byte per storage_save_step(), ~8.5 ms per byte on the chip)
 * while the control interrupt keeps running, and so the host test can cut
 * the power after any byte.
 */
#ifndef GYROCART_STORAGE_H
#define GYROCART_STORAGE_H

#include <stdint.h>

#include "logic/params.h"

#define STORAGE_BASE        0x010u  /* slot A; avoid address 0 */
#define STORAGE_STRIDE      0x080u  /* slot B = base + stride */
#define STORAGE_FORMAT      1u
#define STORAGE_COMMIT      0x5Au
#define STORAGE_RECORD_LEN  (7u + 2u * PARAM_COUNT + 2u)

/* The EEPROM is reached through hal.h: hal_ee_write() starts one byte write
 * (a byte that does not change is skipped) and is called only after
 * hal_ee_ready() returned 1, so it never waits (the dispatcher checks before
 * each storage_save_step()).  hal_ee_read() is called at start-up
 * (storage_load), for PARAM_LOAD, and for the read-back after a save (again
 * only once hal_ee_ready()). */

/* What a slot holds. */
enum storage_slot_state {
    SLOT_VALID,
    SLOT_BLANK,     /* every byte of the record area is 0xFF */
    SLOT_OTHER,     /* a well-formed record of another table or format */
    SLOT_CORRUPT,   /* anything else (interrupted save, bit rot) */
};

/* Boot flags (docs/protocol.md, STATUS boot_flags). */
#define BOOT_DEFAULTS     0x01u
#define BOOT_EE_BLANK     0x02u
#define BOOT_EE_CORRUPT   0x04u
#define BOOT_EE_OTHER     0x08u

#define STORAGE_NO_SLOT   0xFFu

/* Examine one slot (0 = A, 1 = B); if valid and out != 0, copy its values
 * into *out and its counter into *seq. */
enum storage_slot_state storage_read_slot(uint8_t slot, struct params *out, uint16_t *seq);

/*
 * Load the newest valid record into *out.  Returns the slot used (0 or 1)
 * or STORAGE_NO_SLOT (then *out is untouched).  *flags gets the BOOT_EE_*
 * bits describing the slots (BOOT_DEFAULTS is left to the caller), *seq the
 * record's counter (0 if none).
 */
uint8_t storage_load(struct params *out, uint8_t *flags, uint16_t *seq);

/* What the parameter boot found (returned in registers: no frame for it). */
struct storage_boot {
    uint8_t flags;      /* BOOT_* */
    uint8_t slot;       /* the slot loaded, or STORAGE_NO_SLOT (the defaults) */
    uint16_t seq;       /* its record's counter (0 if none) */
};

/* The parameters at start-up: the newest valid record into *out, else the
 * defaults (then BOOT_DEFAULTS too).  app_init() calls it, and hands what it
 * found to proto_boot().  Inline: its one caller on the chip already has a
 * stack frame, so the locals storage_load() fills cost nothing more there. */
static inline struct storage_boot storage_boot(struct params *out)
{
    struct storage_boot b = {0, STORAGE_NO_SLOT, 0};
    b.slot = storage_load(out, &b.flags, &b.seq);
    if (b.slot == STORAGE_NO_SLOT) {
        params_defaults(out);
        b.flags |= BOOT_DEFAULTS;
    }
    return b;
}

/* Start saving *values (copied: later changes do not mix in). */
void storage_save_begin(const struct params *values);
/* 1 while a save is in progress. */
uint8_t storage_saving(void);

enum storage_step {
    STORAGE_BUSY,       /* more bytes to write: call again when the EEPROM is ready */
    STORAGE_DONE,       /* written and read back valid */
    STORAGE_FAILED,     /* read back invalid */
};
/* Write the next byte (call only when hal_ee_ready()); after the last byte,
 * read the record back.  slot/seq of the save: storage_save_slot/seq(). */
enum storage_step storage_save_step(void);
uint8_t storage_save_slot(void);
uint16_t storage_save_seq(void);

#endif
