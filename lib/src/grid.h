/* The integer grid positions are quantized to before the transform. A position is
 *   grid = round((x - origin) / step),      x' = (float)(origin + grid * step)
 * evaluated in double precision. origin is the centre of the first frame's (or the
 * caller's) bounding box, so the grid is signed and leaves headroom on every side:
 * a later frame may leave the first box and is still coded exactly on the grid,
 * as long as |grid| < ML_GRID_LIMIT. */
#ifndef ML_GRID_H
#define ML_GRID_H

#include <stddef.h>
#include <stdint.h>

#define ML_GRID_LIMIT (1 << 24)

typedef struct ml_grid {
    uint32_t bits;
    float origin[3];
    float step;
} ml_grid;

/* Sets the grid from a bounding box. Returns 0 if a bound is not finite. */
int ml_grid_from_bounds(ml_grid *g, uint32_t bits, const float mn[3], const float mx[3]);
/* Bounding box of count points (xyz interleaved). Returns 0 on NaN/inf. */
int ml_bounds_of(const float *xyz, size_t count, float mn[3], float mx[3]);
/* Quantizes count points. Returns 0 (and leaves out partly written) if a value is
 * not finite or falls outside the grid's limit. */
int ml_grid_quantize(const ml_grid *g, const float *xyz, size_t count, int32_t *out);
void ml_grid_dequantize(const ml_grid *g, const int32_t *q, size_t count, float *xyz);
/* As ml_grid_dequantize, point i of the output read from q + 3 * from[i]. */
void ml_grid_dequantize_gathered(const ml_grid *g, const int32_t *q, size_t count, const uint32_t *from,
                                 float *xyz);

#endif
