/*
 * hil_trace.c - cycle tracer linked into an unmodified copy of the HIL
 * harness (hil/hil_*.c are compiled as they are; the link wraps avr_load_firmware
 * with -Wl,--wrap so the tracer can hook the core right after the ELF is
 * loaded).  The firmware ELF is the shipped one: nothing is added to it, the
 * measurement is made from outside, instruction by instruction.
 *
 * Enabled by the environment variable GYROCART_TRACE naming a config file:
 *     out PATH            where the per-tick records go (written at exit)
 *     func ADDR           byte address of a function to time (control_tick)
 *     law START END       byte-address range [START, END) of instructions that
 *                         belong to the control law (repeatable; from the
 *                         ELF's inline info, host/gyrocart/bench/elfinfo.py)
 * Without it the binary behaves exactly like hil/build/gyrocart-hil.
 *
 * How cycles are attributed.  simavr's avr->run executes one instruction (or
 * one sleep), then runs the cycle timers (which raise interrupts) and then
 * services at most one interrupt, in zero cycles: avr->cycle advances only by
 * the instruction's own cycles.  The tracer replaces avr->run with a wrapper
 * that notes pc, cycle and the interrupt nesting depth before the call and
 * compares after it, so every instruction's cycles go to the context it ran
 * in: the tick interrupt's own cycles exclude the encoder/UART interrupts
 * that preempt it (it runs with interrupts enabled).
 *
 * Per tick (one line "T ..." each, see write_records):
 *   match   cycle at which Timer0's compare match raised the tick interrupt
 *   entry   cycle at which the core vectored to it (simavr: 0 response cycles;
 *           the chip takes 4, added by the reader, host/gyrocart/bench/cycles.py)
 *   exit    cycle after its RETI
 *   own     cycles of the tick's own instructions, vector JMP to RETI included
 *   func    own cycles of the timed function (its CALL and RET included)
 *   law     own cycles of the instructions in the law ranges, and of the
 *           routines they call (e.g. avr-libc's float routines)
 *   ocra, ocrb, tccr  start cycle of the tick's write to OCR1AL / OCR1BL /
 *           TCCR1A (OUT or STS), 0 if none
 *   nested  interrupts that preempted the tick
 * then "V vector count" for the interrupts that preempted ticks, "H pc cycles" for every instruction address that ran in the tick (the
 * tick's own cycles summed over the run: a profile), and "S min_sp", "P pc_at_min_sp", "R ramend", "W outside_writes",
 * "N ticks_nested_in_ticks", "B timer1_start_cycle", "X timer1_restarts" at the end.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_interrupts.h>
#include <sim_irq.h>

#include "avr_regs.h"

int __real_avr_load_firmware(avr_t *avr, elf_firmware_t *firmware);
int __wrap_avr_load_firmware(avr_t *avr, elf_firmware_t *firmware);

struct tick_rec {
    uint64_t match, entry, exit;
    uint32_t own, func, law;
    uint64_t ocra, ocrb, tccr;
    uint16_t nested;
};

static avr_run_t real_run;
static FILE *out;
static uint8_t *law_map;          /* 1 per flash byte address in a law range */
static uint32_t flash_size;
static uint32_t func_addr = 0xFFFFFFFFu;

static uint64_t last_match;
static struct tick_rec cur;
static int tick_depth;            /* running_ptr inside the active tick, 0 = none */
static int func_active;
static uint16_t func_sp;          /* SP inside the function, just after its CALL */
static uint32_t last_dc;          /* cycles of the tick's previous instruction */
static int law_call;             /* inside a routine called from the law */
static uint16_t law_call_sp;      /* SP before that CALL */
static uint16_t min_sp = 0xFFFF;
static uint32_t min_sp_pc;        /* where it was reached */
static uint32_t outside_writes;   /* PWM register writes outside the tick (start-up) */
static uint32_t ticks_in_ticks;
static uint32_t preempt_by[64];   /* interrupts that preempted a tick, by vector */
static uint64_t timer1_start;     /* cycle of the last write to TCCR1B or TCNT1 */
static uint32_t timer1_restarts;  /* such writes once the ticks run */

static uint64_t *profile;         /* tick-context cycles per flash byte address */

static struct tick_rec *recs;
static size_t n_recs, cap_recs;

