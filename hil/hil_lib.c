/*
 * hil_lib.c - the library API (hil_lib.h): the program's setup and lockstep
 * exchange, with die() returning here (longjmp) instead of exiting.
 */
#include <setjmp.h>
#include <stdio.h>

#include "hil_lib.h"
#include "hil_parts.h"

static int lib_broken;

int lib_check(void)
{
    if (lib_broken || !avr) {
        snprintf(lib_err, sizeof lib_err, "the harness stopped earlier");
        return -1;
    }
    return 0;
}

void lib_mark_broken(void)
{
    lib_broken = 1;
}

int hil_lib_open(int argc, char **argv, const uint8_t **hello, size_t *hello_len)
{
    lib_mode = 1;
    lib_io(NULL, 0);
    if (setjmp(lib_jmp)) {
        lib_broken = 1;
        return -1;
    }
    setup(argc, argv);
    if (opt.free_run > 0)
        die("--free-run: not in-process");
    send_hello();
    *hello = lib_out_buf(hello_len);
    return 0;
}

int hil_lib_step(const uint8_t *req, size_t len, const uint8_t **reply, size_t *reply_len)
{
    if (lib_check() != 0)
        return -1;
    lib_io(req, len);
    if (setjmp(lib_jmp)) {
        lib_broken = 1;
        return -1;
    }
    int end = lockstep_one();
    if (!end && lib_io_left())
        die("%zu bytes after the request", lib_io_left());
    *reply = lib_out_buf(reply_len);
    return end;
}

const char *hil_lib_error(void)
{
    return lib_err;
}

int hil_lib_close(void)
{
    if (lib_broken || !avr)
        return lib_broken ? -1 : 0;
    if (setjmp(lib_jmp)) {
        lib_broken = 1;
        return -1;
    }
    eeprom_save();
    avr_terminate(avr);
    avr = NULL;
    return 0;
}
