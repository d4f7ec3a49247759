#include "conn_bitio.h"

int ml_bio_abit_put(ml_bitio *b, ml_abit *s, int bit)
{
    ml_prob t = (ml_prob)s->p;   /* the range coder's own update of its copy is discarded */
    bit = ml_bio_bit(b, &t, bit);
    if (!b->enc) return bit;     /* priced, not learnt */
    s->p = ml_abit_next(s, bit);
    if (s->n < 63) s->n++;
    return bit;
}
