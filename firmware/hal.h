/*
 * hal.h - the seam between the plain-C logic (firmware/logic) and the chip:
 * byte I/O on the host link, EEPROM bytes, time.
 *
 * The drivers (firmware/drv) implement it on the ATmega128: byte I/O in
 * drv/uart.c, EEPROM in drv/eeprom_io.c, time in drv/tick.c.  On the host,
 * tests/firmware/unit/fake_hal.c implements it for every test program.  The
 * logic includes this header, never <avr/...>, and calls nothing of the
 * application (app.c): what the logic needs from above is handed to it.
 *
 * Everything here is for the main loop (never an interrupt) and returns
 * quickly: nothing waits for the host, a byte write only starts.
 */
#ifndef GYROCART_HAL_H
#define GYROCART_HAL_H

#include <stdint.h>

/* ---- byte I/O: the host link (USART0's interrupt-driven rings) ----------- */

/* Take one received byte into *byte: 1 if there was one, else 0. */
uint8_t hal_rx_byte(uint8_t *byte);
/* Free bytes in the transmit ring. */
uint8_t hal_tx_space(void);
/* Queue n bytes (n <= hal_tx_space()) and make sure the transmitter runs. */
void hal_tx_write(const uint8_t *bytes, uint8_t n);

/* ---- EEPROM, one byte at a time (4 KiB; a byte write takes ~8.5 ms) ------ */

/* 1 when no write is in progress: a read does not wait, a write can start. */
uint8_t hal_ee_ready(void);
/* The byte at addr (0xFF outside the EEPROM).  Waits for a write in progress
 * to end (at most one byte time): call it only when hal_ee_ready() or at
 * start-up. */
uint8_t hal_ee_read(uint16_t addr);
/* Start writing one byte (a byte that already holds value is not rewritten).
 * Call only when hal_ee_ready(): then it never waits, and the write runs on
 * while the caller goes on. */
void hal_ee_write(uint16_t addr, uint8_t value);

/* ---- time ----------------------------------------------------------------- */

/* Control ticks since start-up (CONTROL_HZ), read atomically. */
uint32_t hal_ticks(void);

#endif
