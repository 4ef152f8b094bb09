/*
 * hil_lockstep.c - steps of exact cycle counts on an ideal timeline, the
 * MCU's resets (the parts re-armed after each) and the start-up time it is
 * held in reset for after power-on and every reset (--reset-hold).
 */
#include <string.h>

#include <sim_avr.h>
#include <sim_core.h>
#include <sim_cycle_timers.h>

#include "hil_parts.h"
#include "hil_proto.h"
#include "m128_regs.h"
#include "profile.h"

struct lockstep ls;
static void (*core_reset)(struct avr_t *);
static uint64_t step_target;               /* cycle the running step ends at */
static int step_running;
/* ls.nominal: where the current step starts on the ideal timeline: steps end
 * after the instruction that reaches their end, so the actual cycle may be a
 * few cycles later, but the timeline never drifts */

static avr_cycle_count_t stop_cb(avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)when; (void)param;
    return 0;   /* only there so a sleeping core wakes up at the step's end */
}

/* simavr's own fast path: avr_run_one() goes on to the next instruction
 * without returning while no cycle timer is due (run_cycle_count, kept up to
 * date by every timer register/cancel), no interrupt is pending and the core
 * runs - exactly where avr_callback_run_raw() would have done nothing but
 * loop.  Its default limit of 1 cycle returns after every instruction, which
 * costs a third of the harness's time (timer processing, the run callback).
 * The profiler needs every instruction, so it keeps the limit at 1, and so
 * does anything that replaced simavr's run callback to see each instruction
 * (bench/trace/hil_trace.c).  avr_cycle_timer_reset() (every reset) puts it
 * back to 1: set again there. */
#define RUN_BATCH_CYCLES 1000000u
static void set_run_batch(void)
{
    int each = profile_on() || avr->run != avr_callback_run_raw;
    avr->run_cycle_limit = each ? 1 : RUN_BATCH_CYCLES;
}

/* On the ATmega128 every reset leaves the watchdog off (WDTCR = 0, WDTON
 * unprogrammed); simavr 1.6 re-arms it after a watchdog reset, at its shortest
 * timeout, and then does not apply the prescaler the firmware writes while
 * enabling it until the next WDR.  Turning it off again right after the reset
 * gives the chip's state: the firmware's wdt_enable() is then an enable, which
 * simavr applies with the new prescaler at once.  A cycle timer, because
 * simavr's peripheral resets (the watchdog's) run after the reset hook. */
static avr_cycle_count_t wdt_off_cb(struct avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)when;
    (void)param;
    a->data[m128.wdtcr] &= (uint8_t)~(1u << m128.wde);
    return 0;
}

/* avr_reset() (watchdog included) clears every cycle timer: re-arm ours. */
static void hil_reset(struct avr_t *a)
{
    if (core_reset)
        core_reset(a);
    set_run_batch();
    ls.resets++;
    ls.reset_in_step = 1;
    ls.last_reset = a->cycle;
    ls.hold_until = a->cycle + opt.reset_hold;
    encoders_reset();
    pins_reset();
    uart_reset();
    if (step_running)
        avr_cycle_timer_register(avr, step_target > avr->cycle ? step_target - avr->cycle : 0, stop_cb, NULL);
    encoders_arm();
    uart_arm();
    pwm_arm();
    avr_cycle_timer_register(a, 1, wdt_off_cb, NULL);
}

void lockstep_init(avr_t *a)
{
    core_reset = a->reset;
    a->reset = hil_reset;
    set_run_batch();
    ls.hold_until = a->cycle + opt.reset_hold;   /* power-on: the start-up time first */
}

/* The MCU held in reset: no instruction runs, but time passes for the
 * harness's own timers (encoder edges, UART bytes - which the receiver,
 * disabled by the reset, drops - and the step's end).  The watchdog is off
 * meanwhile, as on the chip (wdt_off_cb). */
static void hold_in_reset(uint64_t limit)
{
    uint64_t to = ls.hold_until < limit ? ls.hold_until : limit;
    while (avr->cycle < to) {
        avr_cycle_count_t next = avr_cycle_timer_process(avr);
        uint64_t c = avr->cycle + (next ? next : 1);
        avr->cycle = c < to ? c : to;
    }
    avr_cycle_timer_process(avr);
}

