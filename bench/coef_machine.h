/* coef_machine.h: the format's coefficient decoder (ml_coef_decode's output, bit
 * for bit) written as a state machine of one adaptive decision per step without a
 * branch on the decision: a prototype for bench/coef_probe.
 *
 * ml_coef_decode branches on each zero flag and greater-than-one flag; on dense
 * arrays (the basis mode's rows, the lifting mode's low bands) about every third
 * such branch mispredicts. Here the state (zero flag, sign, greater-than-one flag)
 * and the probability of the next decision are selected from the two candidates of
 * the current state, both loaded before the decision is known, so the step is a
 * chain of selects. Values above one (their Exp-Golomb prefix and suffix) leave the
 * machine for a branchy step, as the decoder's end does. */
#ifndef ML_BENCH_COEF_MACHINE_H
#define ML_BENCH_COEF_MACHINE_H

#include <stddef.h>
#include "coef_coder.h"

/* indices of the model's probabilities, the struct read as one array */
#define CM_ZERO 1u
#define CM_SIGN 7u
#define CM_GT1 10u
#define CM_PRE 16u
typedef char cm_layout_check[(offsetof(ml_coef_model, zero) == CM_ZERO * 2 && offsetof(ml_coef_model, sign) == CM_SIGN * 2 &&
                              offsetof(ml_coef_model, gt1) == CM_GT1 * 2 && offsetof(ml_coef_model, prefix) == CM_PRE * 2)
                                 ? 1 : -1];

static const unsigned char cm_class_of_sum[19] = { 0, 1, 2, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5 };
static const unsigned char cm_group[ML_COEF_CLASSES] = { 0, 0, 0, 1, 1, 2 };

/* x if c else y, as a mask (c is 0 or 1): no branch whatever the compiler decides */
static inline uint32_t cm_sel(uint32_t c, uint32_t x, uint32_t y) { return y ^ ((x ^ y) & (0u - c)); }

/* not inlined: in coef_probe's main its state spilled to the stack (0.36x, not 0.47x) */
__attribute__((noinline)) static int coef_decode_machine(ml_range_decoder *d, ml_coef_model *m, int32_t *v, size_t stride, uint32_t n)
{
    ml_prob *M = (ml_prob *)(void *)m;
    ml_range_decoder r = *d;
    const uint8_t *data = r.data;
    size_t pos = r.pos;
    const size_t safe = r.size >= 2 ? r.size - 2 : 0;   /* two bytes readable at pos <= safe */
    uint32_t range = r.range, code = r.code;
    size_t o = 0;
    const size_t end = (size_t)n * stride;
    /* state: 0 zero flag, 1 sign, 2 greater than one; cur the decision's
     * probability index and P its value */
    uint32_t st = 0, cur, P, neg = 0;
    /* the value's constants: the next zero flag's index after a 0 (zA) and after a
     * +-1 (zB), the sign's, the greater-than-one flag's */
    uint32_t zA = CM_ZERO, zB = CM_ZERO + 1, sI = CM_SIGN, gI = CM_GT1, a = 0;
    if (!ml_rdec_bit(&r, &m->all_zero)) {
        *d = r;
        for (; o != end; o += stride) v[o] = 0;
        return 2;
    }
    range = r.range; code = r.code; pos = r.pos;
    cur = CM_ZERO;
    P = M[cur];
    while (o != end) {
        const uint32_t bound = (range >> ML_PROB_BITS) * P;
        const uint32_t bit = code >= bound;
        const uint32_t up = P + (((1u << ML_PROB_BITS) - P) >> ML_PROB_SHIFT), down = P - (P >> ML_PROB_SHIFT);
        const uint32_t isz = st == 0, iss = st == 1, isg = st == 2;
        const uint32_t n0 = cm_sel(isz, zA, cm_sel(iss, gI, zB));
        const uint32_t n1 = cm_sel(isz, sI, gI);   /* greater than one: leaves below */
        uint32_t p0 = M[n0];
        const uint32_t p1 = M[n1];
        p0 = cm_sel(n0 == cur, up, p0);
        M[cur] = (ml_prob)cm_sel(bit, down, up);
        code -= bound & (0u - bit);
        range = cm_sel(bit, range - bound, bound);
        {
            /* a value ends on a zero flag of 0 (value 0) or a greater-than-one flag
             * of 0 (+-1) */
            const uint32_t ends = (isz | isg) & (bit ^ 1u);
            const int32_t val = (int32_t)isg - 2 * (int32_t)(isg & neg);
            v[o] = val;
            o += stride & (0u - (size_t)ends);
            neg = cm_sel(iss, bit, neg);
            /* after the value: a = |val| (0 or 1), the class n0 - CM_ZERO */
            a = cm_sel(ends, isg, a);
            zA = cm_sel(ends, CM_ZERO + isg, zA);
            zB = cm_sel(ends, CM_ZERO + 1 + isg, zB);
            sI = cm_sel(ends, CM_SIGN + isg + (isg & neg), sI);
            gI = cm_sel(ends, CM_GT1 + n0 - CM_ZERO, gI);
            st = cm_sel(isz, bit, cm_sel(iss, 2, 0));
            cur = cm_sel(bit, n1, n0);
            P = cm_sel(bit, p1, p0);
        }
        if (pos <= safe) {
            const uint32_t k = (uint32_t)(range < (1u << 24)) + (uint32_t)(range < (1u << 16));
            const uint32_t w = ((uint32_t)data[pos] << 8) | data[pos + 1];
            const uint32_t s = 8 * k;
            code = (uint32_t)(((uint64_t)code << s) | (w >> (16 - s)));
            range = (uint32_t)((uint64_t)range << s);
            pos += k;
        } else {
            while (range < (1u << 24)) {
                range <<= 8;
                code <<= 8;
                if (pos < r.size) code |= data[pos++];
                else r.overrun++;
            }
        }
        if (isg & bit) {
            /* |v| >= 2: the prefix and suffix of |v| - 2 (the state is the sign's
             * greater-than-one step; cur is already the first prefix decision) */
            ml_prob *pp = m->prefix[cm_group[gI - CM_GT1]];
            uint32_t am, L = 0;
            r.range = range; r.code = code; r.pos = pos;
            while (ml_rdec_bit(&r, &pp[L])) {
                if (++L >= 30) { *d = r; return 0; }
            }
            am = ((1u << L) | ml_rdec_bypass(&r, (int)L)) + 1;
            if (am >= ML_COEF_MAX) { *d = r; return 0; }
            range = r.range; code = r.code; pos = r.pos;
            v[o] = (int32_t)am - 2 * (int32_t)am * (int32_t)neg;
            o += stride;
            {
                const uint32_t am9 = am > 9 ? 9 : am, cls = cm_class_of_sum[am9 + a];
                a = am9;
                zA = CM_ZERO + cm_class_of_sum[am9];
                zB = CM_ZERO + cm_class_of_sum[am9 + 1];
                sI = CM_SIGN + 1 + neg;
                gI = CM_GT1 + cls;
                st = 0;
                cur = CM_ZERO + cls;
                P = M[cur];
            }
        }
    }
    r.range = range; r.code = code; r.pos = pos;
    *d = r;
    return 1;
}

#endif
