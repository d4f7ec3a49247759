#include "coef_coder.h"

void ml_coef_model_init(ml_coef_model *m)
{
    ml_prob *p = (ml_prob *)m;
    size_t i;
    for (i = 0; i < sizeof(*m) / sizeof(ml_prob); i++) p[i] = ML_PROB_INIT;
}

static uint32_t mag(int32_t v) { return v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v; }

/* Context class of the local magnitude sum m = |v[i-1]| + |v[i-2]|. */
static int ctx_class(uint32_t m)
{
    if (m < 3) return (int)m;
    if (m < 5) return 3;
    if (m < 9) return 4;
    return 5;
}

static const int class_group[ML_COEF_CLASSES] = { 0, 0, 0, 1, 1, 2 };

static int sign_ctx(int32_t prev) { return prev == 0 ? 0 : (prev > 0 ? 1 : 2); }

/* ctx_class(a + b) for a, b clipped to 9 (the class only tells sums below 9 apart); the
 * encoder, the decoder and the cost share it. */
static const unsigned char class_of_sum[19] = { 0, 1, 2, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5 };

void ml_coef_encode(ml_range_encoder *e, ml_coef_model *m, const int32_t *v, size_t stride, uint32_t n)
{
    ml_range_encoder r = *e;
    uint32_t i, a = 0, b = 0;
    int32_t prev = 0;
    int any = 0;
    for (i = 0; i < n; i++) if (v[(size_t)i * stride]) { any = 1; break; }
    ml_renc_bit_inline(&r, &m->all_zero, any);
    if (!any) { *e = r; return; }
    for (i = 0; i < n; i++) {
        const int32_t x = v[(size_t)i * stride];
        const uint32_t am = mag(x);
        const unsigned cls = class_of_sum[a + b];
        ml_renc_bit_inline(&r, &m->zero[cls], x != 0);
        if (x != 0) {
            ml_renc_bit_inline(&r, &m->sign[sign_ctx(prev)], x < 0);
            ml_renc_bit_inline(&r, &m->gt1[cls], am > 1);
            if (am > 1) {
                /* Exp-Golomb order 0 of am - 2: L ones, a zero, then L bits */
                uint32_t val = am - 1; /* = (am - 2) + 1 >= 1 */
                int L = 0, k;
                ml_prob *pp = m->prefix[class_group[cls]];
                while ((val >> (L + 1)) != 0) L++;
                for (k = 0; k < L; k++) ml_renc_bit_inline(&r, &pp[k], 1);
                ml_renc_bit_inline(&r, &pp[L], 0);
                ml_renc_bypass(&r, val & ((1u << L) - 1u), L);
            }
        } else if (a == 0) {
            /* b = a = 0 after this zero: class 0 until the next nonzero value */
            ml_prob p = m->zero[0];
            b = 0;
            prev = 0;
            for (i++; i < n && v[(size_t)i * stride] == 0; i++) ml_renc_bit_inline(&r, &p, 0);
            m->zero[0] = p;
            i--;
            continue;
        }
        b = a;
        a = am > 9 ? 9 : am;
        prev = x;
    }
    *e = r;
}

