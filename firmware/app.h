/*
 * app.h - the glue between the drivers (firmware/drv), the cart's control
 * logic (logic/cart.h) and the host protocol (logic/proto.h).
 *
 *   app_init()   once, before sei(): parameters from the EEPROM, the cart
 *                initialized and the reset policy applied;
 *   app_poll()   main loop: protocol, new configurations, reset counters;
 *   app_tick()   the control step: main() hands it to tick_init(), and the
 *                tick interrupt calls it (drv/tick.h).
 *
 * Parameter changes: the protocol stages a set (params.h); app_poll()
 * derives the cart configuration from the staged values (that takes
 * divisions, so not in the tick) into the spare of two configurations; the
 * next tick then commits the parameters and switches to that configuration
 * together, so the law never runs with half a set.
 */
#ifndef GYROCART_APP_H
#define GYROCART_APP_H

struct tick_sensors;

void app_init(void);
void app_poll(void);
void app_tick(const struct tick_sensors *s);

#endif
