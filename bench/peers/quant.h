/* Uniform quantization of positions over the whole sequence's bounding box, with one
 * step for all three axes (the largest extent spans 2^bits - 1 steps), as glTF
 * pipelines quantize positions before meshoptimizer or a general compressor. */
#ifndef QUANT_H
#define QUANT_H

#include <stdint.h>
#include "peer_common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct quant { float lo[3]; double step; int bits; } quant;

/* The grid for s at the given bit depth (1..16). */
void quant_init(quant *q, const peer_seq *s, int bits);

/* n points of xyz floats to grid coordinates in [0, 2^bits - 1]. */
void quant_points(const quant *q, const float *xyz, size_t n, uint16_t *out);

/* One grid coordinate of axis c back to a float. */
static inline float quant_value(const quant *q, int c, uint32_t v)
{
    return (float)(q->lo[c] + q->step * (double)v);
}

/* Header bytes a stream needs to carry this grid: lo[3] and step as float32 plus the
 * bit depth, V and F: counted in every peer's size. */
#define QUANT_HEADER_BYTES (4 * 4 + 1 + 4 + 4)

#ifdef __cplusplus
}
#endif
#endif
