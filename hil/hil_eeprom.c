/*
 * hil_eeprom.c - the EEPROM as a file (--eeprom): loaded at start if it
 * exists, written through as the firmware changes it, replaced by a rename
 * so it is never left half written.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include <sim_avr.h>
#include <avr_eeprom.h>

#include "hil_parts.h"

#define EE_BYTES 4096u

static uint8_t eeprom[EE_BYTES];
static int eeprom_loaded;      /* the image came in fine: saving it cannot destroy anything */

void eeprom_save(void)
{
    if (!opt.eeprom || !avr)
        return;
    avr_eeprom_desc_t d = { .ee = NULL, .offset = 0, .size = sizeof eeprom };
    avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
    if (!d.ee)
        die("cannot read the simulated EEPROM");
    char tmp[4096];
    snprintf(tmp, sizeof tmp, "%s.tmp", opt.eeprom);
    FILE *f = fopen(tmp, "wb");
    if (!f || fwrite(d.ee, 1, sizeof eeprom, f) != sizeof eeprom || fclose(f) != 0)
        die("%s: cannot write: %s", tmp, strerror(errno));
    if (rename(tmp, opt.eeprom) != 0)
        die("%s: %s", opt.eeprom, strerror(errno));
    memcpy(eeprom, d.ee, sizeof eeprom);
}

void eeprom_init(avr_t *a)
{
    memset(eeprom, 0xFF, sizeof eeprom);     /* an erased EEPROM reads 0xFF */
    if (opt.eeprom) {
        FILE *f = fopen(opt.eeprom, "rb");
        if (f) {
            size_t n = fread(eeprom, 1, sizeof eeprom, f);
            int extra = fgetc(f);
            fclose(f);
            if (n != sizeof eeprom || extra != EOF)
                die("%s: an EEPROM image must be exactly %u bytes", opt.eeprom, EE_BYTES);
        } else if (errno != ENOENT) {
            die("%s: %s", opt.eeprom, strerror(errno));
        }
    }
    avr_eeprom_desc_t d = { .ee = eeprom, .offset = 0, .size = sizeof eeprom };
    avr_ioctl(a, AVR_IOCTL_EEPROM_SET, &d);   /* returns -1 even on success */
    /* The file exists from the start (a path that cannot be written fails now,
     * not at the end of the run); from here on eeprom[] is what it holds. */
    if (opt.eeprom)
        eeprom_save();
    eeprom_loaded = 1;
}

/* Write through, as the chip keeps each byte once written: at the end of every
 * step that changed the EEPROM, before its UART bytes (the reply acknowledging a
 * save, say) are handed to the host, so a kill after an acknowledged save loses
 * nothing.  The image is replaced by a rename, never left half written. */
void eeprom_sync(void)
{
    if (!opt.eeprom || !eeprom_loaded)
        return;
    avr_eeprom_desc_t d = { .ee = NULL, .offset = 0, .size = sizeof eeprom };
    avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d);
    if (d.ee && memcmp(d.ee, eeprom, sizeof eeprom) != 0)
        eeprom_save();
}

void eeprom_save_on_death(void)
{
    if (eeprom_loaded) {
        eeprom_loaded = 0;     /* no second attempt if saving is what failed */
        eeprom_save();
    }
}
