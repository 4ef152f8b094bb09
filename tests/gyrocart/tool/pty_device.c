/*
 * pty_device.c - a stand-in cart for the host tool's tests: the FIRMWARE'S
 * OWN protocol code (firmware/logic: frame.c, proto.c, params.c, storage.c,
 * compiled for the host) behind a pseudo-terminal, in real time.
 *
 * It is NOT the firmware: no AVR, no UART driver, no control loop, no plant.
 * The control side is a small fake (arm/disarm states, synthetic telemetry)
 * and the EEPROM is an array in memory (writes take 9 ticks, like 8.5 ms).
 * What it does prove is that the host tool and the firmware's dispatcher
 * understand each other over a real tty with pyserial.  End-to-end tests
 * against the simulated firmware (`gyrocart sim --pty`) are separate.
 *
 * Usage: pty_device [options]; prints the slave path on stdout, then runs
 * 1000 ticks per second until killed (SIGTERM) or stdin closes.
 *   --version TEXT     fw_version in HELLO (default "hostdev-1")
 *   --state N          the fake control side's state after each boot (default 0, INIT;
 *                      3 = BALANCING, for the tools that need a balancing cart)
 *   --arm-state N      the state an ARM leads to (default 1, SPINUP; 3 = BALANCING)
 *   --build-id HEX     build_id in HELLO (default 0x0D15EA5E)
 *   --reset-on TYPE    on the first request of TYPE (hex), restart: drop
 *                      everything, be silent for --silent-ms, then boot
 *                      afresh (uptime 0, parameters from the EEPROM)
 *   --reset-after-ms MS  restart once, MS after start-up (e.g. mid-stream)
 *   --count-resets     count the restarts in STATUS resets_ext (as a firmware
 *                      keeping reset counters would); default: uptime only
 *   --drop-boot        swallow the BOOT frame on the wire (the host must then
 *                      see the restart from STATUS)
 *   --silent-ms MS     default 150 (longer than one reply timeout)
 *   --die-on TYPE      on the first request of TYPE, go silent for good
 *   --drop-replies N   swallow the first N reply frames (host must resend)
 *   --drop-type TYPE   ... only replies to requests of TYPE (hex)
 *   --drop-telem K     swallow every K-th telemetry frame on the "wire"
 *   --tick-us US       wall time of one tick (default 1000): a cart that runs
 *                      slower or faster than real time, as `sim --pty --speed`
 * Events (arm calls, resets, dropped frames - a telemetry frame with its seq -,
 * telemetry period changes) are written to stderr, one per line.
 */
#define _DEFAULT_SOURCE     /* cfmakeraw, posix_openpt, nanosleep */
#define _XOPEN_SOURCE 600
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "fake_hal.h"
#include "fake_proto_ops.h"
#include "logic/frame.h"
#include "logic/params.h"
#include "logic/proto.h"
#include "logic/storage.h"

#define TX_RING 128u        /* as the firmware's suggested ring sizes */
#define RX_RING 64u
#define BYTES_PER_TICK 25u  /* 250000 baud, 10 bits a byte, 1 ms tick */

static int master = -1;
/* The link's rings (RX_RING, TX_RING), the EEPROM and the tick count: fake_hal's;
 * the dispatcher's operations and the control side: fake_proto_ops's. */
static int opt_tick_us = 1000;   /* wall time of one tick: a cart slower or faster than real time */
static int opt_state;                   /* --state: the state after boot */
static int opt_arm_state = 1;           /* --arm-state: the state after an ARM */
static uint16_t overruns;
static volatile sig_atomic_t stop;

static const char *opt_version = "hostdev-1";
static uint32_t opt_build = 0x0D15EA5Eu;
static int opt_reset_on = -1, opt_die_on = -1, opt_silent_ms = 150, opt_reset_after = -1;
static int opt_drop_replies, opt_drop_telem, opt_count_resets, opt_drop_type = -1, opt_drop_boot;
static uint16_t restarts;               /* survives boot(): a counter kept across resets */

