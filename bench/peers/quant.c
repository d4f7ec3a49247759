/* Sequence-wide uniform quantizer (see quant.h). */
#include "quant.h"

#include <math.h>

void quant_init(quant *q, const peer_seq *s, int bits)
{
    float hi[3];
    double extent = 0.0;
    int c;
    peer_bbox(s, q->lo, hi);
    for (c = 0; c < 3; c++)
        if (hi[c] - q->lo[c] > extent) extent = hi[c] - q->lo[c];
    q->bits = bits;
    q->step = extent > 0.0 ? extent / (double)((1u << bits) - 1u) : 1.0;
}

void quant_points(const quant *q, const float *xyz, size_t n, uint16_t *out)
{
    uint32_t top = (1u << q->bits) - 1u;
    size_t i;
    int c;
    for (i = 0; i < n; i++)
        for (c = 0; c < 3; c++) {
            double v = floor(((double)xyz[3 * i + c] - q->lo[c]) / q->step + 0.5);
            out[3 * i + c] = (uint16_t)(v < 0 ? 0 : v > top ? top : v);
        }
}
