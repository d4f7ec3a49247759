/* Adaptive binary range coder (carry-propagating, 32-bit range, 15-bit probabilities,
 * LZMA-style byte output). Each adaptive bit has a probability of zero p/32768 that
 * moves 1/32 of the way toward each coded bit. Bypass bits cost exactly one bit.
 * The exact arithmetic is normative: spec/format.md, "Range decoder". */
#ifndef ML_RANGE_CODER_H
#define ML_RANGE_CODER_H

#include <stddef.h>
#include <stdint.h>
#include "buffer.h"

#define ML_PROB_BITS 15
#define ML_PROB_INIT (1u << (ML_PROB_BITS - 1))
#define ML_PROB_SHIFT 5

typedef uint16_t ml_prob;

typedef struct ml_range_encoder {
    uint64_t low;
    uint32_t range;
    uint8_t cache;
    uint64_t cache_size;
    ml_buffer *out;
} ml_range_encoder;

void ml_renc_init(ml_range_encoder *e, ml_buffer *out);
void ml_renc_bit(ml_range_encoder *e, ml_prob *p, int bit);
void ml_renc_bypass(ml_range_encoder *e, uint32_t value, int nbits);
/* Writes the final bytes; the output then decodes exactly. */
void ml_renc_flush(ml_range_encoder *e);
/* Moves the top byte of low out (for a caller that renormalises itself: while
 * range < 2^24, range <<= 8 and this; what ml_renc_bit does after a bit). */
void ml_renc_shift_low(ml_range_encoder *e);

/* ml_renc_bit's arithmetic, inline for a caller coding on its own copy of the
 * encoder (kept in registers between the rare byte outputs). */
static inline void ml_renc_bit_inline(ml_range_encoder *e, ml_prob *p, int bit)
{
    const uint32_t bound = (e->range >> ML_PROB_BITS) * *p;
    if (!bit) {
        e->range = bound;
        *p = (ml_prob)(*p + (((1u << ML_PROB_BITS) - *p) >> ML_PROB_SHIFT));
    } else {
        e->low += bound;
        e->range -= bound;
        *p = (ml_prob)(*p - (*p >> ML_PROB_SHIFT));
    }
    /* a loop: with 15-bit probabilities one unlikely bit can take range below 2^16 */
    while (e->range < (1u << 24)) {
        e->range <<= 8;
        ml_renc_shift_low(e);
    }
}

typedef struct ml_range_decoder {
    uint32_t range;
    uint32_t code;
    const uint8_t *data;
    size_t size;
    size_t pos;
    size_t overrun;   /* bytes read past the end (read as zero) */
} ml_range_decoder;

void ml_rdec_init(ml_range_decoder *d, const uint8_t *data, size_t size);

static inline uint8_t ml_rdec_byte(ml_range_decoder *d)
{
    if (d->pos < d->size) return d->data[d->pos++];
    d->overrun++;
    return 0;
}

/* Brings range back to 2^24 or more after a decision, a byte at a time (a loop:
 * with 15-bit probabilities one unlikely bit can take range below 2^16). */
static inline void ml_rdec_renorm(ml_range_decoder *d)
{
    while (d->range < (1u << 24)) {
        d->range <<= 8;
        d->code = (d->code << 8) | ml_rdec_byte(d);
    }
}

/* The decision at probability P / 2^15 of a zero, renormalised, P not updated: for
 * models that move their probability at rates of their own (conn_bitio.h). */
static inline int ml_rdec_decide(ml_range_decoder *d, uint32_t P)
{
    const uint32_t bound = (d->range >> ML_PROB_BITS) * P;
    int bit;
    if (d->code < bound) {
        d->range = bound;
        bit = 0;
    } else {
        d->code -= bound;
        d->range -= bound;
        bit = 1;
    }
    ml_rdec_renorm(d);
    return bit;
}

/* The decision and its update in one branch (the coefficients' decoder: written as
 * ml_rdec_decide and then the update, gcc 12 made the lifting decode 0.96x as fast) */
static inline int ml_rdec_bit(ml_range_decoder *d, ml_prob *p)
{
    uint32_t bound = (d->range >> ML_PROB_BITS) * *p;
    int bit;
    if (d->code < bound) {
        d->range = bound;
        *p = (ml_prob)(*p + (((1u << ML_PROB_BITS) - *p) >> ML_PROB_SHIFT));
        bit = 0;
    } else {
        d->code -= bound;
        d->range -= bound;
        *p = (ml_prob)(*p - (*p >> ML_PROB_SHIFT));
        bit = 1;
    }
    ml_rdec_renorm(d);
    return bit;
}

/* ml_rdec_bit without a branch on the decision (selects instead): for a decision
 * whose value the caller only uses as data (a sign), where a branch would be
 * mispredicted about every other time. Same arithmetic, same result. */
static inline int ml_rdec_bit_select(ml_range_decoder *d, ml_prob *p)
{
    const uint32_t bound = (d->range >> ML_PROB_BITS) * *p, P = *p;
    const uint32_t bit = d->code >= bound, mask = 0u - bit;
    const uint32_t up = P + (((1u << ML_PROB_BITS) - P) >> ML_PROB_SHIFT), down = P - (P >> ML_PROB_SHIFT);
    d->code -= bound & mask;
    d->range = (bound & ~mask) | ((d->range - bound) & mask);
    *p = (ml_prob)((up & ~mask) | (down & mask));
    ml_rdec_renorm(d);
    return (int)bit;
}

static inline uint32_t ml_rdec_bypass(ml_range_decoder *d, int nbits)
{
    uint32_t v = 0;
    while (nbits-- > 0) {
        uint32_t bit;
        d->range >>= 1;
        bit = d->code >= d->range;
        if (bit) d->code -= d->range;
        v = (v << 1) | bit;
        if (d->range < (1u << 24)) {
            d->range <<= 8;
            d->code = (d->code << 8) | ml_rdec_byte(d);
        }
    }
    return v;
}

#endif