int ml_coef_decode(ml_range_decoder *d, ml_coef_model *m, int32_t *v, size_t stride, uint32_t n)
{
    /* The decoder's state in a local copy (kept in registers; written back at the
     * end), the context as the sum of the last two magnitudes clipped to 9 and the
     * sign context of the last value. After two zeros in a row the class is 0 until
     * the next nonzero value: such runs (most of a high band) take a loop of their
     * own, one adaptive decision and one store per value. */
    ml_range_decoder r = *d;
    size_t o = 0;   /* offset of the next value (a pointer would pass the array's end) */
    const size_t end = (size_t)n * stride;
    uint32_t a = 0, b = 0;
    unsigned sctx = 0;
    if (!ml_rdec_bit(&r, &m->all_zero)) {
        *d = r;
        for (; o != end; o += stride) v[o] = 0;
        return 2;
    }
    while (o != end) {
        unsigned cls = class_of_sum[a + b];
        b = a;
        if (!ml_rdec_bit(&r, &m->zero[cls])) {
            v[o] = 0;
            o += stride;
            a = 0;
            sctx = 0;
            if (b != 0) continue;
            /* a = b = 0: a run of class 0 */
            for (;;) {
                if (o == end) goto done;
                if (ml_rdec_bit(&r, &m->zero[0])) break;
                v[o] = 0;
                o += stride;
            }
            cls = 0;
        }
        {
            const int neg = ml_rdec_bit_select(&r, &m->sign[sctx]);
            uint32_t am = 1;
            if (ml_rdec_bit(&r, &m->gt1[cls])) {
                ml_prob *pp = m->prefix[class_group[cls]];
                int L = 0;
                while (ml_rdec_bit(&r, &pp[L])) {
                    if (++L >= 30) { *d = r; return 0; }   /* beyond ML_COEF_MAX */
                }
                am = ((1u << L) | ml_rdec_bypass(&r, L)) + 1;
                if (am >= ML_COEF_MAX) { *d = r; return 0; }
            }
            /* the sign by arithmetic, not a branch: it is data, and a branch on it
             * mispredicts about every other value (am < 2^30: 2 am fits) */
            v[o] = (int32_t)am - 2 * (int32_t)am * neg;
            o += stride;
            a = am > 9 ? 9 : am;
            sctx = 1u + (unsigned)neg;
        }
    }
done:
    *d = r;
    return 1;
}

/* Decision costs -log2(probability) for p sampled every 2^6 of its 15 bits: 512
 * probabilities x {0, 1}. The caller owns the table, so the library keeps no
 * mutable global state. */
#include <math.h>

static double bit_cost(ml_prob p, int bit)
{
    double q = bit ? (double)((1u << ML_PROB_BITS) - p) : (double)p;
    return -log2(q / (double)(1u << ML_PROB_BITS));
}

/* Updates a probability as the coder does and returns the decision's cost. */
static double cost_bit(ml_prob *p, int bit, const float *table)
{
    double c = table[((unsigned)*p >> 6) * 2 + (bit ? 1 : 0)];
    if (!bit) *p = (ml_prob)(*p + (((1u << ML_PROB_BITS) - *p) >> ML_PROB_SHIFT));
    else *p = (ml_prob)(*p - (*p >> ML_PROB_SHIFT));
    return c;
}

void ml_coef_cost_table_init(float t[ML_COST_TABLE_SIZE])
{
    unsigned i;
    for (i = 0; i < 512; i++) {
        ml_prob p = (ml_prob)(i * 64 + 32);
        t[2 * i] = (float)bit_cost(p, 0);
        t[2 * i + 1] = (float)bit_cost(p, 1);
    }
}

/* cost_bit with the probability's update selected by a mask, not a branch: the
 * decisions of a dense array are unpredictable, a mispredicted branch costs more
 * than computing both updates (about 10% of the rate simulation's cost loop). */
static double cost_bit_sel(ml_prob *p, int bit, const float *table)
{
    const unsigned P = *p, mask = 0u - (unsigned)(bit != 0);
    const unsigned up = P + (((1u << ML_PROB_BITS) - P) >> ML_PROB_SHIFT), down = P - (P >> ML_PROB_SHIFT);
    const double c = table[(P >> 6) * 2 + (mask & 1u)];
    *p = (ml_prob)((down & mask) | (up & ~mask));
    return c;
}

/* ml_coef_cost of values already quantized and contiguous (every caller's case: the
 * rate simulation, the LF mode choice, the basis coefficients): the decoder's form of
 * the context (the last two magnitudes clipped to 9, class_of_sum), and runs of
 * class 0 zeros in a loop of their own with the probability in a register (most of
 * a high band). Adds the same decision costs in the same order as the general loop,
 * so the sum is the same to the last bit. */
