/*
 * status.h - the H-bridge THERMAL FLAG inputs and the status LED.
 *
 * The LMD18201 THERMAL FLAG is an open-drain output, low when the chip is
 * above 145 C; the inputs use the AVR's pull-ups.  Nothing writes their PORT
 * after status_init() (in simavr a PORT write re-asserts pull-ups).
 */
#ifndef GYROCART_STATUS_H
#define GYROCART_STATUS_H

#include <stdint.h>

#define THERMAL_GIMBAL  0x01u
#define THERMAL_WHEEL   0x02u

void status_init(void);

/* Bit set for each bridge whose THERMAL FLAG is asserted (pin low). */
uint8_t thermal_flags(void);

void led_set(uint8_t on);
void led_toggle(void);

#endif
