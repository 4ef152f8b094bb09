/*
 * bench_control.c - AVR program that times the tick-path functions of the
 * control modules under simavr (run by tests/test_control_cycles.py through
 * simavr_cycles.c).  Before and after each call it writes a marker to PORTG;
 * the harness records the CPU cycle of every PORTG write.  Inputs come from
 * volatile variables so nothing is folded at compile time.  Afterwards it
 * runs the workload of vectors.h and writes its results to PORTF, to be
 * compared byte for byte with the host build (vectors_host.c).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "logic/angles.h"
#include "logic/control.h"
#include "logic/flywheel.h"
#include "logic/supervisor.h"

#define MARK(k) (PORTG = (uint8_t)(k))
#define EMIT16(v) do { uint16_t e_ = (uint16_t)(v); PORTF = (uint8_t)e_; PORTF = (uint8_t)(e_ >> 8); } while (0)
#include "vectors.h"

volatile int16_t v_phi[4] = {-300, 17, 299, -32768};
volatile int16_t v_alpha[4] = {30000, -412, 5, 32767};
volatile int16_t v_raw[4] = {123, -32000, 32000, 7};

static struct ctl_config ccfg;
static struct ctl_config ocfg_tick;   /* the same law with the observer on */
static struct ctl_state cst;
static struct fric_config fcomp;
static struct fric_state fst;
static struct obs_config ocfg;
static struct obs_state ost;
static struct ctl_output cout;
static struct sup_config scfg;
static struct supervisor sup;
static struct sup_output sout;
static struct fw_config fcfg;
static struct flywheel fw;
static struct angle_config acfg;
static struct tilt tilt;

volatile int16_t sink;

int main(void)
{
    /* extreme-ish gains: the multiply routines do not depend on values on
     * the AVR, but keep the saturation branches live */
    control_configure(&ccfg, -32768, 32767, 32767, -32768, 799, 40, 799, -1);
    supervisor_configure(&scfg, 300, 1000, 10, 4000);
    flywheel_configure(&fcfg, 100, 1, 5000, 800, 64, 32, 700, 1, 300, 2000);
    angles_configure(&acfg, -1, 5, -1);
    tilt_init(&tilt, 0);
    tilt_index(&tilt, &acfg, 3, 0);
    struct ctl_input in = {0, 0};
    control_reset(&cst, &in);
    ocfg_tick = ccfg;
    observer_configure(&ocfg_tick.fric.obs, 160, 7226, 71, 3017, 12784);
    friction_configure(&fcomp, 4095, 8191, 32767, 12784, 3);   /* band of 512 rate steps */
    friction_restart(&fst);
    observer_configure(&ocfg, 160, 7226, 71, 3017, 12784);
    observer_restart(&ost);
    supervisor_boot(&sup, SUP_BALANCING, 0, 0);
    flywheel_init(&fw, 0);

    MARK(0);
    MARK(1);   /* 0 -> 1: marker overhead */
    MARK(2);
    __builtin_avr_delay_cycles(100);
    MARK(3);   /* 2 -> 3: 100 cycles, a check of the harness */
    for (uint8_t i = 0; i < 4; i++) {
        uint8_t s;
        int16_t p = v_phi[i], a = v_alpha[i];
        MARK(10);
        sink = control_law(&ccfg, p, a, (int16_t)(p * 3), (int16_t)(a >> 1), &s);
        MARK(11);
        in.phi = p;
        in.alpha = a;
        MARK(20);
        control_tick(&ccfg, &cst, &in, &cout);
        MARK(21);
        MARK(90);
        control_tick(&ocfg_tick, &cst, &in, &cout);
        MARK(91);
        MARK(70);
        sink = (int16_t)friction_step(&fcomp, &fst, (int16_t)(p >> 6));
        MARK(71);
        MARK(80);
        observer_step(&ocfg, &ost, ccfg.rate_a, (int16_t)(a >> 4), (int16_t)(p >> 4), (int16_t)(p >> 8));
        MARK(81);
        MARK(60);
        sink = rate_update(&cst.phi_f, ccfg.rate_a, p);
        MARK(61);
        MARK(30);
        sink = tilt_phi(&tilt, &acfg, v_raw[i]);
        sink = gimbal_alpha(&acfg, v_raw[i], 0);
        MARK(31);
        struct sup_input si = {(int16_t)(p >> 4), (int16_t)(a >> 6), 1, 0, 0, 0, 0, 5000, 1, 0, 0};
        MARK(40);
        supervisor_step(&sup, &scfg, &si, &sout);
        MARK(41);
    }
    /* the flywheel over two blocks: every phase, incl. measurement and PI */
    int16_t c = 0;
    for (uint8_t t = 0; t < 2 * FW_PERIOD * FW_NRING; t++) {
        c = (int16_t)(c + 8 + (t & 1));
        MARK(50);
        sink = flywheel_tick(&fw, &fcfg, c, 1);
        MARK(51);
    }
    MARK(254);
    run_vectors(VEC_LAW, VEC_TICKS);
    MARK(255);
    cli();
    sleep_mode();
    for (;;) {
    }
}