static void fail(const char *what)
{
    fprintf(stderr, "hil_trace: %s\n", what);
    exit(2);
}

static uint16_t sp_now(avr_t *a)
{
    return (uint16_t)(a->data[R_SPL] | (a->data[R_SPH] << 8));
}

/* Data address written by the instruction at pc, or 0: OUT A,Rr and STS k,Rr
 * are the only forms the compiler uses for fixed I/O addresses. */
static uint16_t written_addr(avr_t *a, uint32_t pc)
{
    if (pc + 3 >= flash_size)
        return 0;
    uint16_t op = (uint16_t)(a->flash[pc] | (a->flash[pc + 1] << 8));
    if ((op & 0xF800u) == 0xB800u)
        return (uint16_t)((((op >> 5) & 0x30u) | (op & 0x0Fu)) + 0x20u);
    if ((op & 0xFE0Fu) == 0x9200u)
        return (uint16_t)(a->flash[pc + 2] | (a->flash[pc + 3] << 8));
    return 0;
}

static void on_tick_pending(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    avr_t *a = param;
    if (value)
        last_match = a->cycle;
}

static void traced_run(avr_t *a)
{
    uint32_t pc0 = a->pc;
    uint64_t c0 = a->cycle;
    int ran = a->state == cpu_Running;
    int depth0 = a->interrupts.running_ptr;
    uint16_t sp0 = sp_now(a);
    uint16_t wr = ran ? written_addr(a, pc0) : 0;

    real_run(a);

    uint64_t dc = a->cycle - c0;
    int depth1 = a->interrupts.running_ptr;
    uint16_t sp = sp_now(a);
    if (sp < min_sp && sp > 0x100) {   /* 0: before the C start-up sets SP */
        min_sp = sp;
        min_sp_pc = a->pc;
    }

    /* SP as the instruction left it: an interrupt serviced after it pushed 2 bytes */
    uint16_t sp_inst = depth1 > depth0 ? (uint16_t)(sp + 2u) : sp;
    int in_tick = tick_depth && depth0 == tick_depth;
    if (in_tick && ran) {
        cur.own += (uint32_t)dc;
        if (pc0 < flash_size)
            profile[pc0] += dc;
        /* function entry: its first instruction; the CALL just before counts too */
        if (!func_active && pc0 == func_addr) {
            func_active = 1;
            func_sp = sp0;
            cur.func += last_dc;
        }
        if (func_active)
            cur.func += (uint32_t)dc;
        int in_law = law_map && pc0 < flash_size && law_map[pc0];
        if (in_law || law_call) {
            cur.law += (uint32_t)dc;
            if (law_call && sp_inst == law_call_sp)
                law_call = 0;          /* back from the routine the law called */
            else if (in_law && !law_call && sp_inst == (uint16_t)(sp0 - 2u) &&
                     !(depth1 == depth0 && a->pc < flash_size && law_map[a->pc])) {
                law_call = 1;          /* a CALL out of the law (e.g. a float routine) */
                law_call_sp = sp0;
            }
        }
        if (wr == trace_regs.ocr1al && !cur.ocra)
            cur.ocra = c0;
        else if (wr == trace_regs.ocr1bl && !cur.ocrb)
            cur.ocrb = c0;
        else if (wr == trace_regs.tccr1a)
            cur.tccr = c0;
        if (func_active && sp_inst == (uint16_t)(func_sp + 2u))
            func_active = 0;   /* its RET (ATmega128: 2-byte return address) */
        last_dc = (uint32_t)dc;
    }
    if (ran && (wr == trace_regs.tccr1b || wr == trace_regs.tcnt1l || wr == trace_regs.tcnt1h)) {
        timer1_start = c0;             /* the last (re)start of Timer1's count */
        if (n_recs || tick_depth)
            timer1_restarts++;         /* after the first tick: the phase moved */
    }
    if (!in_tick && ran && (wr == trace_regs.ocr1al || wr == trace_regs.ocr1bl ||
                       wr == trace_regs.tccr1a) && !tick_depth) {
        outside_writes++;
    }

    if (in_tick && depth1 < depth0) {          /* the tick's RETI */
        cur.exit = a->cycle;
        if (n_recs == cap_recs) {
            cap_recs = cap_recs ? 2 * cap_recs : 16384;
            recs = realloc(recs, cap_recs * sizeof *recs);
            if (!recs)
                fail("out of memory");
        }
        recs[n_recs++] = cur;
        tick_depth = 0;
        func_active = 0;
        law_call = 0;
    } else if (depth1 > depth0) {              /* an interrupt was serviced */
        avr_int_vector_t *v = a->interrupts.running[depth1 - 1];
        if (v->vector == trace_regs.tick_vector && !tick_depth) {
            memset(&cur, 0, sizeof cur);
            cur.match = last_match;
            cur.entry = a->cycle;
            tick_depth = depth1;
        } else if (tick_depth) {
            if (depth0 == tick_depth) {
                cur.nested++;
                preempt_by[v->vector & 63]++;
            }
            if (v->vector == trace_regs.tick_vector)
                ticks_in_ticks++;
        }
    }
}

