#include <avr/pgmspace.h>

#include "identity.h"
#include "version.h"

/* Kept by the linker (-Wl,-u,fw_identity) even before anything reads it. */
const struct fw_identity fw_identity PROGMEM = {
    FW_IDENTITY_MAGIC,
    FW_BUILD_ID,
    FW_VERSION,
};
