/*
 * hil_proto.h - the lockstep protocol between the HIL harness (gyrocart-hil)
 * and its controlling process, as packed little-endian structs on the
 * harness's stdin (requests) and stdout (replies).  docs/hil.md explains the
 * meaning of every field; gyrocart.hil.harness is the Python side.
 */
#ifndef GYROCART_HIL_PROTO_H
#define GYROCART_HIL_PROTO_H

#include <stdint.h>

#define HIL_PROTO_VERSION 2u

/* Sent once by the harness after loading the firmware. */
struct __attribute__((packed)) hil_hello {
    char magic[4];            /* "GCH1" */
    uint32_t version;         /* HIL_PROTO_VERSION */
    uint32_t f_cpu;           /* simulated clock, Hz */
    uint16_t watch_len;       /* bytes of watched memory in every reply */
    uint16_t reserved;
};

/* Request header; its variable parts follow in this order:
 *   n_tilt, n_gimbal, n_wheel x struct hil_sample
 *   n_uart x struct hil_uart_byte
 *   n_poke x struct hil_poke                                              */
struct __attribute__((packed)) hil_step_hdr {
    char magic[4];            /* "STEP", or "QUIT" (save EEPROM, exit; rest ignored) */
    uint32_t cycles;          /* length of this step, 1 .. HIL_MAX_STEP */
    uint16_t adc_mv[2];       /* ADC0 (gimbal current), ADC1 (flywheel current), mV */
    uint8_t levels;           /* HIL_LVL_* pin levels, held for the step */
    uint8_t n_tilt;
    uint8_t n_gimbal;
    uint8_t n_wheel;
    uint16_t n_uart;
    uint16_t n_poke;
};

#define HIL_LVL_GIMBAL_THERMAL 0x01u  /* 1 = pin high = no thermal warning */
#define HIL_LVL_WHEEL_THERMAL  0x02u
#define HIL_LVL_INDEX_GLITCH   0x04u  /* a HIL_INDEX_GLITCH_CYCLES high pulse on the tilt index
                                       * pin at the middle of the step (noise on the line) */
#define HIL_INDEX_GLITCH_CYCLES 16u   /* 1 us at 16 MHz */
#define HIL_LVL_BROWNOUT       0x08u  /* a brown-out reset of the MCU at the step's start (BORF set):
                                       * the supply dipped below V_BOT, the motors' did not */
#define HIL_MAX_STEP           (1u << 30)

/* Encoder position at a cycle offset from the step start.  Positions are in
 * quadrature states (x4 counts) for the tilt and gimbal, in tach pulses for
 * the wheel.  Between samples the position is linear; offset 0 sets it. */
struct __attribute__((packed)) hil_sample {
    uint32_t offset;
    double pos;
};

struct __attribute__((packed)) hil_uart_byte {
    uint32_t offset;          /* earliest cycle offset the byte's start bit may begin */
    uint8_t byte;
};

struct __attribute__((packed)) hil_poke {
    uint16_t addr;            /* data-space address (0x20.. I/O, 0x100.. SRAM) */
    uint8_t value;
};

/* Reply; followed by n_uart x struct hil_uart_byte (offsets from the step
 * start), then watch_len bytes of watched memory. */
struct __attribute__((packed)) hil_step_out {
    char magic[4];            /* "DONE", or "DEAD" once the MCU has stopped */
    uint64_t cycle;           /* simulated cycle at the end of the step */
    uint32_t resets;          /* MCU resets since the harness started */
    uint8_t flags;            /* HIL_OUT_* */
    uint8_t pins;             /* HIL_PIN_* output levels at the end of the step */
    uint16_t pwm_top;         /* ICR1 while Timer1 runs fast PWM mode 14, else 0 */
    uint16_t gimbal_high;     /* OC1A high time per PWM period, timer counts (0..top+1) */
    uint16_t wheel_high;      /* OC1B */
    uint32_t gimbal_high_sum; /* sum of gimbal_high over the step's duty samples */
    uint32_t wheel_high_sum;
    uint16_t n_duty_samples;
    uint16_t n_uart;
    uint8_t undriven;         /* HIL_PIN_* bridge inputs the MCU does not drive (pin an input,
                               * or the MCU in reset): the bridge sees the external pull */
    uint8_t floating;         /* the undriven ones that have no pull either (level undefined) */
    uint32_t reset_offset;    /* with HIL_OUT_RESET: cycle of the step's last reset, from its start */
    uint32_t hold_left;       /* cycles the MCU is still held in reset after this step (--reset-hold) */
    uint32_t gimbal_min_gap;  /* fewest cycles between two gimbal encoder pin changes so far in
                               * this step (from the last one of the step before); 0xFFFFFFFF: none */
    uint16_t gimbal_edges;    /* gimbal encoder pin changes (A or B) in this step */
    uint8_t illegal_tilt;     /* changes of both A and B at once the harness put on the pins, */
    uint8_t illegal_gimbal;   /* since it started, modulo 256: a reader sums the step-to-step
                               * differences (the runner does, and compares them with those of
                               * the firmware's enc_gimbal.errors, which wraps modulo 2^16) */
};

#define HIL_OUT_RESET   0x01u     /* the MCU was reset during this step */
#define HIL_OUT_STOPPED 0x02u     /* the MCU stopped (crash, or SLEEP with interrupts off) */

#define HIL_PIN_GIMBAL_DIR   0x01u
#define HIL_PIN_GIMBAL_BRAKE 0x02u
#define HIL_PIN_WHEEL_DIR    0x04u
#define HIL_PIN_WHEEL_BRAKE  0x08u
#define HIL_PIN_STATUS_LED   0x10u
#define HIL_PIN_GIMBAL_PWM   0x20u    /* in `undriven` and `floating` only */
#define HIL_PIN_WHEEL_PWM    0x40u

/* The wire sizes docs/hil.md and gyrocart.hil.harness rely on. */
_Static_assert(sizeof(struct hil_hello) == 16, "hello size");
_Static_assert(sizeof(struct hil_step_hdr) == 20, "request header size");
_Static_assert(sizeof(struct hil_sample) == 12, "sample size");
_Static_assert(sizeof(struct hil_uart_byte) == 5, "uart byte size");
_Static_assert(sizeof(struct hil_poke) == 3, "poke size");
_Static_assert(sizeof(struct hil_step_out) == 54, "reply header size");

#endif
