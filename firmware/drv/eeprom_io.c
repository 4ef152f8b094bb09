#include <avr/eeprom.h>
#include <avr/io.h>

#include "eeprom_io.h"
#include "hal.h"

uint8_t hal_ee_ready(void)
{
    return eeprom_is_ready() != 0;
}

uint8_t hal_ee_read(uint16_t addr)
{
    if (addr >= EE_SIZE)
        return 0xFFu;
    while (!eeprom_is_ready())
        ;   /* a write in progress: at most one byte time (8.5 ms) */
    /* Ready, so eeprom_read_byte() does not wait. */
    return eeprom_read_byte((const uint8_t *)addr);
}

void hal_ee_write(uint16_t addr, uint8_t value)
{
    if (addr >= EE_SIZE || !eeprom_is_ready())
        return;
    /* Ready, so neither the read nor the write start waits; the write then
     * runs in the background.  (avr-libc masks interrupts only for the
     * 4-cycle EEMWE/EEWE sequence.) */
    eeprom_update_byte((uint8_t *)addr, value);
}
