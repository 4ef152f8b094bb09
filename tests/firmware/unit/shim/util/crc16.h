/*
 * Host stand-in for avr-libc's <util/crc16.h>, for the host builds of the
 * pure firmware modules.  On the AVR the real header (inline assembly) is
 * used; this one is written from the C equivalent that avr-libc documents for
 * each function, bit by bit, so both give the same results.  Only the
 * functions the firmware uses are provided.
 */
#ifndef GYROCART_SHIM_UTIL_CRC16_H
#define GYROCART_SHIM_UTIL_CRC16_H

#include <stdint.h>

/* CRC-16/XMODEM: polynomial 0x1021 (x^16 + x^12 + x^5 + 1), MSB first,
 * no reflection; the caller starts with 0.  "123456789" -> 0x31C3. */
static inline uint16_t _crc_xmodem_update(uint16_t crc, uint8_t data)
{
    crc ^= (uint16_t)((uint16_t)data << 8);
    for (uint8_t bit = 0; bit < 8; bit++) {
        if (crc & 0x8000u)
            crc = (uint16_t)((crc << 1) ^ 0x1021u);
        else
            crc = (uint16_t)(crc << 1);
    }
    return crc;
}

#endif
