#include <avr/io.h>

#include "adc.h"
#include "board.h"

/* Channel of the conversion running (started by the last adc_sample()). */
static uint8_t adc_ch;
static uint8_t adc_started;

static const uint8_t adc_mux[2] = { ADC_GIMBAL_CURRENT, ADC_WHEEL_CURRENT };

void adc_init(void)
{
    adc_ch = 1;                 /* so that the first conversion is channel 0 */
    adc_started = 0;
    ADMUX = (uint8_t)((1 << REFS0) | adc_mux[0]);
    /* no ADIE: the tick polls the result (adc.h) */
    ADCSRA = (uint8_t)((1 << ADEN) | (1 << ADIF) | (1 << ADPS2) | (1 << ADPS1) | (1 << ADPS0));
}

void adc_sample(uint16_t out[2])
{
    if (ADCSRA & (1 << ADSC))
        return;                 /* still converting (only the first, 25-clock one can be) */
    uint8_t ch = adc_ch;
    if (adc_started)
        out[ch] = ADC;
    adc_started = 1;
    ch ^= 1u;
    adc_ch = ch;
    /* The MUX change takes effect for the conversion started now. */
    ADMUX = (uint8_t)((1 << REFS0) | adc_mux[ch]);
    ADCSRA |= (1 << ADSC);
}

uint16_t adc_raw_to_ma(uint16_t raw)
{
    /* mA = raw/1024 * Vref_mV / (mV per A) * 1000; 1000/1024 = 125/128 keeps the
     * product inside 32 bits (1023 * 5000 * 125 < 2^30). */
    uint32_t num = (uint32_t)raw * ADC_VREF_MV * 125u;
    uint32_t den = (uint32_t)128u * BOARD_SENSE_MV_PER_A;
    return (uint16_t)(num / den);
}
