/* Uniform dead-zone scalar quantizer with an integer step per subband.
 * Encoder: q = sign(c) * floor((|c| + rounding) / step), rounding = floor(step * r / 16)
 *          (r chosen by the encoder; it is not part of the format).
 * Decoder: c' = 0 if q = 0, else sign(q) * (|q| * step + floor(step * bias / 16)),
 *          bias 0..15 carried per subband. With step 1 the round trip is exact. */
#ifndef ML_QUANTIZER_H
#define ML_QUANTIZER_H

#include <stddef.h>
#include <stdint.h>

#define ML_STEP_MAX (1u << 24)

static inline int32_t ml_quantize(int32_t c, uint32_t step, uint32_t rounding)
{
    uint32_t m = c < 0 ? (uint32_t)0 - (uint32_t)c : (uint32_t)c;
    uint32_t q = (uint32_t)(((uint64_t)m + rounding) / step);
    return c < 0 ? -(int32_t)q : (int32_t)q;
}

/* Reconstruction offset floor(step * bias / 16). */
static inline uint32_t ml_dequant_offset(uint32_t step, uint32_t bias)
{
    return (uint32_t)(((uint64_t)step * bias) >> 4);
}

/* Largest |q| whose reconstruction stays below 2^30; the decoder rejects larger. */
static inline uint32_t ml_dequant_limit(uint32_t step, uint32_t offset)
{
    return (uint32_t)((((uint64_t)1 << 30) - offset) / step);
}

/* |q| must not exceed ml_dequant_limit(step, offset). */
static inline int32_t ml_dequantize(int32_t q, uint32_t step, uint32_t offset)
{
    int64_t m;
    if (q == 0) return 0;
    m = (int64_t)(q < 0 ? -(int64_t)q : q) * step + offset;
    return (int32_t)(q < 0 ? -m : m);
}

/* The temporal prediction of a low-band value from P, the previous GOP's
 * dequantized value of the same vertex and axis (format version 3): P rounded to
 * the current step s, floor((P + floor(s / 2)) / s) (spec/format.md section 9). */
static inline int64_t ml_lf_temporal(int32_t P, uint32_t s)
{
    const int64_t n = (int64_t)P + (int64_t)(s / 2);
    return n >= 0 ? n / (int64_t)s : -((-n + (int64_t)s - 1) / (int64_t)s);
}

void ml_quantize_array(const int32_t *c, int32_t *q, size_t n, size_t stride,
                       uint32_t step, uint32_t rounding);

#endif