void run_step(uint32_t cycles, int index_glitch)
{
    pins_no_polling_if_reset();
    step_target = ls.nominal + cycles;
    step_running = 1;
    duty.sum[0] = duty.sum[1] = 0;
    duty.n = 0;
    if (step_target > avr->cycle)
        avr_cycle_timer_register(avr, step_target - avr->cycle, stop_cb, NULL);
    encoders_arm();
    uart_arm();
    if (index_glitch)
        encoders_glitch(cycles / 2u);
    while (avr->cycle < step_target && !mcu_stopped()) {
        if (avr->cycle < ls.hold_until)
            hold_in_reset(step_target);
        else
            profile_run(avr);
    }
    avr_cycle_timer_cancel(avr, stop_cb, NULL);
    encoders_glitch_cancel();
    /* Changes due exactly at the end belong to this step. */
    encoders_apply_due();
    step_running = 0;
    ls.nominal = step_target;
    eeprom_sync();
}

void poke(uint16_t addr, uint8_t v)
{
    /* Through the I/O write handler where one exists, as an ST would. */
    if (addr >= 32 && addr <= avr->ioend) {
        avr_io_addr_t io = AVR_DATA_TO_IO(addr);
        if (avr->io[io].w.c) {
            avr->io[io].w.c(avr, addr, v, avr->io[io].w.param);
            return;
        }
    }
    avr->data[addr] = v;
}

void brownout(void)
{
    /* as the chip: every register reset, SRAM kept, MCUCSR says BORF; the
     * reset hook holds the MCU for the start-up time (run_step then sees it) */
    avr_reset(avr);
    avr->data[m128.mcucsr] |= (uint8_t)(1u << m128.borf);
}

/* One step with its inputs (validated by the caller, as a whole, before this). */
void hil_step(const struct step_in *in)
{
    char err[256];
    uint64_t start = ls.nominal;
    if (encoders_plan(start, in->cycles, in->samples, in->counts, err, sizeof err) != 0)
        die("%s", err);
    ls.reset_in_step = 0;
    for (unsigned i = 0; i < in->n_poke; i++)
        poke(in->pokes[i].addr, in->pokes[i].value);
    pins_drive(IN_GIMBAL_THERMAL, in->levels & HIL_LVL_GIMBAL_THERMAL);
    pins_drive(IN_WHEEL_THERMAL, in->levels & HIL_LVL_WHEEL_THERMAL);
    if ((in->levels & HIL_LVL_BROWNOUT) && !mcu_stopped())
        brownout();
    pins_adc(in->adc_mv[0], in->adc_mv[1]);
    if (in->n_uart) {
        uart_compact();
        for (unsigned i = 0; i < in->n_uart; i++)
            uart_queue(start + in->uart[i].offset, in->uart[i].byte);
    }
    encoders_apply_due();        /* offset-0 samples take effect before the first cycle */

    if (!mcu_stopped())
        run_step(in->cycles, (in->levels & HIL_LVL_INDEX_GLITCH) != 0);
}

/* The reply's header for the step that started at `start` (the UART bytes
 * stay in uout for the caller; the per-step encoder counters restart). */
void hil_step_result(struct hil_step_out *o, uint64_t start)
{
    memset(o, 0, sizeof *o);
    memcpy(o->magic, mcu_stopped() ? "DEAD" : "DONE", 4);
    o->cycle = avr->cycle;
    o->resets = ls.resets;
    o->flags = (uint8_t)((ls.reset_in_step ? HIL_OUT_RESET : 0) | (mcu_stopped() ? HIL_OUT_STOPPED : 0));
    o->pins = out_pins();
    uint16_t top, ha, hb;
    read_pwm(&top, &ha, &hb);
    o->pwm_top = top;
    o->gimbal_high = ha;
    o->wheel_high = hb;
    o->gimbal_high_sum = duty.sum[0];
    o->wheel_high_sum = duty.sum[1];
    o->n_duty_samples = (uint16_t)(duty.n > 0xFFFFu ? 0xFFFFu : duty.n);
    if (uout_n > 0xFFFFu)
        die("%zu UART bytes in one step", uout_n);
    o->n_uart = (uint16_t)uout_n;
    o->undriven = undriven_pins(0);
    o->floating = undriven_pins(1);
    o->reset_offset = ls.reset_in_step && ls.last_reset > start ? (uint32_t)(ls.last_reset - start) : 0;
    o->hold_left = ls.hold_until > avr->cycle ? (uint32_t)(ls.hold_until - avr->cycle) : 0;
    struct enc_counters c;
    encoders_take(&c);
    o->gimbal_min_gap = c.gim_min_gap;
    o->gimbal_edges = c.gim_edges;
    o->illegal_tilt = c.illegal[0];
    o->illegal_gimbal = c.illegal[1];
}
