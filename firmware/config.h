/*
 * config.h - build-time constants of the firmware (not wiring: that is board.h).
 */
#ifndef GYROCART_CONFIG_H
#define GYROCART_CONFIG_H

#include "board.h"

#define CONTROL_HZ          1000u   /* control interrupt rate (Timer0 CTC) */

/* EEPROM writes the firmware starts by itself (the reset counters) wait until
 * the supply has been up this long: right after a reset it may sit just above
 * the brown-out trip (3.7-4.5 V), below the 4.5 V that 16 MHz needs. */
#define EE_SETTLE_TICKS     1000u   /* 1 s of control ticks */

/* The RAM the stack keeps: the top STACK_RESERVE bytes.  What lies between
 * the static data and it is the capture buffer (drv/stack.h, logic/capture.h),
 * so the buffer grows or shrinks with the static data by itself.  The stack's
 * deepest use measured (make bench: lowest SP over a balancing run, boot and
 * nested interrupts included) is about 230 bytes; this is over twice that. */
#define STACK_RESERVE       512u

/* An LMD18201 THERMAL FLAG counts only once it has read low on this many
 * control ticks in a row (logic/cart.c): the open-drain line runs next to a
 * switching bridge, and one low sample is noise, not a 145 C junction.
 * At most 8 (one byte of history per flag). */
#define THERMAL_DEBOUNCE_TICKS 8u

/* The tilt encoder's index is gated with this quadrature state, (A << 1) | B
 * (A low, B low; quadrature.h's Gray code): an index edge in any other state
 * is a glitch and is not latched (drv/encoders.c).  Take it from the
 * encoder's data sheet; the HIL's index is high in state 0 (--index-state). */
#define TILT_INDEX_AB       0u

/* The gimbal encoder sits on the motor shaft (2000 lines x4, gear 5.9): a
 * free-running gimbal motor gives about GIMBAL_FREE_EDGES_PER_S edges, more
 * than the decoder takes.  Measured in the HIL (real firmware, evenly spaced
 * edges, 2k tilt edges/s and the tick running): 60k gimbal edges/s decoded
 * without error, 80k lost counts, 100k and more lost most.  Outside
 * BALANCING the gimbal is driven only by bring-up pulses, whose duty bound
 * MT_DUTY_MAX is at most GIMBAL_FREE_DUTY_MAX so that its edge rate stays
 * within GIMBAL_EDGE_BUDGET (margin for encoder phase error; checked at build
 * time in logic/motortest.c). */
#define GIMBAL_FREE_EDGES_PER_S 136000UL   /* at 100 % duty, no load */
#define GIMBAL_EDGE_BUDGET      40000UL    /* edges/s outside BALANCING */
#define GIMBAL_FREE_DUTY_MAX    ((int16_t)(799UL * GIMBAL_EDGE_BUDGET / GIMBAL_FREE_EDGES_PER_S))

/* Timer0: F_CPU / 64 / (OCR0 + 1) = 16 MHz / 64 / 250 = 1 kHz */
#define TICK_PRESCALE       64u
#define TICK_OCR0           ((uint8_t)(BOARD_F_CPU_HZ / TICK_PRESCALE / CONTROL_HZ - 1u))

#if (BOARD_F_CPU_HZ / TICK_PRESCALE) % CONTROL_HZ != 0
#error "CONTROL_HZ must divide F_CPU / 64 exactly"
#endif
#if BOARD_F_CPU_HZ / TICK_PRESCALE / CONTROL_HZ > 256
#error "CONTROL_HZ too low for Timer0 with prescaler 64"
#endif

#endif
