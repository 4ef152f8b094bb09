/*
 * hil_parts.h - the parts of the HIL harness and what each offers the others.
 *
 * As simavr splits its chip into peripherals (avr_uart.c, avr_ioport.c, ...),
 * each with its own state and an avr_*_init(), the harness is split into
 * parts, each keeping its own state in its own file and started by its
 * *_init(avr) from hil_setup.c:
 *   hil_core.c      the simulated MCU, the options every part reads, die()
 *   hil_pins.c      the board's input pins (driven) and output pins (read)
 *   hil_encoders.c  encoder and tachometer states on the pins, timed to the cycle
 *   hil_uart.c      USART0: bytes in at simulated times, bytes out with their cycle
 *   hil_pwm.c       the PWM probe: Timer1's outputs from its registers, duty sampling
 *   hil_eeprom.c    the EEPROM image file, written through
 *   hil_lockstep.c  one step of exact cycles, the MCU's resets and start-up time
 *   hil_proto.c     the wire protocol (hil_proto.h) on stdin/stdout or in memory
 *   hil_loop.c      the per-millisecond loop with a plant in C (hil_lib.h);
 *   hil_plant_c.c   the generated C plant (hil/plant) as the loop's plant
 *   hil_lib.c       the library API (hil_lib.h)
 *   hil_setup.c     options and start-up;  hil_main.c  the program
 */
#ifndef GYROCART_HIL_PARTS_H
#define GYROCART_HIL_PARTS_H

#include <setjmp.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <sim_avr.h>

#include "board.h"
#include "edges.h"

#define F_CPU BOARD_F_CPU_HZ

/* ---- hil_core.c ---- */
extern avr_t *avr;
struct hil_opts {
    const char *eeprom;        /* --eeprom */
    FILE *log_file;            /* --log */
    int verbose;               /* -v */
    uint32_t duty_sample;      /* cycles between duty samples; 0 = off */
    int64_t index_state;       /* tilt state in which the index is high */
    double free_run;           /* simulated seconds, < 0: lockstep */
    uint32_t step;             /* free-run step */
    uint32_t reset_hold;       /* cycles held in reset after power-on and every reset */
};
extern struct hil_opts opt;
/* In-process use (hil_lib.h): die() returns to the library call instead of ending the process. */
extern int lib_mode;
extern jmp_buf lib_jmp;
extern char lib_err[512];
void die(const char *fmt, ...) __attribute__((noreturn, format(printf, 1, 2)));
void hil_core_init(const char *elf);
int mcu_stopped(void);

/* ---- hil_pins.c ---- */
enum hil_in {
    IN_TILT_A, IN_TILT_B, IN_TILT_INDEX, IN_GIMBAL_A, IN_GIMBAL_B, IN_WHEEL_TACH,
    IN_GIMBAL_THERMAL, IN_WHEEL_THERMAL, IN_COUNT
};
struct outpin { char port; uint8_t bit; uint8_t flag; const char *signal; uint8_t bridge; int8_t pull; };
extern struct outpin pwm_a, pwm_b;   /* Timer1's OC1A (gimbal) and OC1B (wheel) pins */
void pins_init(avr_t *a);          /* IRQs, no level polling, thermal flags high */
void pins_power_up(void);          /* after the encoders' state 0: raise every pin once, check board.h */
void pins_drive(enum hil_in pin, uint8_t level);
void pins_adc(uint16_t gimbal_mv, uint16_t wheel_mv);   /* the current-sense inputs, mV */
void pins_restore(void);           /* after a reset: the driven levels back into PINx */
void pins_reset(void);             /* simavr's extint reset turns level polling back on */
void pins_no_polling_if_reset(void); /* ... off again, if a reset turned it on */
uint8_t port_is_output(char port, uint8_t bit);
uint8_t pin_level(const struct outpin *p);
uint8_t out_pins(void);            /* HIL_PIN_* levels of the outputs */
uint8_t undriven_pins(int no_pull);

/* ---- hil_encoders.c ---- */
enum { CH_TILT, CH_GIMBAL, CH_WHEEL, CH_COUNT };
void encoders_init(avr_t *a);      /* state 0 on every channel */
/* Plan one step's edges from the sample points of each channel (counts[ch]
 * points, channel after channel); 0, or -1 with a message in err. */
