/*
 * profile.h - cycle profile of the firmware's control tick, for `--profile FILE`.
 *
 * The harness then runs the core one instruction at a time and charges each
 * instruction's cycles to its address, but only while the Timer0 compare
 * interrupt (the control tick, vector 15) is on the stack - nested interrupts
 * included, as they are in the tick's own cycles_last.  A shadow call stack
 * (a call: SP down by 2 and a jump, not `rcall .+0`) gives inclusive cycles
 * per called address too; tail calls (jmp) are charged to their caller.
 * At exit FILE gets "ticks N", "tccr1a OFFSET COUNT" lines (cycles from the
 * tick's vector entry to each instruction writing TCCR1A - the motor commit -
 * with how often each offset occurred), then "self ADDR CYCLES" and
 * "incl ADDR CYCLES" lines (byte addresses); gyrocart.bench.profile_report names
 * them from the ELF.
 * Exact simulated cycles, no sampling; simulation is ~3x slower meanwhile.
 */
#ifndef HIL_PROFILE_H
#define HIL_PROFILE_H

#include <simavr/sim_avr.h>

/* Start profiling into path (written at exit). */
void profile_open(const char *path);

/* avr_run() one instruction, with accounting when profiling is on. */
void profile_run(avr_t *avr);

int profile_on(void);

#endif
