#include "logic/quadrature.h"

#define X QUAD_ILLEGAL

/* Indexed by (prev << 2) | cur. */
static const int8_t quad_table[16] = {
    /* prev 00: cur 00 01 10 11 */ 0, +1, -1, X,
    /* prev 01 */                 -1, 0, X, +1,
    /* prev 10 */                 +1, X, 0, -1,
    /* prev 11 */                 X, -1, +1, 0,
};

#undef X

void quad_init(struct quad *q, uint8_t ab)
{
    q->count = 0;
    q->state = (uint8_t)(ab & 3u);
    q->errors = 0;
}

int8_t quad_step(uint8_t prev, uint8_t cur)
{
    return quad_table[((prev & 3u) << 2) | (cur & 3u)];
}

int8_t quad_update(struct quad *q, uint8_t ab)
{
    ab &= 3u;
    int8_t d = quad_table[(q->state << 2) | ab];
    q->state = ab;
    if (d == QUAD_ILLEGAL) {
        q->errors++;        /* wraps: readers take differences */
    } else {
        /* unsigned add: wrapping is defined, and readers use differences */
        q->count = (int16_t)(uint16_t)((uint16_t)q->count + (uint16_t)(int16_t)d);
    }
    return d;
}
