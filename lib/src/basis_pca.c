/* Mean trajectory, covariance and eigen-decomposition of a segment's trajectories
 * (basis_pca.h). The eigen solver is bench/basis_probe.c's (Householder reduction
 * with row-oriented loops, implicit QL), here with the caller's allocator. */
#include "basis_pca.h"

#include <math.h>
#include <string.h>

void ml_basis_mean(const int32_t *frames, uint32_t V, uint32_t S, int32_t *mean)
{
    uint32_t t, v, a;
    for (t = 0; t < S; t++) {
        int64_t sum[3] = { 0, 0, 0 };
        const int32_t *f = frames + (size_t)t * V * 3;
        for (v = 0; v < V; v++)
            for (a = 0; a < 3; a++) sum[a] += f[(size_t)v * 3 + a];
        for (a = 0; a < 3; a++) {
            /* floor(sum / V) and the remainder in [0, V), then round half up */
            int64_t q = sum[a] / (int64_t)V, r = sum[a] - q * (int64_t)V;
            if (r < 0) { q--; r += V; }
            if (2 * r >= (int64_t)V) q++;
            mean[(size_t)a * S + t] = (int32_t)q;
        }
    }
}

#define PANEL_ROWS 128  /* vertices per packed block */

/* c (4 x 4 tile, leading dimension ld) += sum over the rows of x^T y, x and y two
 * packed panels (rows x 4 each). The sixteen sums stay in registers (an array of
 * them went through memory at every row: a store-to-load chain per addition); each
 * still adds its products row by row, a rounded product then a rounded sum, so the
 * SSE2 form gives the doubles the plain one gives where products and sums are not
 * fused (gcc's ISO C modes do not fuse them; x86-64's baseline has no FMA). */
#if (defined(__x86_64__) || defined(__i386__)) && defined(__SSE2__)
#include <emmintrin.h>
static void cov_tile(const double *x, const double *y, uint32_t rows, double *c, size_t ld)
{
    __m128d a00 = _mm_setzero_pd(), a01 = a00, a10 = a00, a11 = a00, a20 = a00, a21 = a00, a30 = a00, a31 = a00;
    uint32_t u;
    for (u = 0; u < rows; u++) {
        const double *xu = x + 4 * (size_t)u, *yu = y + 4 * (size_t)u;
        const __m128d y0 = _mm_loadu_pd(yu), y1 = _mm_loadu_pd(yu + 2);
        __m128d xi = _mm_set1_pd(xu[0]);
        a00 = _mm_add_pd(a00, _mm_mul_pd(xi, y0));
        a01 = _mm_add_pd(a01, _mm_mul_pd(xi, y1));
        xi = _mm_set1_pd(xu[1]);
        a10 = _mm_add_pd(a10, _mm_mul_pd(xi, y0));
        a11 = _mm_add_pd(a11, _mm_mul_pd(xi, y1));
        xi = _mm_set1_pd(xu[2]);
        a20 = _mm_add_pd(a20, _mm_mul_pd(xi, y0));
        a21 = _mm_add_pd(a21, _mm_mul_pd(xi, y1));
        xi = _mm_set1_pd(xu[3]);
        a30 = _mm_add_pd(a30, _mm_mul_pd(xi, y0));
        a31 = _mm_add_pd(a31, _mm_mul_pd(xi, y1));
    }
    _mm_storeu_pd(c, _mm_add_pd(_mm_loadu_pd(c), a00));
    _mm_storeu_pd(c + 2, _mm_add_pd(_mm_loadu_pd(c + 2), a01));
    _mm_storeu_pd(c + ld, _mm_add_pd(_mm_loadu_pd(c + ld), a10));
    _mm_storeu_pd(c + ld + 2, _mm_add_pd(_mm_loadu_pd(c + ld + 2), a11));
    _mm_storeu_pd(c + 2 * ld, _mm_add_pd(_mm_loadu_pd(c + 2 * ld), a20));
    _mm_storeu_pd(c + 2 * ld + 2, _mm_add_pd(_mm_loadu_pd(c + 2 * ld + 2), a21));
    _mm_storeu_pd(c + 3 * ld, _mm_add_pd(_mm_loadu_pd(c + 3 * ld), a30));
    _mm_storeu_pd(c + 3 * ld + 2, _mm_add_pd(_mm_loadu_pd(c + 3 * ld + 2), a31));
}
#else
static void cov_tile(const double *x, const double *y, uint32_t rows, double *c, size_t ld)
{
    double acc[4][4];
    uint32_t u, i, j;
    memset(acc, 0, sizeof acc);
    for (u = 0; u < rows; u++) {
        const double *xu = x + 4 * (size_t)u, *yu = y + 4 * (size_t)u;
        for (i = 0; i < 4; i++)
            for (j = 0; j < 4; j++) acc[i][j] += xu[i] * yu[j];
    }
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) c[i * ld + j] += acc[i][j];
}
#endif

