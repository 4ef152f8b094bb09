/*
 * reset.h - why the MCU (re)started, the watchdog, and a small record in
 * .noinit RAM that survives watchdog, brown-out and external resets.
 *
 * reset_init() must be the first thing main() does: it reads MCUCSR (PORF,
 * EXTRF, BORF, WDRF, JTRF), clears it, then enables the watchdog.  The
 * clearing comes first because simavr forces WDE on while WDRF is set, and
 * on the chip it is harmless.
 *
 * The kept record: RESET_KEEP_SIZE opaque bytes the application stores with
 * reset_keep_store() (e.g. "was balancing" and what it needs to resume) and
 * gets back once after a reset with reset_keep_load().  It is protected by a
 * magic and a CRC, and discarded after a power-on reset (RAM is random then).
 */
#ifndef GYROCART_RESET_H
#define GYROCART_RESET_H

#include <stdbool.h>
#include <stdint.h>

#define RESET_PORF  0x01u
#define RESET_EXTRF 0x02u
#define RESET_BORF  0x04u
#define RESET_WDRF  0x08u
#define RESET_JTRF  0x10u

#define RESET_KEEP_SIZE 13u   /* >= sizeof(struct recovery_record), checked in app.c */

/* Read and clear the reset cause, decide whether the kept record is valid,
 * enable the watchdog (about 60 ms). */
void reset_init(void);

/* MCUCSR as read by reset_init(). */
uint8_t reset_cause(void);

/* Number of resets since the last power-on (kept in .noinit, 0 after power-on). */
uint16_t reset_count(void);

/* Copy the record kept from before the reset into out; false if none was
 * valid (power-on, never stored, or corrupted). */
bool reset_keep_load(uint8_t out[RESET_KEEP_SIZE]);

/* Store a record to survive the next non-power-on reset.  About 355 cycles
 * (copy and CRC of RESET_KEEP_SIZE bytes), callable from the tick. */
void reset_keep_store(const uint8_t rec[RESET_KEEP_SIZE]);

/* Forget the record. */
void reset_keep_clear(void);

/* Kick the watchdog (main loop, only when the tick is alive). */
void reset_wdt_kick(void);

#endif
