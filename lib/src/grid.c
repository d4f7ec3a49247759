#include "grid.h"

#include <math.h>
#include <string.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "cpu_features.h"
#if defined(ML_CPU_DISPATCH)
#include <immintrin.h>
#define ML_GRID_AVX512 1
#endif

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

/* One value, as the format defines it: round((x - origin) / step) by the reciprocal,
 * 0 when it is not finite or leaves the grid. */
static int quantize_value(float x, float origin, double inv, int32_t *out)
{
    const double v = ((double)x - (double)origin) * inv;
    double w;
    int64_t r;
    if (!(v > -(double)ML_GRID_LIMIT && v < (double)ML_GRID_LIMIT)) return 0; /* NaN too */
    /* floor(v + 0.5) without a call to floor (a library call without SSE4.1):
     * truncation toward zero, one down where that rounded a negative value up */
    w = v + 0.5;
    r = (int64_t)w;
    r -= (double)r > w;
    if (r <= -(int64_t)ML_GRID_LIMIT || r >= (int64_t)ML_GRID_LIMIT) return 0;
    *out = (int32_t)r;
    return 1;
}

#if defined(__SSE2__)
/* quantize_value on two values at a time, 3 * count of them from xyz (origin o0 o1
 * o2 repeating); returns how many it did (a multiple of 6, so the scalar loop
 * goes on at an x), or 0 at the first pair that fails (the scalar loop then finds
 * it again and stops there). The same IEEE operations: the subtraction, product and
 * sum in double, truncation to int32 (|v + 0.5| < 2^24 + 1 once in range) and the
 * correction by the comparison. */
static size_t quantize_sse2(const float o[3], double inv, const float *xyz, size_t n, int32_t *out)
{
    const __m128d oa = _mm_set_pd((double)o[1], (double)o[0]), ob = _mm_set_pd((double)o[0], (double)o[2]);
    const __m128d oc = _mm_set_pd((double)o[2], (double)o[1]), vinv = _mm_set1_pd(inv), half = _mm_set1_pd(0.5);
    const __m128d lim = _mm_set1_pd((double)ML_GRID_LIMIT), nlim = _mm_set1_pd(-(double)ML_GRID_LIMIT);
    size_t i;
    for (i = 0; i + 6 <= n; i += 6) {
        const __m128d org[3] = { oa, ob, oc };
        __m128i r[3];
        int k, bad = 0;
        for (k = 0; k < 3; k++) {
            const __m128d x = _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64((const __m128i *)(xyz + i + 2 * k))));
            const __m128d v = _mm_mul_pd(_mm_sub_pd(x, org[k]), vinv), w = _mm_add_pd(v, half);
            const __m128i t = _mm_cvttpd_epi32(w);
            /* all ones in each 64-bit half where truncation rounded up: -1 in its int32 */
            const __m128i up = _mm_castpd_si128(_mm_cmpgt_pd(_mm_cvtepi32_pd(t), w));
            bad |= _mm_movemask_pd(_mm_and_pd(_mm_cmpgt_pd(v, nlim), _mm_cmplt_pd(v, lim))) != 3;
            r[k] = _mm_add_epi32(t, _mm_shuffle_epi32(up, _MM_SHUFFLE(3, 3, 2, 0)));
        }
        if (bad) return 0;
        for (k = 0; k < 3; k++) {
            /* |r| < ML_GRID_LIMIT: r + (L - 1) in [0, 2L - 2], an unsigned test */
            const __m128i off = _mm_add_epi32(r[k], _mm_set1_epi32(ML_GRID_LIMIT - 1));
            const __m128i over = _mm_cmpgt_epi32(off, _mm_set1_epi32(2 * ML_GRID_LIMIT - 2));
            if ((_mm_movemask_epi8(over) & 0xFF) != 0 ||
                (_mm_movemask_epi8(_mm_cmplt_epi32(off, _mm_setzero_si128())) & 0xFF) != 0) return 0;
        }
        for (k = 0; k < 3; k++) _mm_storel_epi64((__m128i *)(out + i + 2 * k), r[k]);
    }
    return i;
}
#endif

