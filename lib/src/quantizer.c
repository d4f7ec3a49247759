#include "quantizer.h"

/* floor(num / step) for num < 2^33 by a double reciprocal and one correction either
 * way: the product is within one of the quotient (num and step are exact in a
 * double, the rounding error of num * inv is far below 1), so the result equals the
 * division, which costs several times more per value. */
static inline uint32_t div_by(uint64_t num, uint32_t step, double inv)
{
    /* through int64_t: one conversion instruction each way (num < 2^33) */
    uint64_t q = (uint64_t)(int64_t)((double)(int64_t)num * inv);
    q -= q * step > num;
    q += (q + 1) * step <= num;
    return (uint32_t)q;
}

void ml_quantize_array(const int32_t *c, int32_t *q, size_t n, size_t stride,
                       uint32_t step, uint32_t rounding)
{
    const double inv = 1.0 / (double)step;
    size_t i;
    if (step == 1) {
        for (i = 0; i < n; i++) q[i * stride] = c[i * stride];
        return;
    }
    for (i = 0; i < n; i++) {
        const int32_t x = c[i * stride];
        const uint32_t m = x < 0 ? (uint32_t)0 - (uint32_t)x : (uint32_t)x;
        const int32_t v = (int32_t)div_by((uint64_t)m + rounding, step, inv);
        q[i * stride] = x < 0 ? -v : v;
    }
}