static void write_records(void)
{
    if (!out)
        return;
    for (size_t i = 0; i < n_recs; i++) {
        const struct tick_rec *r = &recs[i];
        fprintf(out, "T %llu %llu %llu %u %u %u %llu %llu %llu %u\n",
                (unsigned long long)r->match, (unsigned long long)r->entry,
                (unsigned long long)r->exit, r->own, r->func, r->law,
                (unsigned long long)r->ocra, (unsigned long long)r->ocrb,
                (unsigned long long)r->tccr, r->nested);
    }
    for (uint32_t pc = 0; pc < flash_size; pc++)
        if (profile[pc])
            fprintf(out, "H %u %llu\n", pc, (unsigned long long)profile[pc]);
    for (unsigned v = 0; v < 64; v++)
        if (preempt_by[v])
            fprintf(out, "V %u %u\n", v, preempt_by[v]);
    fprintf(out, "S %u\nP %u\nR %u\nW %u\nN %u\nB %llu\nX %u\n", min_sp, min_sp_pc,
            trace_regs.ramend, outside_writes, ticks_in_ticks, (unsigned long long)timer1_start,
            timer1_restarts);
    if (fclose(out) != 0)
        fprintf(stderr, "hil_trace: writing the records failed: %s\n", strerror(errno));
    out = NULL;
}

static void read_config(const char *path, avr_t *avr)
{
    FILE *f = fopen(path, "r");
    if (!f)
        fail("cannot open the GYROCART_TRACE config");
    char line[512];
    flash_size = avr->flashend + 1u;
    while (fgets(line, sizeof line, f)) {
        char key[16], arg[480];
        long lo, hi;
        if (sscanf(line, "%15s", key) != 1)
            continue;
        if (strcmp(key, "out") == 0 && sscanf(line, "%*s %479s", arg) == 1) {
            out = fopen(arg, "w");
            if (!out)
                fail("cannot create the output file");
        } else if (strcmp(key, "func") == 0 && sscanf(line, "%*s %li", &lo) == 1 && lo >= 0) {
            func_addr = (uint32_t)lo;
        } else if (strcmp(key, "law") == 0 && sscanf(line, "%*s %li %li", &lo, &hi) == 2) {
            if (lo < 0 || lo >= hi || (unsigned long)hi > flash_size)
                fail("law range outside the flash");
            if (!law_map && !(law_map = calloc(flash_size, 1)))
                fail("out of memory");
            memset(law_map + lo, 1, hi - lo);
        } else {
            fail("bad config line");
        }
    }
    fclose(f);
    if (!out)
        fail("config has no 'out' line");
}

int __wrap_avr_load_firmware(avr_t *avr, elf_firmware_t *firmware)
{
    int r = __real_avr_load_firmware(avr, firmware);
    const char *cfg = getenv("GYROCART_TRACE");
    if (!cfg || !*cfg)
        return r;
    read_config(cfg, avr);
    if (!(profile = calloc(flash_size, sizeof *profile)))
        fail("out of memory");
    avr_irq_t *irq = avr_get_interrupt_irq(avr, trace_regs.tick_vector);
    if (!irq)
        fail("no interrupt IRQ for the tick vector");
    avr_irq_register_notify(irq + AVR_INT_IRQ_PENDING, on_tick_pending, avr);
    real_run = avr->run;
    avr->run = traced_run;
    atexit(write_records);
    return r;
}