/* ---- the control side: fake_proto_ops's fake_app, with these channels ---------- */
static void telemetry_channels(struct msg_telemetry *t)
{
    /* Synthetic, deterministic channels: a slow triangle, nothing physical. */
    int32_t tri = (int32_t)(t->tick % 2000u);
    tri = tri < 1000 ? tri : 2000 - tri;
    t->phi = (int16_t)(tri / 10 - 50);
    t->alpha = (int16_t)(tri - 500);
    t->command = (int16_t)(t->state ? tri / 4 : 0);
    t->wheel_rpm = (int16_t)(t->state ? 5000 : 0);
    t->cycles = 1000;
}

/* ---- the "wire" ---------------------------------------------------------------- */
static struct frame_rx shadow_in;       /* watches requests for --reset-on/--die-on */
static struct frame_rx shadow_out;      /* splits our output into frames to drop some */
static unsigned telem_count;

static void boot(void)
{
    fake_hal.rx_head = fake_hal.rx_tail = 0;
    fake_hal.tx_n = 0;
    fake_hal.ticks = 0;                 /* uptime 0 (the EEPROM's write in progress goes on) */
    fake_app_reset();
    fake_app.log_requests = 1;
    fake_app.state = (uint8_t)opt_state;
    fake_app.arm_to = (uint8_t)opt_arm_state;
    fake_app.disarm_to = 0;
    fake_app.telemetry = telemetry_channels;
    fake_app.status.reset_cause = 0x01;
    fake_app.status.uart_overruns = overruns;
    fake_app.status.resets[0] = 1;
    fake_app.status.resets[1] = opt_count_resets ? restarts : 0;
    fake_app.status.stack_free = 1234;
    fake_app.identity.build_id = opt_build;
    snprintf(fake_app.identity.version, sizeof fake_app.identity.version, "%s", opt_version);
    snprintf(fake_app.identity.mcu, sizeof fake_app.identity.mcu, "host");
    frame_rx_init(&shadow_in);
    frame_rx_init(&shadow_out);
    fake_app_boot();
}

static int64_t now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static void sleep_ms(int ms)
{
    int64_t end = now_ns() + (int64_t)ms * 1000000;
    uint8_t junk[256];
    while (now_ns() < end && !stop) {
        struct pollfd p = {master, POLLIN, 0};
        poll(&p, 1, 1);
        while (read(master, junk, sizeof junk) > 0)   /* a silent device hears nothing */
            ;
    }
}

/* Bytes from the host, at most one tick's worth; returns 1 to restart. */
static int receive(void)
{
    uint8_t buf[BYTES_PER_TICK];
    ssize_t n = read(master, buf, sizeof buf);
    for (ssize_t i = 0; i < n; i++) {
        frame_rx_feed(&shadow_in, buf[i]);
        while (shadow_in.ready) {
            int type = frame_rx_type(&shadow_in);
            frame_rx_release(&shadow_in);
            if (type == opt_die_on) {
                fprintf(stderr, "die\n");
                for (;;) {
                    sleep_ms(100);
                    if (stop)
                        exit(0);
                }
            }
            if (type == opt_reset_on) {
                opt_reset_on = -1;
                fprintf(stderr, "reset\n");
                return 1;
            }
        }
        if (!fake_hal_rx(&buf[i], 1))
            fake_app.status.uart_overruns = ++overruns;     /* the receive ring is full */
    }
    return 0;
}

/* Move what the dispatcher queued to the pty, dropping frames on request. */
static void transmit(void)
{
    uint8_t txr[BYTES_PER_TICK];
    size_t n = fake_hal_tx_take(txr, sizeof txr);
    static uint8_t out[FRAME_MAX * 4];
    static unsigned out_n;
    for (size_t i = 0; i < n; i++) {
        frame_rx_feed(&shadow_out, txr[i]);
        while (shadow_out.ready) {
            uint8_t len = (uint8_t)(frame_rx_len(&shadow_out) + FRAME_OVERHEAD);
            int type = frame_rx_type(&shadow_out);
            int drop = 0;
            if (type == MSG_TELEMETRY)
                drop = opt_drop_telem && ++telem_count % (unsigned)opt_drop_telem == 0;
            else if (type == MSG_BOOT)
                drop = opt_drop_boot;
            else if (opt_drop_replies > 0 && (opt_drop_type < 0 || type == (opt_drop_type | (int)MSG_REPLY)))
                drop = opt_drop_replies-- > 0;
            if (drop && type == MSG_TELEMETRY)     /* with its frame counter (payload u16 at 0) */
                fprintf(stderr, "dropped %02x seq %u\n", type,
                        (unsigned)(frame_rx_payload(&shadow_out)[0] | frame_rx_payload(&shadow_out)[1] << 8));
            else if (drop)
                fprintf(stderr, "dropped %02x\n", type);
            else if (out_n + len <= sizeof out) {
                memcpy(out + out_n, shadow_out.buf, len);
                out_n += len;
            }
            frame_rx_release(&shadow_out);
        }
    }
    if (out_n) {
        ssize_t w = write(master, out, out_n);
        /* Nobody reading (full pty buffer): the bytes are lost, as on a wire. */
        (void)w;
        out_n = 0;
    }
}

