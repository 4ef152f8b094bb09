#include <avr/io.h>
#include <avr/wdt.h>
#include <stddef.h>
#include <string.h>
#include <util/atomic.h>
#include <util/crc16.h>

#include "logic/saturate.h"
#include "reset.h"

#define KEEP_MAGIC 0x4B47u   /* "GK" */

struct keep {
    uint16_t magic;
    uint16_t resets;
    uint8_t valid;
    uint8_t data[RESET_KEEP_SIZE];
    uint16_t crc;            /* CRC-CCITT over everything above */
};

/* Not cleared by the C start-up code; the linker puts .noinit after .bss. */
static struct keep reset_keep __attribute__((section(".noinit")));

static uint8_t reset_mcucsr;
static bool keep_loaded_valid;
/* CRC state after magic, resets and valid = 1: those do not change between
 * reset_init() and the next reset, so a store only runs the CRC over data. */
static uint16_t keep_head_crc;

static uint16_t keep_crc(const struct keep *k)
{
    const uint8_t *p = (const uint8_t *)k;
    uint16_t crc = 0xFFFFu;
    for (uint8_t i = 0; i < offsetof(struct keep, crc); i++)
        crc = _crc_ccitt_update(crc, p[i]);
    return crc;
}

static bool keep_intact(void)
{
    return reset_keep.magic == KEEP_MAGIC && keep_crc(&reset_keep) == reset_keep.crc;
}

void reset_init(void)
{
    reset_mcucsr = MCUCSR;
    MCUCSR = 0;
    wdt_enable(WDTO_60MS);

    if ((reset_mcucsr & RESET_PORF) || !keep_intact()) {
        memset(&reset_keep, 0, sizeof reset_keep);
        reset_keep.magic = KEEP_MAGIC;
        keep_loaded_valid = false;
    } else {
        keep_loaded_valid = reset_keep.valid != 0;
        SAT_INC16(reset_keep.resets);
    }
    reset_keep.crc = keep_crc(&reset_keep);

    const uint8_t *p = (const uint8_t *)&reset_keep;
    uint16_t crc = 0xFFFFu;
    for (uint8_t i = 0; i < offsetof(struct keep, valid); i++)
        crc = _crc_ccitt_update(crc, p[i]);
    keep_head_crc = _crc_ccitt_update(crc, 1u);
}

uint8_t reset_cause(void)
{
    return reset_mcucsr;
}

uint16_t reset_count(void)
{
    return reset_keep.resets;
}

bool reset_keep_load(uint8_t out[RESET_KEEP_SIZE])
{
    if (!keep_loaded_valid)
        return false;
    memcpy(out, (const void *)reset_keep.data, RESET_KEEP_SIZE);
    return true;
}

/* -O2 here: at -Os avr-gcc calls an outlined copy of _crc_ccitt_update per
 * byte (about 39 cycles a byte instead of about 25). */
__attribute__((optimize("O2")))
void reset_keep_store(const uint8_t rec[RESET_KEEP_SIZE])
{
    /* A reset between the copy and the CRC leaves a bad CRC: the record is
     * then dropped, never half-applied.  No interrupt lock: the record is
     * written from one context only (the control tick) and read only at
     * start-up, and the CRC (~330 cycles) must not hold up encoder edges.
     * The copy and the CRC run in one pass, from the header's CRC state. */
    uint16_t crc = keep_head_crc;
    reset_keep.valid = 1;
    for (uint8_t i = 0; i < RESET_KEEP_SIZE; i++) {
        uint8_t b = rec[i];
        reset_keep.data[i] = b;
        crc = _crc_ccitt_update(crc, b);
    }
    reset_keep.crc = crc;
}

void reset_keep_clear(void)
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        reset_keep.valid = 0;
        reset_keep.crc = keep_crc(&reset_keep);
    }
}

void reset_wdt_kick(void)
{
    wdt_reset();
}
