/*
 * fakes.h - the integration around the dispatcher for the fuzz targets:
 * UART rings, control state, EEPROM (with a write delay) as plain arrays,
 * reset for every input so each run is independent and repeatable.
 */
#ifndef GYROCART_FUZZ_FAKES_H
#define GYROCART_FUZZ_FAKES_H

#include <stddef.h>
#include <stdint.h>

extern uint8_t fake_ee[4096];
extern unsigned fake_tx_room;       /* free bytes the transmit ring reports */
extern int fake_ee_write_ticks;     /* ticks an EEPROM byte write keeps it busy */

/* Blank EEPROM, empty rings, state INIT. */
void fakes_reset(void);
/* Bytes for the dispatcher to receive. */
void fakes_rx(const uint8_t *p, size_t n);
/* Everything transmitted since the last call; returns its length. */
size_t fakes_tx_take(uint8_t *out, size_t cap);
/* One control tick: the EEPROM timer advances (the commit and poll are the caller's). */
void fakes_tick(void);

/* The dispatcher's operations on these fakes (proto_init). */
struct proto_ops;
extern const struct proto_ops fake_ops;

#endif
