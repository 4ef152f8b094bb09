/*
 * hil_main.c - gyrocart-hil, the HIL harness as a program: runs the
 * unmodified firmware ELF on simavr's atmega128 at 16 MHz, coupled to the
 * outside only through the board's pins (firmware/board.h), in lockstep
 * steps of exact cycle counts over stdin/stdout (hil_proto.h, docs/hil.md),
 * or free-running with its inputs held (--free-run: the harness's own speed).
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <time.h>

#include "hil_parts.h"

static int lockstep(void)
{
    send_hello();
    while (!lockstep_one())
        ;
    return 0;
}

static int free_run(void)
{
    struct timespec t0, t1;
    uint64_t total = (uint64_t)(opt.free_run * F_CPU);
    uint64_t start = ls.nominal;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    while (avr->cycle - start < total && !mcu_stopped()) {
        run_step(opt.step, 0);
        uart_out_clear();
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double wall = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    double sim = (double)(avr->cycle - start) / F_CPU;
    uint16_t top, ha, hb;
    read_pwm(&top, &ha, &hb);
    fprintf(stderr, "free-run: %.3f simulated s in %.3f wall s = %.1fx real time "
            "(step %u cycles, duty sampling %s, Timer1 TOP %u, resets %u%s)\n",
            sim, wall, wall > 0 ? sim / wall : 0.0, opt.step,
            opt.duty_sample ? "on" : "off", top, ls.resets, mcu_stopped() ? ", MCU STOPPED" : "");
    return mcu_stopped() ? 1 : 0;
}

int main(int argc, char **argv)
{
    setup(argc, argv);
    int rc = opt.free_run > 0 ? free_run() : lockstep();
    eeprom_save();
    return rc;
}
