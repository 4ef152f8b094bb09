/*
 * hil_lib.h - the HIL harness as a shared library (hil/build/libgyrocart-hil.so),
 * loaded in-process by gyrocart.hil.inproc through ctypes: the same harness as
 * the gyrocart-hil program, speaking the same wire format (hil_proto.h) through
 * memory instead of pipes.  The harness keeps its state in the library's own
 * globals: one harness per loaded copy of the library.
 *
 * Every call returns -1 after an error (the harness's message: hil_lib_error());
 * the instance is then finished, as the program would have exited, with its
 * EEPROM image saved.
 */
#ifndef GYROCART_HIL_LIB_H
#define GYROCART_HIL_LIB_H

#include <stddef.h>
#include <stdint.h>

/* The library is built with -fvisibility=hidden: these are all it exports. */
#define HIL_API __attribute__((visibility("default")))

/* Start the harness with the program's options (argv[0] is ignored); *hello
 * points to its hello (struct hil_hello) until the next call. */
HIL_API int hil_lib_open(int argc, char **argv, const uint8_t **hello, size_t *hello_len);

/* One request (a STEP or QUIT, as on the program's stdin); *reply points to
 * its reply until the next call.  1 after QUIT, else 0. */
HIL_API int hil_lib_step(const uint8_t *req, size_t len, const uint8_t **reply, size_t *reply_len);

/* The message of the error that ended the instance. */
HIL_API const char *hil_lib_error(void);

/* Save the EEPROM image (as QUIT does) and free the simulated MCU. */
HIL_API int hil_lib_close(void);

#endif
