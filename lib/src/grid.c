#include "grid.h"

#include <math.h>

/* The spec defines the float conversion as a separate multiply and add; clang would
 * otherwise fuse them (gcc does not contract in ISO C mode). */
#ifdef __clang__
#pragma STDC FP_CONTRACT OFF
#endif

static int finite_f(float v) { return v == v && v - v == 0.0f; }

int ml_bounds_of(const float *xyz, size_t count, float mn[3], float mx[3])
{
    size_t i;
    int a;
    for (a = 0; a < 3; a++) { mn[a] = 0.0f; mx[a] = 0.0f; }
    for (i = 0; i < count; i++) {
        for (a = 0; a < 3; a++) {
            float v = xyz[3 * i + a];
            if (!finite_f(v)) return 0;
            if (i == 0 || v < mn[a]) mn[a] = v;
            if (i == 0 || v > mx[a]) mx[a] = v;
        }
    }
    return 1;
}

int ml_grid_from_bounds(ml_grid *g, uint32_t bits, const float mn[3], const float mx[3])
{
    double extent = 0.0;
    int a;
    g->bits = bits;
    for (a = 0; a < 3; a++) {
        if (!finite_f(mn[a]) || !finite_f(mx[a]) || mx[a] < mn[a]) return 0;
        g->origin[a] = (float)(0.5 * ((double)mn[a] + (double)mx[a]));
        if ((double)mx[a] - (double)mn[a] > extent) extent = (double)mx[a] - (double)mn[a];
    }
    /* 2^bits - 2 steps across the largest extent keep both ends inside
     * [-(2^(bits-1) - 1), 2^(bits-1) - 1] after rounding the origin to float. */
    g->step = (float)(extent / (double)((1u << bits) - 2u));
    if (!(g->step > 0.0f) || !finite_f(g->step)) {
        /* a single point or a flat degenerate frame: any positive step works */
        double scale = 0.0;
        for (a = 0; a < 3; a++) if (fabs((double)g->origin[a]) > scale) scale = fabs((double)g->origin[a]);
        g->step = (float)((scale > 0.0 ? scale : 1.0) / (double)(1u << bits));
    }
    return 1;
}

int ml_grid_quantize(const ml_grid *g, const float *xyz, size_t count, int32_t *out)
{
    const double inv = 1.0 / (double)g->step;
    size_t i;
    int a;
    for (i = 0; i < count; i++) {
        for (a = 0; a < 3; a++) {
            double v = ((double)xyz[3 * i + a] - (double)g->origin[a]) * inv;
            double r;
            if (!(v > -(double)ML_GRID_LIMIT && v < (double)ML_GRID_LIMIT)) return 0; /* NaN too */
            r = floor(v + 0.5);
            if (r <= -(double)ML_GRID_LIMIT || r >= (double)ML_GRID_LIMIT) return 0;
            out[3 * i + a] = (int32_t)r;
        }
    }
    return 1;
}

void ml_grid_dequantize(const ml_grid *g, const int32_t *q, size_t count, float *xyz)
{
    const double s = (double)g->step;
    const double o0 = g->origin[0], o1 = g->origin[1], o2 = g->origin[2];
    size_t i;
    /* q * s is exact in double (24-bit q times 24-bit s), so the result does not
     * depend on whether the compiler fuses the multiply and the add. */
    for (i = 0; i < count; i++) {
        xyz[3 * i + 0] = (float)(o0 + (double)q[3 * i + 0] * s);
        xyz[3 * i + 1] = (float)(o1 + (double)q[3 * i + 1] * s);
        xyz[3 * i + 2] = (float)(o2 + (double)q[3 * i + 2] * s);
    }
}
