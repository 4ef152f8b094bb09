/*
 * fake_hal.h - hal.h on the host, for every test program that links the
 * logic (the unit tests, the fuzz targets, the stand-in pty device): the
 * EEPROM as an array (with a write time, a power cut after any write, a
 * stuck cell), the host link as a receive queue and a transmit capture (with
 * the free space the ring reports), and time as a tick counter.
 *
 * The state is plain data: a test sets and reads the fields directly.  A
 * call that breaks hal.h's contract (a write while busy, outside the EEPROM
 * or the allowed window, a read outside the EEPROM, more bytes queued than
 * the free space) goes to fake_hal_breach (by default: a message and abort).
 */
#ifndef GYROCART_FAKE_HAL_H
#define GYROCART_FAKE_HAL_H

#include <stddef.h>
#include <stdint.h>

#include "hal.h"

#define FAKE_EE_SIZE 4096
#define FAKE_RX_MAX  (1u << 17)
#define FAKE_TX_MAX  (1u << 20)

struct fake_hal {
    /* EEPROM */
    uint8_t ee[FAKE_EE_SIZE];
    long ee_writes;             /* writes that reached the cells (while powered) */
    int ee_write_ticks;         /* ticks a byte write keeps the EEPROM busy (0: always ready) */
    int ee_busy;                /* ticks until it is ready again */
    long ee_cut_at;             /* the write (ee_writes count) that the power cut hits; -1: none */
    int ee_tear;                /* the cut write leaves a random byte (0: the old one) */
    int ee_powered;             /* 0 after the cut: later writes are lost */
    long ee_stuck;              /* a cell that ignores writes; -1: none */
    uint16_t ee_write_lo, ee_write_hi;  /* writes allowed in [lo, hi) */
    uint8_t (*ee_torn_byte)(void);  /* the torn cell's value (0: fake_hal's own xorshift) */
    uint32_t ee_rng;
    /* host link: bytes to receive rx[rx_tail..rx_head), bytes sent tx[0..tx_n) */
    uint8_t rx[FAKE_RX_MAX];
    size_t rx_head, rx_tail;
    size_t rx_cap;              /* what the receive ring holds (fake_hal_rx refuses more) */
    uint8_t tx[FAKE_TX_MAX];
    size_t tx_n;
    unsigned tx_room;           /* free space reported by hal_tx_space() (at most 255) ... */
    size_t tx_cap;              /* ... and, if not 0, at most tx_cap - tx_n (a ring of tx_cap) */
    /* time */
    uint32_t ticks;
};

extern struct fake_hal fake_hal;

/* Called on a breach of hal.h's contract; the default prints and aborts. */
extern void (*fake_hal_breach)(const char *what, unsigned long value);

/* Blank EEPROM (all 0xFF), powered, ready, no cut, writes allowed anywhere;
 * empty link, 128 bytes of transmit room, unbounded capture; tick 0. */
void fake_hal_reset(void);
/* One control tick: the time advances, a byte write in progress too. */
void fake_hal_tick(void);
/* Bytes for the logic to receive; returns how many the ring took (rx_cap). */
size_t fake_hal_rx(const uint8_t *p, size_t n);
/* Take up to max bytes of what was transmitted (oldest first) into out. */
size_t fake_hal_tx_take(uint8_t *out, size_t max);

#endif
