/* vectors_host.c - the workload of vectors.h on the host, bytes to stdout
 * in the format of simavr_cycles ("D byte"). */
#include <stdio.h>

#define EMIT16(v) do { uint16_t e_ = (uint16_t)(v); printf("D %u\nD %u\n", e_ & 0xFFu, e_ >> 8); } while (0)
#include "vectors.h"

int main(void)
{
    run_vectors(VEC_LAW, VEC_TICKS);
    return 0;
}