uint32_t ml_basis_covariance(const ml_allocator *a, const int32_t *frames, uint32_t V, uint32_t S,
                             const int32_t *mean, uint32_t step, double *C)
{
    const uint32_t n = 3 * S, np = (n + 3) & ~3u, panels = np / 4;
    double *P, *Cp;
    uint32_t used = 0, v0, i, j;
    if (S == 0 || S > ML_BASIS_MAX_FRAMES || step == 0 || V == 0) return 0;
    P = ml_alloc_zeroed(a, (size_t)np * PANEL_ROWS, sizeof(double));
    Cp = ml_alloc_zeroed(a, (size_t)np * np, sizeof(double));
    if (!P || !Cp) { ml_free(a, P); ml_free(a, Cp); return 0; }
    for (v0 = 0; v0 < V; ) {
        uint32_t rows = 0, t, ax, r, pi, pj;
        uint32_t vlist[PANEL_ROWS];
        for (; v0 < V && rows < PANEL_ROWS; v0 += step) {
            vlist[rows++] = v0;
            if (V - v0 <= step) { v0 = V; break; }
        }
        /* pack: panel p holds indices 4p..4p+3, row r at P[(p * PANEL_ROWS + r) * 4] */
        for (t = 0; t < S; t++) {
            const int32_t *f = frames + (size_t)t * V * 3;
            for (r = 0; r < rows; r++)
                for (ax = 0; ax < 3; ax++) {
                    const uint32_t idx = ax * S + t;
                    P[((size_t)(idx >> 2) * PANEL_ROWS + r) * 4 + (idx & 3)] =
                        (double)((int64_t)f[(size_t)vlist[r] * 3 + ax] - mean[idx]);
                }
        }
        for (pi = 0; pi < panels; pi++)
            for (pj = 0; pj <= pi; pj++)
                cov_tile(P + (size_t)pi * PANEL_ROWS * 4, P + (size_t)pj * PANEL_ROWS * 4, rows,
                         Cp + (size_t)pi * 4 * np + (size_t)pj * 4, np);
        used += rows;
    }
    for (i = 0; i < n; i++)
        for (j = 0; j <= i; j++) {
            /* tiles on the diagonal are full; above it only the tiles' parts */
            const double c = Cp[(size_t)i * np + j];
            C[(size_t)i * n + j] = c;
            C[(size_t)j * n + i] = c;
        }
    ml_free(a, P);
    ml_free(a, Cp);
    return used;
}

/* Householder reduction of the symmetric z (n x n, row-major) to tridiagonal form:
 * d the diagonal, e the subdiagonal (e[i] couples i-1 and i), z the orthogonal
 * matrix (columns). Every inner loop runs along rows. */
