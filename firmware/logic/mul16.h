/*
 * mul16.h - 16x16 -> 32-bit multiplies for the tick path.
 *
 * avr-gcc calls __mulhisi3 / __usmulhisi3 for these, which with the call,
 * the fixed-register ABI and the sign fix-up cost about 45 cycles each; the
 * same products from the AVR's muls/mulsu/mul take 17-18 cycles inline (the
 * sequence of Atmel application note AVR201).  msub_ss16 subtracts the
 * product in the same asm statement: the law's differences of two products
 * then never hold four 32-bit products in registers at once.  On the host (and on AVRs
 * without a multiplier) the plain C expression is used, so the sanitizer
 * tests check the C form and tests/firmware/avr/test_control_avr.py checks that the AVR
 * build gives bit-identical results on the same inputs.
 */
#ifndef GYROCART_MUL16_H
#define GYROCART_MUL16_H

#include <stdint.h>

/* -Os does not inline even small static functions called more than once;
 * the tick path needs them inlined (a call costs a full register save). */
#define TICK_INLINE static inline __attribute__((always_inline))

/* The signed * signed product of a and b into r (z: a scratch zero), the
 * sequence both mul_ss16 and msub_ss16 use. */
#define MUL_SS16_ASM                                                  \
            "clr   %[z]"          "\n\t"                               \
            "muls  %B[a], %B[b]"  "\n\t"   /* ah * bh, signed */         \
            "movw  %C[r], r0"     "\n\t"                               \
            "mul   %A[a], %A[b]"  "\n\t"   /* al * bl */                 \
            "movw  %A[r], r0"     "\n\t"                               \
            "mulsu %B[a], %A[b]"  "\n\t"   /* ah (signed) * bl */        \
            "sbc   %D[r], %[z]"   "\n\t"   /* carry = sign of the product */ \
            "add   %B[r], r0"     "\n\t"                               \
            "adc   %C[r], r1"     "\n\t"                               \
            "adc   %D[r], %[z]"   "\n\t"                               \
            "mulsu %B[b], %A[a]"  "\n\t"   /* bh (signed) * al */        \
            "sbc   %D[r], %[z]"   "\n\t"                               \
            "add   %B[r], r0"     "\n\t"                               \
            "adc   %C[r], r1"     "\n\t"                               \
            "adc   %D[r], %[z]"   "\n\t"                               \
            "clr   __zero_reg__"

/* signed * signed */
TICK_INLINE int32_t mul_ss16(int16_t a, int16_t b)
{
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
    int32_t r;
    uint8_t z;
    __asm__(MUL_SS16_ASM
            : [r] "=&r"(r), [z] "=&r"(z)
            : [a] "a"(a), [b] "a"(b));
    return r;
#else
    return (int32_t)a * (int32_t)b;
#endif
}

/* acc - a * b (signed * signed): one asm statement, so the product lives
 * only inside it (the law's register pressure) */
TICK_INLINE int32_t msub_ss16(int32_t acc, int16_t a, int16_t b)
{
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
    int32_t r;
    uint8_t z;
    __asm__(MUL_SS16_ASM          "\n\t"
            "sub   %A[acc], %A[r]" "\n\t"
            "sbc   %B[acc], %B[r]" "\n\t"
            "sbc   %C[acc], %C[r]" "\n\t"
            "sbc   %D[acc], %D[r]"
            : [r] "=&r"(r), [z] "=&r"(z), [acc] "+r"(acc)
            : [a] "a"(a), [b] "a"(b));
    return acc;
#else
    return acc - (int32_t)a * (int32_t)b;
#endif
}

/* signed * unsigned */
TICK_INLINE int32_t mul_su16(int16_t a, uint16_t b)
{
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
    int32_t r;
    uint8_t z;
    __asm__("clr   %[z]"          "\n\t"
            "mulsu %B[a], %B[b]"  "\n\t"   /* ah (signed) * bh */
            "movw  %C[r], r0"     "\n\t"
            "mul   %A[a], %A[b]"  "\n\t"   /* al * bl */
            "movw  %A[r], r0"     "\n\t"
            "mulsu %B[a], %A[b]"  "\n\t"   /* ah (signed) * bl */
            "sbc   %D[r], %[z]"   "\n\t"
            "add   %B[r], r0"     "\n\t"
            "adc   %C[r], r1"     "\n\t"
            "adc   %D[r], %[z]"   "\n\t"
            "mul   %B[b], %A[a]"  "\n\t"   /* bh * al, both unsigned */
            "add   %B[r], r0"     "\n\t"
            "adc   %C[r], r1"     "\n\t"
            "adc   %D[r], %[z]"   "\n\t"
            "clr   __zero_reg__"
            : [r] "=&r"(r), [z] "=&r"(z)
            : [a] "a"(a), [b] "a"(b));
    return r;
#else
    return (int32_t)a * (int32_t)b;
#endif
}

/* unsigned * unsigned (the low half of a 32 x 16 product, observer.h) */
TICK_INLINE uint32_t mul_uu16(uint16_t a, uint16_t b)
{
#if defined(__AVR__) && defined(__AVR_HAVE_MUL__)
    uint32_t r;
    uint8_t z;
    __asm__("clr   %[z]"          "\n\t"
            "mul   %B[a], %B[b]"  "\n\t"   /* ah * bh */
            "movw  %C[r], r0"     "\n\t"
            "mul   %A[a], %A[b]"  "\n\t"   /* al * bl */
            "movw  %A[r], r0"     "\n\t"
            "mul   %B[a], %A[b]"  "\n\t"   /* ah * bl */
            "add   %B[r], r0"     "\n\t"
            "adc   %C[r], r1"     "\n\t"
            "adc   %D[r], %[z]"   "\n\t"
            "mul   %B[b], %A[a]"  "\n\t"   /* bh * al */
            "add   %B[r], r0"     "\n\t"
            "adc   %C[r], r1"     "\n\t"
            "adc   %D[r], %[z]"   "\n\t"
            "clr   __zero_reg__"
            : [r] "=&r"(r), [z] "=&r"(z)
            : [a] "r"(a), [b] "r"(b));
    return r;
#else
    return (uint32_t)a * (uint32_t)b;
#endif
}

#endif
