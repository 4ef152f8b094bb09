#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "profile.h"

#define FLASH_WORDS  65536u
#define TICK_VECTOR  (15u * 4u)    /* TIMER0_COMP on the mega128: 2-word vector entries */
#define VECTORS_END  (35u * 4u)    /* bytes of the vector table */
#define MAX_DEPTH    64

struct frame { uint32_t callee; uint16_t sp; };

static FILE *out;
static uint64_t *self_cyc, *incl_cyc;
static struct frame stack[MAX_DEPTH];
static int depth, tick_frames;
static uint64_t ticks;
/* When the motor outputs change within the tick: offsets (cycles from the
 * tick's vector entry) of the instructions that write TCCR1A (OUT 0x2F),
 * the commit of motors.c, as a histogram of distinct values. */
#define MAX_OFFSETS 64
static avr_cycle_count_t tick_entry;
static uint32_t off_val[MAX_OFFSETS];
static uint64_t off_n[MAX_OFFSETS];
static int n_off, off_overflow;

static void note_offset(uint32_t off)
{
    for (int i = 0; i < n_off; i++)
        if (off_val[i] == off) {
            off_n[i]++;
            return;
        }
    if (n_off == MAX_OFFSETS) {
        off_overflow = 1;
        return;
    }
    off_val[n_off] = off;
    off_n[n_off++] = 1;
}

/* OUT A, r: 1011 1AAr rrrr AAAA */
static int writes_tccr1a(const avr_t *avr, uint32_t pc)
{
    uint16_t op = (uint16_t)(avr->flash[pc] | (avr->flash[pc + 1] << 8));
    return (op & 0xF800u) == 0xB800u && (((op >> 5) & 0x30u) | (op & 0x0Fu)) == 0x2Fu;
}

static uint16_t sp_of(const avr_t *avr)
{
    return (uint16_t)(avr->data[0x5D] | (avr->data[0x5E] << 8));
}

static void dump(void)
{
    fprintf(out, "ticks %llu\n", (unsigned long long)ticks);
    for (int i = 0; i < n_off; i++)
        fprintf(out, "tccr1a %u %llu\n", off_val[i], (unsigned long long)off_n[i]);
    if (off_overflow)
        fprintf(out, "tccr1a-overflow 1\n");
    for (uint32_t i = 0; i < FLASH_WORDS; i++)
        if (self_cyc[i])
            fprintf(out, "self %u %llu\n", 2u * i, (unsigned long long)self_cyc[i]);
    for (uint32_t i = 0; i < FLASH_WORDS; i++)
        if (incl_cyc[i])
            fprintf(out, "incl %u %llu\n", 2u * i, (unsigned long long)incl_cyc[i]);
    fclose(out);
}

void profile_open(const char *path)
{
    out = fopen(path, "w");
    self_cyc = calloc(FLASH_WORDS, sizeof *self_cyc);
    incl_cyc = calloc(FLASH_WORDS, sizeof *incl_cyc);
    if (!out || !self_cyc || !incl_cyc) {
        fprintf(stderr, "gyrocart-hil: --profile %s: cannot open or allocate\n", path);
        exit(2);
    }
    atexit(dump);
}

int profile_on(void)
{
    return out != NULL;
}

void profile_run(avr_t *avr)
{
    if (!out) {
        avr_run(avr);
        return;
    }
    uint32_t pc0 = avr->pc;
    uint16_t sp0 = sp_of(avr);
    avr_cycle_count_t c0 = avr->cycle;
    if (tick_frames && writes_tccr1a(avr, pc0))
        note_offset((uint32_t)(c0 - tick_entry));
    avr_run(avr);
    uint64_t dc = avr->cycle - c0;
    uint32_t pc = avr->pc;
    uint16_t sp = sp_of(avr);

    if (tick_frames) {
        /* inclusive: the tick's frame and what it called (or what interrupted
         * it), not the main-loop frames the tick itself interrupted */
        int i = 0;
        while (stack[i].callee != TICK_VECTOR)
            i++;
        self_cyc[(pc0 >> 1) % FLASH_WORDS] += dc;
        for (; i < depth; i++)
            incl_cyc[(stack[i].callee >> 1) % FLASH_WORDS] += dc;
    }
    if (pc == 0) {                      /* reset */
        depth = tick_frames = 0;
        return;
    }
    while (depth && sp > stack[depth - 1].sp) {
        depth--;
        if (stack[depth].callee == TICK_VECTOR)
            tick_frames--;
    }
    /* An interrupt entry (into the vector table, serviced after the instruction,
     * so SP may have moved by more than the return address) or a call. */
    int irq = pc < VECTORS_END && pc0 >= VECTORS_END;
    int call = sp == (uint16_t)(sp0 - 2u) && pc != pc0 + 2u;
    if ((irq || call) && depth < MAX_DEPTH) {
        stack[depth].callee = pc;
        stack[depth].sp = sp;
        depth++;
        if (pc == TICK_VECTOR) {
            tick_frames++;
            ticks++;
            tick_entry = avr->cycle;
        }
    }
}
