#include "grid.h"

#include <math.h>
#include <string.h>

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
            const double v = ((double)xyz[3 * i + a] - (double)g->origin[a]) * inv;
            double w;
            int64_t r;
            if (!(v > -(double)ML_GRID_LIMIT && v < (double)ML_GRID_LIMIT)) return 0; /* NaN too */
            /* floor(v + 0.5) without a call to floor (a library call without SSE4.1):
             * truncation toward zero, one down where that rounded a negative value up */
            w = v + 0.5;
            r = (int64_t)w;
            r -= (double)r > w;
            if (r <= -(int64_t)ML_GRID_LIMIT || r >= (int64_t)ML_GRID_LIMIT) return 0;
            out[3 * i + a] = (int32_t)r;
        }
    }
    return 1;
}

/* Blocks of 16 points: the origin laid out as the data are (x y z x y z ...), so the
 * inner loop has a fixed trip count and vectorises (the conversions and the double
 * multiply and add are exact IEEE operations either way). */
#define DQ_POINTS 16
#define DQ_VALUES (3 * DQ_POINTS)

static void origin_pattern(const ml_grid *g, double o[DQ_VALUES])
{
    int i;
    for (i = 0; i < DQ_VALUES; i++) o[i] = (double)g->origin[i % 3];
}

void ml_grid_dequantize(const ml_grid *g, const int32_t *q, size_t count, float *xyz)
{
    const double s = (double)g->step;
    const size_t n = 3 * count;
    double o[DQ_VALUES];
    size_t b = 0, i;
    origin_pattern(g, o);
    /* q * s is exact in double (24-bit q times 24-bit s), so the result does not
     * depend on whether the compiler fuses the multiply and the add. */
    for (; b + DQ_VALUES <= n; b += DQ_VALUES)
        for (i = 0; i < DQ_VALUES; i++) xyz[b + i] = (float)(o[i] + (double)q[b + i] * s);
    for (i = 0; b + i < n; i++) xyz[b + i] = (float)(o[i] + (double)q[b + i] * s);
}

void ml_grid_dequantize_permuted(const ml_grid *g, const int32_t *q, size_t count, const uint32_t *perm,
                                 float *xyz)
{
    const double s = (double)g->step;
    double o[DQ_VALUES];
    float t[DQ_VALUES];
    size_t b = 0, i;
    origin_pattern(g, o);
    /* One sequential pass over the output first brings its lines into the cache (the
     * hardware prefetches it), so the scattered stores below do not each wait for a
     * line from memory: 1.02-1.05x decode on cow/samba q50 when every frame goes to
     * a buffer of its own, no cost measured when one buffer is reused (decbench
     * --reuse, ab_decode.sh). */
    memset(xyz, 0, 3 * count * sizeof(float));
    for (; b + DQ_POINTS <= count; b += DQ_POINTS) {
        const int32_t *qb = q + 3 * b;
        for (i = 0; i < DQ_VALUES; i++) t[i] = (float)(o[i] + (double)qb[i] * s);
        for (i = 0; i < DQ_POINTS; i++) {
            float *d = xyz + 3 * (size_t)perm[b + i];
            d[0] = t[3 * i];
            d[1] = t[3 * i + 1];
            d[2] = t[3 * i + 2];
        }
    }
    for (; b < count; b++) {
        float *d = xyz + 3 * (size_t)perm[b];
        d[0] = (float)(o[0] + (double)q[3 * b] * s);
        d[1] = (float)(o[1] + (double)q[3 * b + 1] * s);
        d[2] = (float)(o[2] + (double)q[3 * b + 2] * s);
    }
}
