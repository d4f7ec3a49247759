/* One binarization for both directions: the connectivity coders write each symbol
 * once, through a bit I/O that either encodes the given bits (enc set) or decodes
 * them (dec set) and returns what it coded. So encoder and decoder cannot drift
 * apart. A decoder that reads past its data sets `bad`; so does a decoded value out
 * of its range (the callers check `bad` after each symbol). A third mode (neither
 * set, cost set) prices what the encoder would write: each adaptive bit adds
 * -log2 of its probability to *cost, each bypass bit 1, and no state changes, so an
 * encoder can compare ways of coding the same thing before it codes one. */
#ifndef ML_CONN_BITIO_H
#define ML_CONN_BITIO_H

#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include "range_coder.h"

typedef struct ml_bitio {
    ml_range_encoder *enc;
    ml_range_decoder *dec;
    double *cost;
    int bad;
} ml_bitio;

/* -log2 of the probability of bit under p (the probability of a zero, p / 32768) */
static inline double ml_bio_bit_cost(uint32_t p, int bit)
{
    return -log2((bit ? (double)((1u << ML_PROB_BITS) - p) : (double)p) / (double)(1u << ML_PROB_BITS));
}

static inline int ml_bio_bit(ml_bitio *b, ml_prob *p, int bit)
{
    if (b->enc) { ml_renc_bit(b->enc, p, bit); return bit; }
    if (!b->dec) { *b->cost += ml_bio_bit_cost(*p, bit); return bit; }
    bit = ml_rdec_bit(b->dec, p);
    if (b->dec->overrun) b->bad = 1;
    return bit;
}

static inline uint32_t ml_bio_bypass(ml_bitio *b, uint32_t v, int nbits)
{
    if (b->enc) { ml_renc_bypass(b->enc, v, nbits); return v; }
    if (!b->dec) { *b->cost += nbits; return v; }
    v = ml_rdec_bypass(b->dec, nbits);
    if (b->dec->overrun) b->bad = 1;
    return v;
}

/* An adaptive bit with a variable adaptation rate: its probability of a zero is
 * p / 32768 and moves toward each coded bit by 1/2^shift, shift growing from 1 to 7
 * with the number n of bits it has coded (shift = 1 + floor(log2(n + 1)), at most 7),
 * so a context learns fast at first and then settles. The range coder's own
 * update of its copy is discarded. */
typedef struct ml_abit { uint16_t p, n; } ml_abit;

#define ML_ABIT_MIN 32
#define ML_ABIT_MAX (32768 - 32)

static inline void ml_abit_init(ml_abit *a, size_t count)
{
    size_t i;
    for (i = 0; i < count; i++) { a[i].p = 16384; a[i].n = 0; }
}

/* 1 + floor(log2(n + 1)), at most 7, for n = 0..63: the shift of a bit's update
 * by a table rather than a loop of up to six steps per decision. */
static const unsigned char ml_abit_shift[64] = {
    1, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 6,
    6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 6, 7
};

/* The probability's move after a coded bit, shared by every mode that learns. */
static inline uint16_t ml_abit_next(const ml_abit *s, int bit)
{
    const uint32_t P = s->p, shift = ml_abit_shift[s->n & 63];
    uint32_t q = bit ? P - (P >> shift) : P + ((32768u - P) >> shift);
    if (q < ML_ABIT_MIN) q = ML_ABIT_MIN;
    if (q > ML_ABIT_MAX) q = ML_ABIT_MAX;
    return (uint16_t)q;
}

/* ml_bio_abit's encoding and pricing modes (conn_bitio.c): out of line, so that the
 * decoder's path below is small enough for the compilers to inline (called as one
 * function for all three modes, it was a fifth of a permutation's decode). */
int ml_bio_abit_put(ml_bitio *b, ml_abit *s, int bit);

static inline int ml_bio_abit(ml_bitio *b, ml_abit *s, int bit)
{
    ml_range_decoder *d = b->dec;
    if (!d) return ml_bio_abit_put(b, s, bit);
    bit = ml_rdec_decide(d, s->p);
    if (d->overrun) b->bad = 1;
    s->p = ml_abit_next(s, bit);
    if (s->n < 63) s->n++;
    return bit;
}

/* Exp-Golomb of order 0 of v (< 2^32 - 1): k = floor(log2(v + 1)) adaptive prefix
 * ones (prefix[min(i, np - 1)] for the i-th) and a zero, then the k low bits of
 * v + 1 as bypass bits. A decoded value above max sets bad (and returns 0). */
static inline uint32_t ml_bio_eg(ml_bitio *b, ml_abit *prefix, int np, uint32_t v, uint32_t max)
{
    int k = 0;
    if (!b->dec) {   /* encoding or pricing */
        uint64_t u = (uint64_t)v + 1;
        int i;
        while ((u >> (k + 1)) != 0) k++;
        for (i = 0; i < k; i++) ml_bio_abit(b, &prefix[i < np ? i : np - 1], 1);
        ml_bio_abit(b, &prefix[k < np ? k : np - 1], 0);
        ml_bio_bypass(b, (uint32_t)(u - ((uint64_t)1 << k)), k);
        return v;
    } else {
        uint64_t u;
        while (ml_bio_abit(b, &prefix[k < np ? k : np - 1], 1)) {
            if (++k > 31 || b->bad) { b->bad = 1; return 0; }
        }
        u = ((uint64_t)1 << k) | ml_bio_bypass(b, 0, k);
        if (b->bad || u - 1 > max) { b->bad = 1; return 0; }
        return (uint32_t)(u - 1);
    }
}

#endif
