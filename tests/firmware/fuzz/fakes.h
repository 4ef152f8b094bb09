/*
 * fakes.h - the integration around the dispatcher for the fuzz targets: the
 * link, the EEPROM (with a write delay) and time from
 * tests/firmware/unit/fake_hal.h, the dispatcher's operations and a reduced
 * control state machine from tests/firmware/unit/fake_proto_ops.h, reset for
 * every input so each run is independent and repeatable.
 */
#ifndef GYROCART_FUZZ_FAKES_H
#define GYROCART_FUZZ_FAKES_H

#include "fake_hal.h"
#include "fake_proto_ops.h"

/* fake_hal reset (blank EEPROM, empty link, 128 bytes of transmit room),
 * state INIT, each accepted ARM one state up.  A control tick is
 * fake_hal_tick() (the commit and poll are the caller's); the start-up is
 * fake_app_boot(). */
void fakes_reset(void);

#endif
