/*
 * eeprom_io.h - byte access to the 4 KiB EEPROM that never stalls the
 * control interrupt.
 *
 * A byte write takes about 8.5 ms, during which the EEPROM can neither be
 * read nor written.  Call these from the main loop only (never from an
 * interrupt): ee_write_byte() starts one write and returns at once, or
 * returns false if the previous write is still running, so a record is saved
 * one byte per call (the storage logic keeps its place and calls again).
 * Unchanged bytes are not rewritten (saves wear and time).
 */
#ifndef GYROCART_EEPROM_IO_H
#define GYROCART_EEPROM_IO_H

#include <stdbool.h>
#include <stdint.h>

#define EE_SIZE 4096u

/* True when no write is in progress. */
bool ee_ready(void);

/* Read one byte.  Returns false (and leaves *out alone) while a write is in
 * progress or if addr is out of range. */
bool ee_read_byte(uint16_t addr, uint8_t *out);

/* Start writing one byte.  Returns true when the byte is written or being
 * written (or already had that value), false when busy (try again later) or
 * addr is out of range. */
bool ee_write_byte(uint16_t addr, uint8_t value);

#endif