int ml_grid_quantize(const ml_grid *g, const float *xyz, size_t count, int32_t *out)
{
    const double inv = 1.0 / (double)g->step;
    const size_t n = 3 * count;
    size_t i = 0;
#if defined(__SSE2__)
    i = quantize_sse2(g->origin, inv, xyz, n, out);
#endif
    for (; i < n; i++)
        if (!quantize_value(xyz[i], g->origin[i % 3], inv, out + i)) return 0;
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

#if defined(ML_GRID_AVX512)
/* A block of DQ_VALUES values in AVX-512F: eight doubles a vector, the same
 * conversions, multiply and add (each exact or correctly rounded as in C), so the
 * same floats. */
__attribute__((target("avx2,avx512f"))) static void dequantize_block_avx512(const double o[DQ_VALUES], double s,
                                                                           const int32_t *q, float *xyz)
{
    const __m512d sv = _mm512_set1_pd(s);
    int i;
    for (i = 0; i < DQ_VALUES; i += 8) {
        const __m512d v = _mm512_cvtepi32_pd(_mm256_loadu_si256((const __m256i *)(const void *)(q + i)));
        _mm256_storeu_ps(xyz + i, _mm512_cvtpd_ps(_mm512_add_pd(_mm512_loadu_pd(o + i), _mm512_mul_pd(v, sv))));
    }
}
#endif

static void dequantize_block(const double o[DQ_VALUES], double s, const int32_t *q, float *xyz, int wide)
{
    size_t i;
#if defined(ML_GRID_AVX512)
    if (wide) { dequantize_block_avx512(o, s, q, xyz); return; }
#endif
    (void)wide;
    for (i = 0; i < DQ_VALUES; i++) xyz[i] = (float)(o[i] + (double)q[i] * s);
}

void ml_grid_dequantize(const ml_grid *g, const int32_t *q, size_t count, float *xyz)
{
    const double s = (double)g->step;
    const size_t n = 3 * count;
    const int wide = ml_cpu_avx512f();
    double o[DQ_VALUES];
    size_t b = 0, i;
    origin_pattern(g, o);
    /* q * s is exact in double (24-bit q times 24-bit s), so the result does not
     * depend on whether the compiler fuses the multiply and the add. */
    for (; b + DQ_VALUES <= n; b += DQ_VALUES) dequantize_block(o, s, q + b, xyz + b, wide);
    for (i = 0; b + i < n; i++) xyz[b + i] = (float)(o[i] + (double)q[b + i] * s);
}

void ml_grid_dequantize_gathered(const ml_grid *g, const int32_t *q, size_t count, const uint32_t *from,
                                 float *xyz)
{
    const double s = (double)g->step;
    const int wide = ml_cpu_avx512f();
    double o[DQ_VALUES];
    int32_t t[DQ_VALUES];
    size_t b = 0, i;
    origin_pattern(g, o);
    /* The output written in order, each block of points gathered first from the
     * coded order (q is the decoder's frame, warm in the cache): no scattered
     * stores, and no pass to bring the output's lines in first, which the scattered
     * stores needed. */
    for (; b + DQ_POINTS <= count; b += DQ_POINTS) {
        float *xb = xyz + 3 * b;
        for (i = 0; i < DQ_POINTS; i++) memcpy(t + 3 * i, q + 3 * (size_t)from[b + i], 3 * sizeof(int32_t));
        dequantize_block(o, s, t, xb, wide);
    }
    for (; b < count; b++) {
        const int32_t *p = q + 3 * (size_t)from[b];
        xyz[3 * b] = (float)(o[0] + (double)p[0] * s);
        xyz[3 * b + 1] = (float)(o[1] + (double)p[1] * s);
        xyz[3 * b + 2] = (float)(o[2] + (double)p[2] * s);
    }
}
