/*
 * fakes.h - the integration around the dispatcher for the fuzz targets: the
 * control state here, the link, the EEPROM (with a write delay) and time
 * from tests/firmware/unit/fake_hal.h, reset for every input so each run is independent
 * and repeatable.
 */
#ifndef GYROCART_FUZZ_FAKES_H
#define GYROCART_FUZZ_FAKES_H

#include "fake_hal.h"

/* fake_hal reset (blank EEPROM, empty link, 128 bytes of transmit room),
 * state INIT.  A control tick is fake_hal_tick() (the commit and poll are
 * the caller's). */
void fakes_reset(void);

/* The dispatcher's operations on these fakes (proto_init). */
struct proto_ops;
extern const struct proto_ops fake_ops;

#endif
