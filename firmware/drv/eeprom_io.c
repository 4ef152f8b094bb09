#include <avr/eeprom.h>
#include <avr/io.h>

#include "eeprom_io.h"

bool ee_ready(void)
{
    return eeprom_is_ready() != 0;
}

bool ee_read_byte(uint16_t addr, uint8_t *out)
{
    if (addr >= EE_SIZE || !eeprom_is_ready())
        return false;
    /* Ready, so eeprom_read_byte() does not wait. */
    *out = eeprom_read_byte((const uint8_t *)addr);
    return true;
}

bool ee_write_byte(uint16_t addr, uint8_t value)
{
    if (addr >= EE_SIZE || !eeprom_is_ready())
        return false;
    /* Ready, so neither the read nor the write start waits; the write then
     * runs in the background.  (avr-libc masks interrupts only for the
     * 4-cycle EEMWE/EEWE sequence.) */
    eeprom_update_byte((uint8_t *)addr, value);
    return true;
}
