/* The basis encoder's open-loop projections (basis_project.h). */
#include "basis_project.h"

#include "cpu_features.h"

#if defined(ML_CPU_DISPATCH)
#include <immintrin.h>
#endif

/* One trajectory (converted to doubles in d) on vectors j0 .. j1 - 1, four vectors
 * at a time: four independent sums, each still in index order. */
static void project_plain(const double *d, uint32_t n, const double *vec, uint32_t j0, uint32_t j1, float *out,
                          size_t out_stride)
{
    uint32_t i, j;
    for (j = j0; j + 4 <= j1; j += 4) {
        const double *u0 = vec + (size_t)j * n, *u1 = u0 + n, *u2 = u1 + n, *u3 = u2 + n;
        double c0 = 0.0, c1 = 0.0, c2 = 0.0, c3 = 0.0;
        for (i = 0; i < n; i++) {
            const double di = d[i];
            c0 += di * u0[i];
            c1 += di * u1[i];
            c2 += di * u2[i];
            c3 += di * u3[i];
        }
        out[(size_t)(j - j0) * out_stride] = (float)c0;
        out[(size_t)(j + 1 - j0) * out_stride] = (float)c1;
        out[(size_t)(j + 2 - j0) * out_stride] = (float)c2;
        out[(size_t)(j + 3 - j0) * out_stride] = (float)c3;
    }
    for (; j < j1; j++) {
        const double *u = vec + (size_t)j * n;
        double c = 0.0;
        for (i = 0; i < n; i++) c += d[i] * u[i];
        out[(size_t)(j - j0) * out_stride] = (float)c;
    }
}

#if defined(ML_CPU_DISPATCH)
#define ML_PROJECT_TARGET __attribute__((target("avx2")))

/* ML_BASIS_PROJECT_ROWS (16: four registers) trajectories at once, transposed into
 * t[i * 16 + r] (zeros past nb): per
 * index i, four loads of four trajectories' values, shared by two vectors' sums.
 * mul then add (no fused multiply-add: the plain loop rounds the product first). */
ML_PROJECT_TARGET static void project_avx2(const double *t, uint32_t nb, uint32_t n, const double *vec, uint32_t j0,
                                           uint32_t j1, float *out, size_t out_stride)
{
    double lanes[16];
    uint32_t i, j, r;
    for (j = j0; j < j1; j += 2) {
        const int two = j + 1 < j1;
        const double *u0 = vec + (size_t)j * n, *u1 = two ? u0 + n : u0;
        __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0, b0 = a0, b1 = a0, b2 = a0, b3 = a0;
        for (i = 0; i < n; i++) {
            const double *ti = t + (size_t)i * 16;
            const __m256d x0 = _mm256_loadu_pd(ti), x1 = _mm256_loadu_pd(ti + 4);
            const __m256d x2 = _mm256_loadu_pd(ti + 8), x3 = _mm256_loadu_pd(ti + 12);
            const __m256d w0 = _mm256_broadcast_sd(u0 + i), w1 = _mm256_broadcast_sd(u1 + i);
            a0 = _mm256_add_pd(a0, _mm256_mul_pd(x0, w0));
            a1 = _mm256_add_pd(a1, _mm256_mul_pd(x1, w0));
            a2 = _mm256_add_pd(a2, _mm256_mul_pd(x2, w0));
            a3 = _mm256_add_pd(a3, _mm256_mul_pd(x3, w0));
            b0 = _mm256_add_pd(b0, _mm256_mul_pd(x0, w1));
            b1 = _mm256_add_pd(b1, _mm256_mul_pd(x1, w1));
            b2 = _mm256_add_pd(b2, _mm256_mul_pd(x2, w1));
            b3 = _mm256_add_pd(b3, _mm256_mul_pd(x3, w1));
        }
        _mm256_storeu_pd(lanes, a0); _mm256_storeu_pd(lanes + 4, a1);
        _mm256_storeu_pd(lanes + 8, a2); _mm256_storeu_pd(lanes + 12, a3);
        for (r = 0; r < nb; r++) out[(size_t)(j - j0) * out_stride + r] = (float)lanes[r];
        if (!two) break;
        _mm256_storeu_pd(lanes, b0); _mm256_storeu_pd(lanes + 4, b1);
        _mm256_storeu_pd(lanes + 8, b2); _mm256_storeu_pd(lanes + 12, b3);
        for (r = 0; r < nb; r++) out[(size_t)(j + 1 - j0) * out_stride + r] = (float)lanes[r];
    }
}
#endif

void ml_basis_project_block(const int64_t *blk, uint32_t nb, uint32_t n, const double *vec, uint32_t j0,
                            uint32_t j1, float *out, size_t out_stride, double *scratch, int isa)
{
    uint32_t r, i;
#if defined(ML_CPU_DISPATCH)
    if (isa) {
        for (i = 0; i < n; i++)
            for (r = 0; r < ML_BASIS_PROJECT_ROWS; r++)
                scratch[(size_t)i * ML_BASIS_PROJECT_ROWS + r] = r < nb ? (double)blk[(size_t)r * n + i] : 0.0;
        project_avx2(scratch, nb, n, vec, j0, j1, out, out_stride);
        return;
    }
#endif
    (void)isa;
    for (r = 0; r < nb; r++) {
        for (i = 0; i < n; i++) scratch[i] = (double)blk[(size_t)r * n + i];
        project_plain(scratch, n, vec, j0, j1, out + r, out_stride);
    }
}
