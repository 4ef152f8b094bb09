/*
 * hil_proto.c - the lockstep protocol (hil_proto.h, docs/hil.md): requests on
 * stdin and replies on stdout, or in library mode one request in memory and
 * a reply in a growing buffer (hil_lib.h).
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hil_parts.h"
#include "hil_proto.h"

struct watch watches[64];
unsigned n_watch;
uint32_t watch_len;

static const uint8_t *lib_in;
static size_t lib_in_len, lib_in_pos;
static uint8_t *lib_out;
static size_t lib_out_len, lib_out_cap;

void lib_io(const uint8_t *in, size_t len)
{
    lib_in = in;
    lib_in_len = len;
    lib_in_pos = 0;
    lib_out_len = 0;
}

size_t lib_io_left(void)
{
    return lib_in_len - lib_in_pos;
}

const uint8_t *lib_out_buf(size_t *len)
{
    *len = lib_out_len;
    return lib_out;
}

static size_t in_read(void *buf, size_t n)
{
    if (!lib_mode)
        return fread(buf, 1, n, stdin);
    size_t k = lib_in_len - lib_in_pos;
    if (k > n)
        k = n;
    memcpy(buf, lib_in + lib_in_pos, k);
    lib_in_pos += k;
    return k;
}

static int in_eof(void)
{
    return lib_mode ? lib_in_pos >= lib_in_len : feof(stdin);
}

static void read_exact(void *buf, size_t n, const char *what)
{
    if (n && in_read(buf, n) != n)
        die("%s: %s", what, in_eof() ? "end of input" : strerror(errno));
}

static void write_exact(const void *buf, size_t n)
{
    if (lib_mode) {
        if (lib_out_len + n > lib_out_cap) {
            size_t cap = 2 * (lib_out_len + n) + 256;
            uint8_t *p = realloc(lib_out, cap);
            if (!p)
                die("out of memory");
            lib_out = p;
            lib_out_cap = cap;
        }
        memcpy(lib_out + lib_out_len, buf, n);
        lib_out_len += n;
        return;
    }
    if (n && fwrite(buf, 1, n, stdout) != n)
        die("writing the reply: %s", strerror(errno));
}

static void out_flush(void)
{
    if (!lib_mode)
        fflush(stdout);
}

static struct hil_sample *samples;
static size_t samples_cap;
static struct hil_uart_byte *ubytes;
static size_t ubytes_cap;
static struct hil_poke *pokes;
static size_t pokes_cap;

static void *grow(void *p, size_t *cap, size_t n, size_t size)
{
    if (n <= *cap)
        return p;
    p = realloc(p, n * size);
    if (!p)
        die("out of memory");
    *cap = n;
    return p;
}

static void send_reply(uint64_t start)
{
    struct hil_step_out o;
    hil_step_result(&o, start);
    write_exact(&o, sizeof o);
    for (size_t i = 0; i < uout_n; i++) {
        struct hil_uart_byte b = { (uint32_t)(uout[i].cycle - start), uout[i].b };
        write_exact(&b, sizeof b);
    }
    uart_out_clear();
    for (unsigned i = 0; i < n_watch; i++)
        write_exact(avr->data + watches[i].addr, watches[i].len);
    out_flush();
}

void send_hello(void)
{
    struct hil_hello h = { "GCH1", HIL_PROTO_VERSION, F_CPU, (uint16_t)watch_len, 0 };
    write_exact(&h, sizeof h);
    out_flush();
}

int lockstep_one(void)
{
    struct hil_step_hdr hd;
    size_t got = in_read(&hd, sizeof hd);
    if (got == 0 && in_eof())
        return 1;                                 /* controller went away: save and end */
    if (got != sizeof hd)
        die("truncated request header");
    if (memcmp(hd.magic, "QUIT", 4) == 0)
        return 1;
    if (memcmp(hd.magic, "STEP", 4) != 0)
        die("bad request magic %02x %02x %02x %02x", hd.magic[0], hd.magic[1], hd.magic[2], hd.magic[3]);
    if (hd.cycles == 0 || hd.cycles > HIL_MAX_STEP)
        die("step of %u cycles (1 .. %u)", hd.cycles, HIL_MAX_STEP);

    /* Read and check the whole request before applying any of it. */
    unsigned ns = (unsigned)hd.n_tilt + hd.n_gimbal + hd.n_wheel;
    samples = grow(samples, &samples_cap, ns ? ns : 1, sizeof *samples);
    read_exact(samples, ns * sizeof *samples, "encoder samples");
    ubytes = grow(ubytes, &ubytes_cap, hd.n_uart ? hd.n_uart : 1, sizeof *ubytes);
    read_exact(ubytes, hd.n_uart * sizeof *ubytes, "UART bytes");
    pokes = grow(pokes, &pokes_cap, hd.n_poke ? hd.n_poke : 1, sizeof *pokes);
    read_exact(pokes, hd.n_poke * sizeof *pokes, "pokes");
    for (unsigned i = 0; i < hd.n_uart; i++)
        if (ubytes[i].offset > hd.cycles || (i && ubytes[i].offset < ubytes[i - 1].offset))
            die("UART byte %u: offset %u out of order or beyond the step", i, ubytes[i].offset);
    for (unsigned i = 0; i < hd.n_poke; i++)
        if (pokes[i].addr < 0x20 || pokes[i].addr > avr->ramend)
            die("poke %u: address 0x%x outside I/O and SRAM", i, pokes[i].addr);

    uint64_t start = ls.nominal;
    struct step_in in = {
        .cycles = hd.cycles, .adc_mv = { hd.adc_mv[0], hd.adc_mv[1] }, .levels = hd.levels,
        .samples = samples, .counts = { hd.n_tilt, hd.n_gimbal, hd.n_wheel },
        .uart = ubytes, .n_uart = hd.n_uart, .pokes = pokes, .n_poke = hd.n_poke,
    };
    hil_step(&in);
    send_reply(start);
    return 0;
}
