/*
 * adc.h - H-bridge current sense on ADC0 (gimbal) and ADC1 (flywheel).
 *
 * Polled by the tick, no interrupt: each tick adc_sample() reads the
 * conversion the previous tick started and starts the other channel's.
 * clk/128 = 125 kHz ADC clock, 13 ADC clocks = 104 us per conversion: done
 * long before the next tick.  So the channels alternate: each is converted
 * every second tick, and the value the tick hands on is one or two ticks old.
 * (Both every tick would take a channel switch 104 us after the tick began:
 * an interrupt per conversion, which preempted half the ticks.)  Reference:
 * AVCC (5 V, REFS0) with the Robostix's capacitor on AREF.
 */
#ifndef GYROCART_ADC_H
#define GYROCART_ADC_H

#include <stdint.h>

#define ADC_VREF_MV 5000u

void adc_init(void);

/* From the tick: store the finished conversion's 10-bit result in out[0]
 * (gimbal) or out[1] (flywheel) - the other keeps its value - and start the
 * other channel.  Nothing is stored before the first conversion. */
void adc_sample(uint16_t out[2]);

/* Bridge current in mA for a raw result: BOARD_SENSE_MV_PER_A at the pin
 * (shunt on LMD18201 pin 7 and amplifier, board.h).  Integer arithmetic. */
uint16_t adc_raw_to_ma(uint16_t raw);

#endif
