/* tick.h - the fixed-rate control interrupt (Timer0 compare match, CONTROL_HZ). */
#ifndef GYROCART_TICK_H
#define GYROCART_TICK_H

#include <stdint.h>

void tick_init(void);

/* Ticks since start-up; read atomically. */
uint32_t tick_count(void);

#endif
