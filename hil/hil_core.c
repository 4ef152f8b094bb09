/*
 * hil_core.c - the simulated MCU: simavr's atmega128 at 16 MHz running the
 * unmodified firmware ELF, the options every part reads, and die().
 */
#define _POSIX_C_SOURCE 200809L
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>

#include "hil_parts.h"

avr_t *avr;
struct hil_opts opt = {
    .duty_sample = 800,
    .index_state = 0,
    .free_run = -1,
    .step = F_CPU / 1000u,
};

int lib_mode;
jmp_buf lib_jmp;
char lib_err[512];

void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    if (lib_mode) {
        vsnprintf(lib_err, sizeof lib_err, fmt, ap);
    } else {
        fprintf(stderr, "gyrocart-hil: ");
        vfprintf(stderr, fmt, ap);
        fprintf(stderr, "\n");
    }
    va_end(ap);
    /* Like the chip, the EEPROM keeps what the firmware wrote up to here. */
    eeprom_save_on_death();
    if (lib_mode)
        longjmp(lib_jmp, 1);
    exit(2);
}

static void hil_logger(avr_t *a, const int level, const char *fmt, va_list ap)
{
    int limit = opt.verbose ? LOG_TRACE : LOG_WARNING;
    (void)a;
    if (level > limit)
        return;
    vfprintf(opt.log_file ? opt.log_file : stderr, fmt, ap);
}

static void nop_sleep(avr_t *a, avr_cycle_count_t how_long)
{
    (void)a; (void)how_long;   /* simulated time only: never sleep in wall-clock time */
}

void hil_core_init(const char *elf)
{
    /* stdout may carry the protocol: simavr's messages go elsewhere. */
    avr_global_logger_set(hil_logger);

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0)
        die("%s: cannot read the firmware ELF", elf);
    strcpy(fw.mmcu, "atmega128");
    fw.frequency = F_CPU;
    avr = avr_make_mcu_by_name(fw.mmcu);
    if (!avr)
        die("simavr has no atmega128 core");
    avr_init(avr);
    avr->log = opt.verbose ? LOG_TRACE : LOG_WARNING;
    avr_load_firmware(avr, &fw);
    avr->sleep = nop_sleep;
    avr->avcc = avr->aref = avr->vcc = 5000;   /* mV; the ADC reference is AVCC */
}

int mcu_stopped(void)
{
    return avr->state == cpu_Done || avr->state == cpu_Crashed;
}
