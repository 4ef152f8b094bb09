/* fake_hal.c - see fake_hal.h. */
#include "fake_hal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct fake_hal fake_hal;

static void breach_abort(const char *what, unsigned long value)
{
    fprintf(stderr, "fake_hal: %s (%lu)\n", what, value);
    abort();
}

void (*fake_hal_breach)(const char *what, unsigned long value) = breach_abort;

void fake_hal_reset(void)
{
    memset(fake_hal.ee, 0xFF, sizeof fake_hal.ee);
    fake_hal.ee_writes = 0;
    fake_hal.ee_write_ticks = 0;
    fake_hal.ee_busy = 0;
    fake_hal.ee_cut_at = -1;
    fake_hal.ee_tear = 0;
    fake_hal.ee_powered = 1;
    fake_hal.ee_stuck = -1;
    fake_hal.ee_write_lo = 0;
    fake_hal.ee_write_hi = FAKE_EE_SIZE;
    fake_hal.ee_torn_byte = 0;
    fake_hal.ee_rng = 99u;
    fake_hal.rx_head = fake_hal.rx_tail = 0;
    fake_hal.rx_cap = FAKE_RX_MAX;
    fake_hal.tx_n = 0;
    fake_hal.tx_room = 128;
    fake_hal.tx_cap = 0;
    fake_hal.ticks = 0;
}

void fake_hal_tick(void)
{
    fake_hal.ticks++;
    if (fake_hal.ee_busy)
        fake_hal.ee_busy--;
}

size_t fake_hal_rx(const uint8_t *p, size_t n)
{
    if (fake_hal.rx_tail == fake_hal.rx_head)
        fake_hal.rx_head = fake_hal.rx_tail = 0;
    else if (fake_hal.rx_head + n > FAKE_RX_MAX) {
        size_t left = fake_hal.rx_head - fake_hal.rx_tail;
        memmove(fake_hal.rx, fake_hal.rx + fake_hal.rx_tail, left);
        fake_hal.rx_tail = 0;
        fake_hal.rx_head = left;
    }
    size_t held = fake_hal.rx_head - fake_hal.rx_tail;
    size_t room = fake_hal.rx_cap > held ? fake_hal.rx_cap - held : 0;
    if (room > FAKE_RX_MAX - fake_hal.rx_head)
        room = FAKE_RX_MAX - fake_hal.rx_head;
    if (n > room)
        n = room;
    memcpy(fake_hal.rx + fake_hal.rx_head, p, n);
    fake_hal.rx_head += n;
    return n;
}

size_t fake_hal_tx_take(uint8_t *out, size_t max)
{
    size_t n = fake_hal.tx_n < max ? fake_hal.tx_n : max;
    memcpy(out, fake_hal.tx, n);
    memmove(fake_hal.tx, fake_hal.tx + n, fake_hal.tx_n - n);
    fake_hal.tx_n -= n;
    return n;
}

/* ---- hal.h ------------------------------------------------------------------ */

uint8_t hal_rx_byte(uint8_t *byte)
{
    if (fake_hal.rx_tail == fake_hal.rx_head)
        return 0;
    *byte = fake_hal.rx[fake_hal.rx_tail++];
    return 1;
}

uint8_t hal_tx_space(void)
{
    unsigned room = fake_hal.tx_room > 255u ? 255u : fake_hal.tx_room;
    if (fake_hal.tx_cap) {
        size_t free_ = fake_hal.tx_cap > fake_hal.tx_n ? fake_hal.tx_cap - fake_hal.tx_n : 0;
        if (free_ < room)
            room = (unsigned)free_;
    }
    return (uint8_t)room;
}

void hal_tx_write(const uint8_t *bytes, uint8_t n)
{
    if (n > hal_tx_space()) {
        fake_hal_breach("hal_tx_write of more bytes than hal_tx_space()", n);
        return;
    }
    if (fake_hal.tx_n + n <= sizeof fake_hal.tx) {   /* a full capture drops the bytes */
        memcpy(fake_hal.tx + fake_hal.tx_n, bytes, n);
        fake_hal.tx_n += n;
    }
}

uint8_t hal_ee_ready(void)
{
    return fake_hal.ee_busy == 0;
}

uint8_t hal_ee_read(uint16_t addr)
{
    if (addr >= FAKE_EE_SIZE) {
        fake_hal_breach("hal_ee_read outside the EEPROM", addr);
        return 0xFF;
    }
    return fake_hal.ee[addr];
}

static uint8_t torn_byte(void)
{
    uint32_t r = fake_hal.ee_rng;
    r ^= r << 13;
    r ^= r >> 17;
    r ^= r << 5;
    fake_hal.ee_rng = r;
    return (uint8_t)r;
}

void hal_ee_write(uint16_t addr, uint8_t value)
{
    if (addr >= FAKE_EE_SIZE || addr < fake_hal.ee_write_lo || addr >= fake_hal.ee_write_hi) {
        fake_hal_breach("hal_ee_write outside the allowed cells", addr);
        return;
    }
    if (fake_hal.ee_busy) {
        fake_hal_breach("hal_ee_write while a write is in progress", addr);
        return;
    }
    if (!fake_hal.ee_powered)
        return;
    if (fake_hal.ee_writes == fake_hal.ee_cut_at) {
        if (fake_hal.ee_tear)
            fake_hal.ee[addr] = fake_hal.ee_torn_byte ? fake_hal.ee_torn_byte() : torn_byte();
        fake_hal.ee_powered = 0;
        fake_hal.ee_writes++;
        return;
    }
    fake_hal.ee_writes++;
    if ((long)addr != fake_hal.ee_stuck)
        fake_hal.ee[addr] = value;
    fake_hal.ee_busy = fake_hal.ee_write_ticks;
}

uint32_t hal_ticks(void)
{
    return fake_hal.ticks;
}
