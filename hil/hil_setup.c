/*
 * hil_setup.c - the harness's options and start-up: the MCU, then each part
 * by its *_init(avr), in the order the simulation depends on.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hil_parts.h"
#include "hil_proto.h"
#include "profile.h"

void usage(void)
{
    fprintf(stderr,
        "usage: gyrocart-hil [options] FIRMWARE.elf\n"
        "  --eeprom FILE       EEPROM image (4096 bytes): loaded at start if it exists, written through\n"
        "  --watch ADDR:LEN    return LEN bytes of data space at ADDR with every reply (repeatable)\n"
        "  --duty-sample N     sample the PWM registers every N cycles for the average (0: off; 800)\n"
        "  --index-state N     tilt quadrature state in which the index is high (0)\n"
        "  --reset-hold N      cycles the MCU stays in reset after power-on and every reset (0)\n"
        "  --free-run SECONDS  no protocol: run with inputs held, report speed on stderr\n"
        "  --step N            free-run step in cycles (16000)\n"
        "  --log FILE          simavr's messages (default stderr)\n"
        "  --profile FILE      cycles of the control tick by address, written at exit (profile.h)\n"
        "  -v                  verbose simavr log\n");
    if (lib_mode)
        die("bad options");
    exit(2);
}

static unsigned long parse_num(const char *s, const char *what, unsigned long max)
{
    char *end;
    errno = 0;
    unsigned long v = strtoul(s, &end, 0);
    if (errno || end == s || *end || v > max)
        die("%s: bad number '%s' (0 .. %lu)", what, s, max);
    return v;
}

static void options(int argc, char **argv)
{
    static const struct option longopts[] = {
        { "eeprom", required_argument, 0, 'e' },
        { "watch", required_argument, 0, 'w' },
        { "duty-sample", required_argument, 0, 'd' },
        { "index-state", required_argument, 0, 'i' },
        { "reset-hold", required_argument, 0, 'r' },
        { "free-run", required_argument, 0, 'f' },
        { "step", required_argument, 0, 's' },
        { "log", required_argument, 0, 'l' },
        { "profile", required_argument, 0, 'p' },
        { 0, 0, 0, 0 },
    };
    int c;
    optind = 1;              /* again in library mode: the process's getopt state */
    while ((c = getopt_long(argc, argv, "v", longopts, NULL)) != -1) {
        switch (c) {
        case 'e': opt.eeprom = optarg; break;
        case 'w': {
            char *colon = strchr(optarg, ':');
            if (!colon || n_watch == sizeof watches / sizeof watches[0])
                die("--watch ADDR:LEN (at most 64)");
            *colon = 0;
            watches[n_watch].addr = (uint16_t)parse_num(optarg, "--watch address", 0x10FF);
            watches[n_watch].len = (uint16_t)parse_num(colon + 1, "--watch length", 0x1100);
            if ((uint32_t)watches[n_watch].addr + watches[n_watch].len > 0x1100u)
                die("--watch %s: beyond the end of SRAM", optarg);
            watch_len += watches[n_watch].len;
            n_watch++;
            break;
        }
        case 'd': opt.duty_sample = (uint32_t)parse_num(optarg, "--duty-sample", 1u << 24); break;
        case 'i': opt.index_state = (int64_t)parse_num(optarg, "--index-state", 3); break;
        case 'r': opt.reset_hold = (uint32_t)parse_num(optarg, "--reset-hold", HIL_MAX_STEP); break;
        case 'f': {
            char *end;
            opt.free_run = strtod(optarg, &end);
            if (end == optarg || *end || !(opt.free_run > 0) || opt.free_run > 1e5)
                die("--free-run: bad duration '%s'", optarg);
            break;
        }
        case 's': opt.step = (uint32_t)parse_num(optarg, "--step", HIL_MAX_STEP); if (!opt.step) usage(); break;
        case 'l':
            opt.log_file = fopen(optarg, "w");
            if (!opt.log_file)
                die("%s: %s", optarg, strerror(errno));
            break;
        case 'v': opt.verbose = 1; break;
        case 'p':
            if (lib_mode)
                die("--profile: not in-process");
            profile_open(optarg);
            break;
        default: usage();
        }
    }
    if (optind != argc - 1)
        usage();
    if (watch_len > 0xFFFFu)
        die("too many watched bytes");
}

int setup(int argc, char **argv)
{
    options(argc, argv);
    hil_core_init(argv[optind]);
    uart_init(avr);
    pins_init(avr);
    encoders_init(avr);
    pins_power_up();
    lockstep_init(avr);
    eeprom_init(avr);
    pwm_init(avr);
    return 0;
}