static void tred2(double *z, uint32_t n, double *d, double *e, double *g_scratch)
{
    int i, j, k, l, N = (int)n;
    double scale, hh, h, g, f;
#define Z(r, c) z[(size_t)(r) * n + (size_t)(c)]
    for (i = N - 1; i > 0; i--) {
        l = i - 1;
        h = scale = 0.0;
        if (l > 0) {
            for (k = 0; k < i; k++) scale += fabs(Z(i, k));
            if (scale == 0.0) e[i] = Z(i, l);
            else {
                double *zi = z + (size_t)i * n;
                for (k = 0; k < i; k++) { zi[k] /= scale; h += zi[k] * zi[k]; }
                f = zi[l];
                g = f >= 0.0 ? -sqrt(h) : sqrt(h);
                e[i] = scale * g;
                h -= f * g;
                zi[l] = f - g;
                /* e = A u / h over the lower triangle, by rows */
                for (j = 0; j < i; j++) e[j] = 0.0;
                for (j = 0; j < i; j++) {
                    const double *zj = z + (size_t)j * n;
                    const double uj = zi[j];
                    double s = 0.0;
                    for (k = 0; k < j; k++) { s += zj[k] * zi[k]; e[k] += zj[k] * uj; }
                    e[j] += s + zj[j] * uj;
                }
                f = 0.0;
                for (j = 0; j < i; j++) {
                    Z(j, i) = zi[j] / h;
                    e[j] /= h;
                    f += e[j] * zi[j];
                }
                hh = f / (h + h);
                for (j = 0; j < i; j++) {
                    double *zj = z + (size_t)j * n;
                    f = zi[j];
                    e[j] = g = e[j] - hh * f;
                    for (k = 0; k <= j; k++) zj[k] -= (f * e[k] + g * zi[k]);
                }
            }
        } else e[i] = Z(i, l);
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    for (i = 0; i < N; i++) {
        if (d[i] != 0.0) {
            /* g[j] = sum_k z[i][k] z[k][j]; z[k][j] -= g[j] z[k][i], by rows */
            for (j = 0; j < i; j++) g_scratch[j] = 0.0;
            for (k = 0; k < i; k++) {
                const double w = Z(i, k), *zk = z + (size_t)k * n;
                for (j = 0; j < i; j++) g_scratch[j] += w * zk[j];
            }
            for (k = 0; k < i; k++) {
                double *zk = z + (size_t)k * n;
                const double w = zk[i];
                for (j = 0; j < i; j++) zk[j] -= g_scratch[j] * w;
            }
        }
        d[i] = Z(i, i);
        Z(i, i) = 1.0;
        for (j = 0; j < i; j++) Z(j, i) = Z(i, j) = 0.0;
    }
#undef Z
}

/* Implicit QL on the tridiagonal (d, e from tred2); zt holds the eigenvectors as
 * rows (the transpose of tred2's z). Returns 0 if it did not converge. */
static int tqli(double *d, double *e, uint32_t n, double *zt)
{
    int m, l, iter, i, N = (int)n;
    uint32_t k;
    double s, r, p, g, f, dd, c, b, norm = 0.0;
    for (i = 1; i < N; i++) e[i - 1] = e[i];
    e[N - 1] = 0.0;
    /* an off-diagonal entry below rounding of the matrix's norm is zero too: a
     * relative test alone never ends on clusters of (near) zero eigenvalues, which
     * every rank-deficient covariance has (fewer vertices than 3S, static parts) */
    for (i = 0; i < N; i++) {
        const double t = fabs(d[i]) + fabs(e[i]);
        if (t > norm) norm = t;
    }
    for (l = 0; l < N; l++) {
        iter = 0;
        do {
            for (m = l; m < N - 1; m++) {
                dd = fabs(d[m]) + fabs(d[m + 1]);
                if (fabs(e[m]) <= 2.2e-16 * dd || fabs(e[m]) <= 2.2e-16 * norm) break;
            }
            if (m != l) {
                if (iter++ == 60) return 0;
                g = (d[l + 1] - d[l]) / (2.0 * e[l]);
                r = hypot(g, 1.0);
                g = d[m] - d[l] + e[l] / (g + (g >= 0.0 ? fabs(r) : -fabs(r)));
                s = c = 1.0;
                p = 0.0;
                for (i = m - 1; i >= l; i--) {
                    double *zi, *zi1;
                    f = s * e[i];
                    b = c * e[i];
                    e[i + 1] = (r = hypot(f, g));
                    if (r == 0.0) { d[i + 1] -= p; e[m] = 0.0; break; }
                    s = f / r;
                    c = g / r;
                    g = d[i + 1] - p;
                    r = (d[i] - g) * s + 2.0 * c * b;
                    d[i + 1] = g + (p = s * r);
                    g = c * r - b;
                    zi = zt + (size_t)i * n;
                    zi1 = zi + n;
                    for (k = 0; k < n; k++) {
                        f = zi1[k];
                        zi1[k] = s * zi[k] + c * f;
                        zi[k] = c * zi[k] - s * f;
                    }
                }
                if (r == 0.0 && i >= l) continue;
                d[l] -= p;
                e[l] = g;
                e[m] = 0.0;
            }
        } while (m != l);
    }
    return 1;
}

int ml_basis_eigen(const ml_allocator *a, double *C, uint32_t n, uint32_t K, double *vec, double *val)
{
    double *d, *e, *g, *zt;
    uint32_t *idx, i, j;
    int ok;
    if (n == 0 || K == 0 || K > n) return ML_ERR_INVALID_ARGUMENT;
    d = ml_alloc_array(a, n, sizeof(double));
    e = ml_alloc_array(a, n, sizeof(double));
    g = ml_alloc_array(a, n, sizeof(double));
    zt = ml_alloc_array(a, (size_t)n * n, sizeof(double));
    idx = ml_alloc_array(a, n, sizeof(uint32_t));
    if (!d || !e || !g || !zt || !idx) {
        ml_free(a, d); ml_free(a, e); ml_free(a, g); ml_free(a, zt); ml_free(a, idx);
        return ML_ERR_OUT_OF_MEMORY;
    }
    tred2(C, n, d, e, g);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) zt[(size_t)i * n + j] = C[(size_t)j * n + i];
    ok = tqli(d, e, n, zt);
    if (ok) {
        for (i = 0; i < n; i++) idx[i] = i;
        for (i = 0; i < K; i++) {   /* partial selection sort, descending, deterministic */
            uint32_t best = i, big = 0;
            double *row = vec + (size_t)i * n, m = -1.0;
            for (j = i + 1; j < n; j++) if (d[idx[j]] > d[idx[best]]) best = j;
            j = idx[i]; idx[i] = idx[best]; idx[best] = j;
            val[i] = d[idx[i]];
            memcpy(row, zt + (size_t)idx[i] * n, n * sizeof(double));
            for (j = 0; j < n; j++) if (fabs(row[j]) > m) { m = fabs(row[j]); big = j; }
            if (row[big] < 0.0)
                for (j = 0; j < n; j++) row[j] = -row[j];
        }
    }
    ml_free(a, d); ml_free(a, e); ml_free(a, g); ml_free(a, zt); ml_free(a, idx);
    return ok ? ML_OK : ML_ERR_INVALID_ARGUMENT;
}
