/*
 * simavr_cycles.c - host harness for bench_control.c: runs the ELF in simavr
 * (ATmega128, 16 MHz) and prints "M marker cycle" for every write to PORTG
 * and "D byte" for every write to PORTF, until marker 255 or the program
 * ends.  Exit status 0 only if marker 255 was reached.
 */
#include <stdio.h>
#include <stdlib.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_io.h>

static int done;

static void on_portg(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)addr;
    (void)param;
    printf("M %u %llu\n", v, (unsigned long long)avr->cycle);
    if (v == 255)
        done = 1;
}

static void on_portf(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)avr;
    (void)addr;
    (void)param;
    printf("D %u\n", v);
}

int main(int argc, char **argv)
{
    elf_firmware_t fw = {{0}};
    if (argc != 2 || elf_read_firmware(argv[1], &fw) != 0) {
        fprintf(stderr, "usage: simavr_cycles firmware.elf\n");
        return 2;
    }
    avr_t *avr = avr_make_mcu_by_name("atmega128");
    if (!avr) {
        fprintf(stderr, "simavr has no atmega128\n");
        return 2;
    }
    avr_init(avr);
    avr->frequency = 16000000;
    avr_load_firmware(avr, &fw);
    avr_register_io_write(avr, 0x65 /* PORTG, data-space address */, on_portg, NULL);
    avr_register_io_write(avr, 0x62 /* PORTF */, on_portf, NULL);
    for (long i = 0; i < 200000000L && !done; i++) {
        int st = avr_run(avr);
        if (st == cpu_Done || st == cpu_Crashed)
            break;
    }
    return done ? 0 : 1;
}