static void on_term(int sig) { (void)sig; stop = 1; }

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : "0";
        if (!strcmp(a, "--version")) { opt_version = v; i++; }
        else if (!strcmp(a, "--state")) { opt_state = atoi(v); i++; }
        else if (!strcmp(a, "--arm-state")) { opt_arm_state = atoi(v); i++; }
        else if (!strcmp(a, "--build-id")) { opt_build = (uint32_t)strtoul(v, 0, 16); i++; }
        else if (!strcmp(a, "--reset-on")) { opt_reset_on = (int)strtol(v, 0, 16); i++; }
        else if (!strcmp(a, "--die-on")) { opt_die_on = (int)strtol(v, 0, 16); i++; }
        else if (!strcmp(a, "--silent-ms")) { opt_silent_ms = atoi(v); i++; }
        else if (!strcmp(a, "--count-resets")) opt_count_resets = 1;
        else if (!strcmp(a, "--drop-boot")) opt_drop_boot = 1;
        else if (!strcmp(a, "--reset-after-ms")) { opt_reset_after = atoi(v); i++; }
        else if (!strcmp(a, "--drop-replies")) { opt_drop_replies = atoi(v); i++; }
        else if (!strcmp(a, "--drop-type")) { opt_drop_type = (int)strtol(v, 0, 16); i++; }
        else if (!strcmp(a, "--drop-telem")) { opt_drop_telem = atoi(v); i++; }
        else if (!strcmp(a, "--tick-us")) { opt_tick_us = atoi(v); i++; }
        else { fprintf(stderr, "pty_device: unknown option %s\n", a); return 2; }
    }
    master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) || unlockpt(master)) {
        perror("pty_device: posix_openpt");
        return 1;
    }
    struct termios t;
    if (tcgetattr(master, &t) == 0) {
        cfmakeraw(&t);
        tcsetattr(master, TCSANOW, &t);
    }
    fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
    signal(SIGTERM, on_term);
    signal(SIGINT, on_term);
    fake_hal_reset();
    fake_hal.rx_cap = RX_RING;
    fake_hal.tx_cap = TX_RING;
    fake_hal.tx_room = 255;          /* the free space is the ring's */
    fake_hal.ee_write_ticks = 9;     /* ticks a byte write takes (8.5 ms) */
    boot();
    printf("%s\n", ptsname(master));
    fflush(stdout);

    int64_t next = now_ns();
    while (!stop) {
        next += (int64_t)opt_tick_us * 1000;
        int64_t wait = next - now_ns();
        if (wait > 0) {
            struct timespec ts = {0, (long)wait};
            nanosleep(&ts, 0);
        }
        int restart = receive();
        if (opt_reset_after >= 0 && fake_hal.ticks >= (uint32_t)opt_reset_after) {
            opt_reset_after = -1;
            fprintf(stderr, "reset\n");
            restart = 1;
        }
        if (restart) {
            restarts++;
            sleep_ms(opt_silent_ms);
            boot();
            next = now_ns();
            continue;
        }
        params_commit_pending();   /* the control interrupt's first job */
        fake_hal_tick();
        proto_poll(fake_hal.ticks);
        transmit();
        static uint16_t period;
        if (proto_telem_period() != period) {
            period = proto_telem_period();
            fprintf(stderr, "telem_period %u\n", period);
        }
    }
    return 0;
}
