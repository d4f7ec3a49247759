/* The basis mode's 16-bit reconstruction (format version 6, form 1 of a BSEG,
 * spec/format.md section 14.3.1): every coefficient c and every basis value W fits
 * 16 bits, and a value is
 *
 *   A = sum_j c_j(v) * W_j[i]  modulo 2^32 (two's complement)
 *   x = clamp(mean[i] + floor((A + 2^(G-1)) / 2^G), -(2^24 - 1), 2^24 - 1)
 *
 * so pairs of 16-bit products summed into 32 bits (SSE2 pmaddwd: 8 multiply-adds
 * an instruction, 16 with AVX2) compute it exactly, where form 0 needs a 64-bit or
 * binary64 multiply-add per term. The plan lays the operands out as such pairs:
 *   coefficients of blocks of ML_F16_VB vertices, cp[(blk * K2 + p) * VB + u] =
 *     c_{2p}(v) | c_{2p+1}(v) << 16 for v = blk * VB + u (0 past V and past k);
 *   the basis by column, wp[i * K2 + p] = W_{2p}[i] | W_{2p+1}[i] << 16;
 * with K2 = ceil(k / 2) pairs. */
#ifndef ML_BASIS_FORM16_H
#define ML_BASIS_FORM16_H

#include <stddef.h>
#include <stdint.h>
#include "memory.h"

#define ML_F16_VB 8         /* vertices per block: one AVX2 vector of 8 pairs */
#define ML_F16_MAX 32767    /* |c| and |W| */

typedef struct ml_form16_plan {
    uint32_t V, S, k, K2, shift;   /* shift: G, 1..31 */
    const int32_t *mean;           /* 3S, the basis's */
    uint32_t *cp;                  /* ceil(V / VB) * K2 * VB */
    uint32_t *wp;                  /* (3S + 8) * K2: zero rows past the last, which a short
                                    * last batch of frames reads */
    int isa;                       /* -1 the plain kernel, 0 the build's own (SSE2 on x86),
                                    * 1 AVX2, 2 AVX-512 VNNI for two blocks at once (x86, chosen by
                                    * the processor); a caller may lower it */
} ml_form16_plan;

/* Lays out the k x n basis values W (row j at W + j * n, n = 3S, |W| <= 32767)
 * and the k coefficient arrays coef[j * stride + v] (|c| <= 32767). Returns
 * ML_OK or ML_ERR_OUT_OF_MEMORY. mean must stay valid while the plan is used. */
int ml_form16_plan_init(ml_form16_plan *p, const ml_allocator *a, const int32_t *W, const int32_t *mean,
                        uint32_t S, uint32_t k, uint32_t shift, const int32_t *coef, size_t stride, uint32_t V);
void ml_form16_plan_free(ml_form16_plan *p, const ml_allocator *a);

/* The coefficient pairs alone, filled a row at a time, for a decoder that never
 * holds the k x V coefficients as int32 (samba's basis segment: 3.4 MB of them
 * beside the pairs' 1.7 MB): ml_form16_pairs_alloc gives the plan's cp zeroed (NULL
 * when out of memory), ml_form16_pairs_put writes coefficient row j (V values,
 * |c| <= 32767) into it, and ml_form16_plan_init_pairs makes the plan around it,
 * taking cp (freed with the plan, or on failure). */
uint32_t *ml_form16_pairs_alloc(const ml_allocator *a, uint32_t k, uint32_t V);
void ml_form16_pairs_put(uint32_t *cp, uint32_t k, uint32_t V, uint32_t j, const int32_t *row);
int ml_form16_plan_init_pairs(ml_form16_plan *p, const ml_allocator *a, const int32_t *W, const int32_t *mean,
                              uint32_t S, uint32_t k, uint32_t shift, uint32_t *cp, uint32_t V);

/* Frames t0 <= t < t1 (t1 <= S) of all V vertices into out[((t - t0) * V + v) * 3 + a],
 * by the plan's isa. Returns the number of values clamped. */
uint64_t ml_form16_reconstruct(const ml_form16_plan *p, uint32_t t0, uint32_t t1, int32_t *out);

/* floor(x / 2^h) for |x| < 2^62 and h < 63, by a shift of a non-negative value (a
 * right shift of a negative one is the implementation's choice in C99; a division is
 * slow): x + 2^62 is in [0, 2^63), and 2^62 / 2^h is exact, so
 * floor((x + 2^62) / 2^h) - 2^62 / 2^h = floor(x / 2^h). No branch on the sign,
 * which the basis's conversion to the 16-bit form mispredicted about every other
 * value. */
static inline int64_t ml_floor_shift64(int64_t x, uint32_t h)
{
    const uint64_t off = (uint64_t)1 << 62;
    return (int64_t)(((uint64_t)x + off) >> h) - (int64_t)(off >> h);
}

/* One value by the formula (the reference): A the wrapped sum. */
int32_t ml_form16_value(uint32_t acc, uint32_t shift, int32_t mean, uint64_t *clamped);

#endif