struct hil_sample;
struct hil_uart_byte;
struct hil_poke;
int encoders_plan(uint64_t start, uint32_t cycles, const struct hil_sample *samples,
                  const unsigned counts[CH_COUNT], char *err, size_t errlen);
void encoders_apply_due(void);     /* the edges due by now */
void encoders_arm(void);           /* a cycle timer for the next edge */
void encoders_glitch(uint32_t at); /* an index glitch `at` cycles from now */
void encoders_glitch_cancel(void);
void encoders_reset(void);         /* after a reset: end a glitch whose timer is gone */
struct enc_counters {
    uint8_t illegal[2];            /* double transitions put on the pins (tilt, gimbal), mod 256 */
    uint16_t gim_edges;            /* gimbal pin changes since the last take */
    uint32_t gim_min_gap;          /* fewest cycles between two of them since the last take */
};
void encoders_take(struct enc_counters *c);   /* and restart the per-step ones */

/* ---- hil_uart.c ---- */
void uart_init(avr_t *a);
void uart_queue(uint64_t cycle, uint8_t b);   /* in order; earliest cycle its start bit may begin */
void uart_compact(void);           /* before queueing: drop the bytes sent */
void uart_arm(void);
void uart_reset(void);             /* a reset ends XOFF */
struct ubyte { uint64_t cycle; uint8_t b; };
extern struct ubyte *uout;         /* bytes the MCU sent since the last uart_out_clear() */
extern size_t uout_n;
void uart_out_clear(void);

/* ---- hil_pwm.c ---- */
void pwm_init(avr_t *a);           /* and duty sampling every opt.duty_sample cycles */
void read_pwm(uint16_t *top, uint16_t *ha, uint16_t *hb);
void pwm_arm(void);
struct duty { uint32_t sum[2]; uint32_t n; };
extern struct duty duty;           /* this step's samples */

/* ---- hil_eeprom.c ---- */
void eeprom_init(avr_t *a);        /* load opt.eeprom (or an erased image) */
void eeprom_save(void);
void eeprom_sync(void);            /* write through when the image changed */
void eeprom_save_on_death(void);   /* die(): keep what the firmware wrote, once */

/* ---- hil_lockstep.c ---- */
struct lockstep {
    uint64_t nominal;              /* where the current step starts on the ideal timeline */
    uint64_t hold_until;           /* the MCU runs from this cycle on */
    uint64_t last_reset;           /* cycle of the last reset */
    uint32_t resets;
    int reset_in_step;
};
extern struct lockstep ls;
void lockstep_init(avr_t *a);      /* reset hook, run batch, the power-on start-up time */
void run_step(uint32_t cycles, int index_glitch);
void poke(uint16_t addr, uint8_t v);
void brownout(void);
/* One step's inputs (hil_proto.h's request, parsed and checked as a whole). */
struct step_in {
    uint32_t cycles;
    uint16_t adc_mv[2];
    uint8_t levels;                      /* HIL_LVL_* */
    const struct hil_sample *samples;    /* counts[CH_TILT], then gimbal, then wheel */
    unsigned counts[CH_COUNT];
    const struct hil_uart_byte *uart;
    unsigned n_uart;
    const struct hil_poke *pokes;
    unsigned n_poke;
};
struct hil_step_out;
void hil_step(const struct step_in *in);
void hil_step_result(struct hil_step_out *o, uint64_t start);

/* ---- hil_proto.c ---- */
int lockstep_one(void);            /* one request and its reply; 1 at the end */
void send_hello(void);
void lib_io(const uint8_t *in, size_t len);   /* library mode: the request in memory */
size_t lib_io_left(void);
const uint8_t *lib_out_buf(size_t *len);
struct watch { uint16_t addr, len; };
extern struct watch watches[64];
extern unsigned n_watch;
extern uint32_t watch_len;

/* ---- hil_lib.c ---- */
int lib_check(void);               /* 0, or -1 with lib_err set: the instance has ended */
void lib_mark_broken(void);

/* ---- hil_setup.c ---- */
int setup(int argc, char **argv);
void usage(void);

#endif
