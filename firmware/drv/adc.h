/*
 * adc.h - H-bridge current sense on ADC0 (gimbal) and ADC1 (flywheel).
 *
 * Once per control tick the tick calls adc_start(): channel 0 is converted,
 * its interrupt stores it and starts channel 1, whose interrupt stores it
 * and stops.  clk/128 = 125 kHz ADC clock, 13 ADC clocks = 104 us per
 * conversion, so both are fresh about 0.21 ms after the tick began and the
 * tick uses them one tick later.  (Converting without pause would cost an
 * interrupt and a main-loop wake-up every 104 us for nothing.)  Reference:
 * AVCC (5 V, REFS0) with the Robostix's capacitor on AREF.
 */
#ifndef GYROCART_ADC_H
#define GYROCART_ADC_H

#include <stdint.h>

#define ADC_VREF_MV 5000u

void adc_init(void);

/* Start the pair of conversions (from the tick; ignored if one is running). */
void adc_start(void);

/* Latest 10-bit result of channel 0 (gimbal) or 1 (flywheel). */
uint16_t adc_raw(uint8_t ch);

/* Both latest results, in one atomic read: out[0] gimbal, out[1] flywheel. */
void adc_get(uint16_t out[2]);

/* Bridge current in mA for a raw result: BOARD_SENSE_MV_PER_A at the pin
 * (shunt on LMD18201 pin 7 and amplifier, board.h).  Integer arithmetic. */
uint16_t adc_raw_to_ma(uint16_t raw);

#endif
