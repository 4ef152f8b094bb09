/*
 * eeprom_io.h - byte access to the 4 KiB EEPROM that never stalls the
 * control interrupt: hal_ee_ready(), hal_ee_read(), hal_ee_write() of hal.h.
 *
 * A byte write takes about 8.5 ms, during which the EEPROM can neither be
 * read nor written.  Call these from the main loop only (never from an
 * interrupt): hal_ee_write() starts one write and returns at once (a byte
 * that already holds the value is not rewritten: saves wear and time), so a
 * record is saved one byte per call once hal_ee_ready() (the storage logic
 * keeps its place and calls again).  A write while one is still running, or
 * outside the EEPROM, is dropped.
 */
#ifndef GYROCART_EEPROM_IO_H
#define GYROCART_EEPROM_IO_H

#define EE_SIZE 4096u

#endif