static double cost_quantized(ml_coef_model *m, const float *table, const int32_t *v, uint32_t n)
{
    uint32_t i, a = 0, b = 0;
    unsigned sctx = 0;
    double bits;
    for (i = 0; i < n && v[i] == 0; i++) continue;
    bits = cost_bit_sel(&m->all_zero, i < n, table);
    if (i == n) return bits;
    i = 0;
    while (i < n) {
        const int32_t x = v[i];
        const unsigned cls = class_of_sum[a + b];
        b = a;
        if (x == 0) {
            bits += cost_bit_sel(&m->zero[cls], 0, table);
            i++;
            a = 0;
            sctx = 0;
            if (b == 0) {
                /* a = b = 0: class 0 until the next nonzero value */
                ml_prob p = m->zero[0];
                for (; i < n && v[i] == 0; i++) bits += cost_bit_sel(&p, 0, table);
                m->zero[0] = p;
            }
            continue;
        }
        {
            const uint32_t q = mag(x);
            bits += cost_bit_sel(&m->zero[cls], 1, table);
            bits += cost_bit_sel(&m->sign[sctx], x < 0, table);
            bits += cost_bit_sel(&m->gt1[cls], q > 1, table);
            if (q > 1) {
                uint32_t val = q - 1;
                int L = 0, k;
                ml_prob *pp = m->prefix[class_group[cls]];
                while ((val >> (L + 1)) != 0) L++;
                for (k = 0; k < L; k++) bits += cost_bit_sel(&pp[k], 1, table);
                bits += cost_bit_sel(&pp[L], 0, table) + L;
            }
            a = q > 9 ? 9 : q;
            sctx = x < 0 ? 2u : 1u;
            i++;
        }
    }
    return bits;
}

double ml_coef_cost(ml_coef_model *m, const float *table, const int32_t *vals, size_t stride,
                    uint32_t n, uint32_t step, uint32_t rounding)
{
#define v(i) vals[(size_t)(i) * stride]
    uint32_t i, a = 0, b = 0;
    int32_t prev = 0;
    double bits = 0.0;
    int any = 0;
    if (stride == 1 && step == 1 && rounding == 0) return cost_quantized(m, table, vals, n);
    for (i = 0; i < n; i++) if ((uint64_t)mag(v(i)) + rounding >= step) { any = 1; break; }
    bits += cost_bit(&m->all_zero, any, table);
    if (!any) return bits;
    for (i = 0; i < n; i++) {
        /* the rate simulation passes values already quantized (step 1): no division */
        const uint32_t q = step == 1 ? (uint32_t)((uint64_t)mag(v(i)) + rounding)
                                     : (uint32_t)(((uint64_t)mag(v(i)) + rounding) / step);
        const int cls = ctx_class(a + b);
        bits += cost_bit(&m->zero[cls], q != 0, table);
        if (q) {
            bits += cost_bit(&m->sign[sign_ctx(prev)], v(i) < 0, table);
            bits += cost_bit(&m->gt1[cls], q > 1, table);
            if (q > 1) {
                uint32_t val = q - 1;
                int L = 0, k;
                ml_prob *pp = m->prefix[class_group[cls]];
                while ((val >> (L + 1)) != 0) L++;
                for (k = 0; k < L; k++) bits += cost_bit(&pp[k], 1, table);
                bits += cost_bit(&pp[L], 0, table) + L;
            }
        }
        b = a;
        a = q > 0xFFFF ? 0xFFFF : q;
        prev = q ? v(i) : 0;
    }
    return bits;
#undef v
}

double ml_coef_cost_with_context(ml_coef_model *m, const float *table, const int32_t *v, uint32_t n,
                                 const uint32_t *ctx)
{
    uint32_t i;
    int32_t prev = 0;
    double bits = 0.0;
    int any = 0;
    for (i = 0; i < n; i++) if (v[i]) { any = 1; break; }
    bits += cost_bit(&m->all_zero, any, table);
    if (!any) return bits;
    for (i = 0; i < n; i++) {
        const uint32_t q = mag(v[i]);
        const int cls = ctx_class(ctx[i]);
        bits += cost_bit(&m->zero[cls], q != 0, table);
        if (q) {
            bits += cost_bit(&m->sign[sign_ctx(prev)], v[i] < 0, table);
            bits += cost_bit(&m->gt1[cls], q > 1, table);
            if (q > 1) {
                uint32_t val = q - 1;
                int L = 0, k;
                ml_prob *pp = m->prefix[class_group[cls]];
                while ((val >> (L + 1)) != 0) L++;
                for (k = 0; k < L; k++) bits += cost_bit(&pp[k], 1, table);
                bits += cost_bit(&pp[L], 0, table) + L;
            }
        }
        prev = q ? v[i] : 0;
    }
    return bits;
}
