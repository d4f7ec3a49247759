#include "quantizer.h"

void ml_quantize_array(const int32_t *c, int32_t *q, size_t n, size_t stride,
                       uint32_t step, uint32_t rounding)
{
    size_t i;
    if (step == 1) {
        for (i = 0; i < n; i++) q[i * stride] = c[i * stride];
        return;
    }
    for (i = 0; i < n; i++) q[i * stride] = ml_quantize(c[i * stride], step, rounding);
}
