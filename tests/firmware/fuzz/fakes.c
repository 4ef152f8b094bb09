/* fakes.c - see fakes.h. */
#include <string.h>

#include "fakes.h"

void fakes_reset(void)
{
    fake_hal_reset();
    fake_app_reset();
    /* the control state machine, reduced: INIT -> SPINUP -> READY -> BALANCING,
     * DISARM back to INIT */
    fake_app.arm_to = FAKE_ARM_STEP;
    fake_app.identity.build_id = 1;
    strcpy(fake_app.identity.version, "fuzz");
    strcpy(fake_app.identity.mcu, "atmega128");
}
