#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "adc.h"
#include "board.h"

static volatile uint16_t adc_result[2];
static volatile uint8_t adc_ch;

static const uint8_t adc_mux[2] = { ADC_GIMBAL_CURRENT, ADC_WHEEL_CURRENT };

void adc_init(void)
{
    adc_ch = 0;
    ADMUX = (uint8_t)((1 << REFS0) | adc_mux[0]);
    ADCSRA = (uint8_t)((1 << ADEN) | (1 << ADIE) | (1 << ADIF) |
                       (1 << ADPS2) | (1 << ADPS1) | (1 << ADPS0));
}

void adc_start(void)
{
    if (ADCSRA & (1 << ADSC))
        return;
    adc_ch = 0;
    ADMUX = (uint8_t)((1 << REFS0) | adc_mux[0]);
    ADCSRA |= (1 << ADSC);
}

uint16_t adc_raw(uint8_t ch)
{
    uint16_t v;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) { v = adc_result[ch & 1u]; }
    return v;
}

void adc_get(uint16_t out[2])
{
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE) {
        out[0] = adc_result[0];
        out[1] = adc_result[1];
    }
}

uint16_t adc_raw_to_ma(uint16_t raw)
{
    /* mA = raw/1024 * Vref_mV / (mV per A) * 1000; 1000/1024 = 125/128 keeps the
     * product inside 32 bits (1023 * 5000 * 125 < 2^30). */
    uint32_t num = (uint32_t)raw * ADC_VREF_MV * 125u;
    uint32_t den = (uint32_t)128u * BOARD_SENSE_MV_PER_A;
    return (uint16_t)(num / den);
}

ISR(ADC_vect)
{
    uint8_t ch = adc_ch;
    adc_result[ch] = ADC;
    if (ch != 0u)
        return;                 /* both done: wait for the next tick */
    adc_ch = 1;
    /* The MUX change takes effect for the conversion started now. */
    ADMUX = (uint8_t)((1 << REFS0) | adc_mux[1]);
    ADCSRA |= (1 << ADSC);
}
