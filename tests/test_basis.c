/* The basis mode's transform (lib/src/basis_pca.h, basis_transform.h): the eigen
 * solver on known matrices (diagonal, rotated diagonal, repeated eigenvalues, a
 * random SPD matrix: A v = lambda v, orthonormality, order, sign convention); the
 * mean and the blocked covariance against the plain sums; the fixed point of unit
 * vectors and the field rules; every reconstruction path against the scalar
 * reference on random and extreme inputs (largest magnitudes, k = 0, S = 1, V = 1,
 * partial blocks, frame ranges); the exact integer projections; a synthetic rank-3
 * animation reconstructed within the quantization bound. make check runs it under
 * ASan and UBSan. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "basis_pca.h"
#include "basis_project.h"
#include "basis_transform.h"
#include "basis_residual.h"
#include "cpu_features.h"
#include "quantizer.h"

static ml_allocator alloc_default(void) { return ml_allocator_resolve(NULL); }

static double unif(uint64_t *s) { return (double)(test_rng_next(s) >> 11) * (1.0 / 9007199254740992.0); }

/* A random orthogonal matrix (n x n, rows) by Gram-Schmidt of random rows. */
static void random_orthogonal(double *Q, uint32_t n, uint64_t *s)
{
    uint32_t i, j, l;
    for (i = 0; i < n; i++) {
        double *q = Q + (size_t)i * n, nn = 0;
        int pass;
        for (j = 0; j < n; j++) q[j] = unif(s) - 0.5;
        for (pass = 0; pass < 2; pass++)
            for (l = 0; l < i; l++) {
                const double *p = Q + (size_t)l * n;
                double d = 0;
                for (j = 0; j < n; j++) d += p[j] * q[j];
                for (j = 0; j < n; j++) q[j] -= d * p[j];
            }
        for (j = 0; j < n; j++) nn += q[j] * q[j];
        nn = sqrt(nn);
        for (j = 0; j < n; j++) q[j] /= nn;
    }
}

/* Checks the K eigenpairs of A (n x n) from ml_basis_eigen: residuals, orthonormality,
 * descending order, sign convention, and (expected != NULL) the values. */
static void check_eigen(const char *name, const double *A, uint32_t n, uint32_t K, const double *expected)
{
    const ml_allocator a = alloc_default();
    double *C = malloc((size_t)n * n * sizeof(double)), *vec = malloc((size_t)K * n * sizeof(double));
    double *val = malloc(K * sizeof(double)), anorm = 0, worst_res = 0, worst_orth = 0, worst_val = 0;
    uint32_t i, j, l;
    int order = 1, sign = 1;
    memcpy(C, A, (size_t)n * n * sizeof(double));
    for (i = 0; i < n * n; i++) if (fabs(A[i]) > anorm) anorm = fabs(A[i]);
    CHECK_MSG(ml_basis_eigen(&a, C, n, K, vec, val) == ML_OK, "%s: solver failed", name);
    for (j = 0; j < K; j++) {
        const double *v = vec + (size_t)j * n;
        double big = -1, bigv = 0;
        for (i = 0; i < n; i++) {
            double s = 0;
            for (l = 0; l < n; l++) s += A[(size_t)i * n + l] * v[l];
            if (fabs(s - val[j] * v[i]) > worst_res) worst_res = fabs(s - val[j] * v[i]);
            if (fabs(v[i]) > big + 1e-12) { big = fabs(v[i]); bigv = v[i]; }
        }
        if (bigv < 0) sign = 0;
        for (l = 0; l <= j; l++) {
            const double *w = vec + (size_t)l * n;
            double d = 0;
            for (i = 0; i < n; i++) d += v[i] * w[i];
            d -= l == j ? 1.0 : 0.0;
            if (fabs(d) > worst_orth) worst_orth = fabs(d);
        }
        if (j && val[j] > val[j - 1]) order = 0;
        if (expected && fabs(val[j] - expected[j]) > worst_val) worst_val = fabs(val[j] - expected[j]);
    }
    CHECK_MSG(worst_res <= 1e-10 * (anorm > 1 ? anorm : 1) * n, "%s: |Av - lv| = %g", name, worst_res);
    CHECK_MSG(worst_orth <= 1e-11 * n, "%s: orthonormality off by %g", name, worst_orth);
    CHECK_MSG(order, "%s: eigenvalues not descending", name);
    CHECK_MSG(sign, "%s: largest entry of a vector negative", name);
    CHECK_MSG(worst_val <= 1e-10 * (anorm > 1 ? anorm : 1) * n, "%s: eigenvalue off by %g", name, worst_val);
    free(C); free(vec); free(val);
}

/* A = Q^T diag(d) Q */
static void rotated(double *A, const double *d, uint32_t n, uint64_t *s)
{
    double *Q = malloc((size_t)n * n * sizeof(double));
    uint32_t i, j, l;
    random_orthogonal(Q, n, s);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            double x = 0;
            for (l = 0; l < n; l++) x += Q[(size_t)l * n + i] * d[l] * Q[(size_t)l * n + j];
            A[(size_t)i * n + j] = x;
        }
    free(Q);
}

static int cmp_desc(const void *x, const void *y)
{
    const double a = *(const double *)x, b = *(const double *)y;
    return a < b ? 1 : a > b ? -1 : 0;
}

static void test_eigen(void)
{
    uint64_t s = 11;
    const uint32_t n = 24;
    double *A = calloc((size_t)n * n, sizeof(double)), d[24], e[24];
    uint32_t i, j, l;
    /* diagonal, unsorted entries: the vectors are unit vectors with +1 */
    for (i = 0; i < n; i++) { d[i] = (double)((i * 7) % n) - 5.0; A[(size_t)i * n + i] = d[i]; }
    memcpy(e, d, sizeof d);
    qsort(e, n, sizeof(double), cmp_desc);
    check_eigen("diagonal", A, n, n, e);
    {
        const ml_allocator a = alloc_default();
        double C[9] = { 1, 0, 0, 0, 5, 0, 0, 0, 3 }, vec[9], val[3];
        CHECK(ml_basis_eigen(&a, C, 3, 3, vec, val) == ML_OK);
        CHECK(val[0] == 5 && val[1] == 3 && val[2] == 1);
        CHECK(vec[1] == 1.0 && vec[5] == 1.0 && vec[6] == 1.0);
        C[0] = 2;
        CHECK(ml_basis_eigen(&a, C, 1, 1, vec, val) == ML_OK && val[0] == 2 && vec[0] == 1.0);
        CHECK(ml_basis_eigen(&a, C, 3, 4, vec, val) == ML_ERR_INVALID_ARGUMENT);
    }
    /* rotated diagonal */
    for (i = 0; i < n; i++) d[i] = 100.0 * unif(&s) - 20.0;
    rotated(A, d, n, &s);
    memcpy(e, d, sizeof d);
    qsort(e, n, sizeof(double), cmp_desc);
    check_eigen("rotated diagonal", A, n, n, e);
    check_eigen("rotated diagonal, top 5", A, n, 5, e);
    /* repeated eigenvalues */
    for (i = 0; i < n; i++) d[i] = i < 6 ? 3.0 : i < 12 ? 1.0 : i < 20 ? 0.5 : 0.0;
    rotated(A, d, n, &s);
    memcpy(e, d, sizeof d);
    check_eigen("repeated eigenvalues", A, n, n, e);
    /* a random SPD matrix M M^T + I, larger */
    {
        const uint32_t m = 70;
        double *M = malloc((size_t)m * m * sizeof(double)), *B = malloc((size_t)m * m * sizeof(double));
        for (i = 0; i < m * m; i++) M[i] = unif(&s) * 2 - 1;
        for (i = 0; i < m; i++)
            for (j = 0; j < m; j++) {
                double x = i == j ? 1.0 : 0.0;
                for (l = 0; l < m; l++) x += M[(size_t)i * m + l] * M[(size_t)j * m + l];
                B[(size_t)i * m + j] = x;
            }
        check_eigen("random SPD", B, m, m, NULL);
        check_eigen("random SPD, top 10", B, m, 10, NULL);
        free(M); free(B);
    }
    free(A);
}

static void test_mean_covariance(void)
{
    const ml_allocator a = alloc_default();
    uint64_t s = 3;
    const uint32_t V = 301, S = 5, n = 15;
    int32_t *fr = malloc((size_t)V * S * 3 * sizeof(int32_t)), mean[15];
    double *C = malloc(n * n * sizeof(double)), *R = malloc(n * n * sizeof(double));
    uint32_t v, t, ax, i, j, step;
    {   /* rounding: half up, negative sums floor */
        int32_t f2[6] = { 1, -1, -3, 2, -2, -4 }, m2[3];   /* one frame, two vertices */
        ml_basis_mean(f2, 2, 1, m2);
        CHECK(m2[0] == 2 && m2[1] == -1 && m2[2] == -3);   /* 1.5 -> 2, -1.5 -> -1, -3.5 -> -3 */
    }
    for (i = 0; i < V * S * 3; i++) fr[i] = (int32_t)(test_rng_next(&s) % 20001) - 10000;
    ml_basis_mean(fr, V, S, mean);
    for (t = 0; t < S; t++)
        for (ax = 0; ax < 3; ax++) {
            int64_t sum = 0;
            for (v = 0; v < V; v++) sum += fr[((size_t)t * V + v) * 3 + ax];
            CHECK(mean[ax * S + t] == (int32_t)floor((double)sum / V + 0.5));
        }
    for (step = 1; step <= 7; step += 3) {
        uint32_t used;
        memset(R, 0, n * n * sizeof(double));
        for (v = 0; v < V; v += step) {
            double dv[15];
            for (t = 0; t < S; t++)
                for (ax = 0; ax < 3; ax++) dv[ax * S + t] = fr[((size_t)t * V + v) * 3 + ax] - mean[ax * S + t];
            for (i = 0; i < n; i++)
                for (j = 0; j < n; j++) R[i * n + j] += dv[i] * dv[j];
        }
        used = ml_basis_covariance(&a, fr, V, S, mean, step, C);
        CHECK(used == (V + step - 1) / step);
        /* integers below 2^53 throughout: both orders are exact */
        CHECK_MSG(memcmp(C, R, n * n * sizeof(double)) == 0, "covariance, step %u", step);
    }
    CHECK(ml_basis_covariance(&a, fr, V, 0, mean, 1, C) == 0);
    CHECK(ml_basis_covariance(&a, fr, V, S, mean, 0, C) == 0);
    free(fr); free(C); free(R);
}

static void test_quantize_vector(void)
{
    uint64_t s = 5;
    const uint32_t n = 3 * 1024;
    double *u = malloc(n * sizeof(double));
    int32_t *beta = malloc(n * sizeof(int32_t));
    uint32_t bits, i, trial;
    for (trial = 0; trial < 6; trial++) {
        double nn = 0;
        for (i = 0; i < n; i++) { u[i] = trial == 5 ? 1.0 : unif(&s) - 0.5; if (trial == 4 && i) u[i] = 0; nn += u[i] * u[i]; }
        for (i = 0; i < n; i++) u[i] /= sqrt(nn);
        for (bits = ML_BASIS_BITS_MIN; bits <= ML_BASIS_BITS_MAX; bits++) {
            const int e = ml_basis_quantize_vector(u, n, bits, beta);
            const int32_t lim = (1 << (bits - 1)) - 1;
            int in = 1, close = 1, maximal = 0;
            for (i = 0; i < n; i++) {
                if (beta[i] > lim || beta[i] < -lim) in = 0;
                if (fabs(beta[i] - ldexp(u[i], e)) > 0.5) close = 0;
                if (floor(fabs(ldexp(u[i], e + 1)) + 0.5) > lim) maximal = 1;
            }
            CHECK_MSG(in && close && maximal, "bits %u trial %u: e = %d", bits, trial, e);
            CHECK(e >= (int)bits - 2 && e <= (int)bits + 4);
        }
    }
    for (i = 0; i < n; i++) u[i] = 0;
    CHECK(ml_basis_quantize_vector(u, n, 8, beta) == 0 && beta[0] == 0);
    free(u); free(beta);
}

static void test_field_rules(void)
{
    const ml_allocator a = alloc_default();
    int32_t mean[6] = { 0, 1, -2, 3, (1 << 24) - 1, -((1 << 24) - 1) }, beta[12] = { 0 };
    uint8_t bits[2] = { 16, 4 }, exps[2] = { 0, 0 };
    ml_basis b;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_OK);
    CHECK(b.shift == 0 && b.count == 2 && b.n == 6);
    ml_basis_free(&b, &a);
    CHECK(ml_basis_init(&b, &a, 2, 0, mean, beta, bits, exps) == ML_OK);
    ml_basis_free(&b, &a);
    beta[0] = 32767;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_OK);
    ml_basis_free(&b, &a);
    beta[0] = 32768;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    beta[0] = 0; beta[6] = -8;    /* 4 bits: |beta| <= 7 */
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    beta[6] = -7;
    exps[1] = 15;                  /* E = 15: 16 + 15 - 0 = 31, allowed */
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_OK);
    CHECK(b.shift == 15 && b.scaled[0] == 0 && b.scaled[6] == -7);
    ml_basis_free(&b, &a);
    exps[1] = 16;                  /* 32 */
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    exps[1] = 32;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    exps[1] = 0; bits[1] = 3;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    bits[1] = 17;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    bits[1] = 4;
    mean[3] = 1 << 24;
    CHECK(ml_basis_init(&b, &a, 2, 2, mean, beta, bits, exps) == ML_ERR_CORRUPT);
    mean[3] = 0;
    CHECK(ml_basis_init(&b, &a, 2, 7, mean, beta, bits, exps) == ML_ERR_CORRUPT);  /* k > 3S */
    CHECK(ml_basis_init(&b, &a, 0, 0, mean, beta, bits, exps) == ML_ERR_CORRUPT);
}

/* Random basis of k vectors over S frames; `extreme`: largest magnitudes (16-bit
 * entries at +-32767, the largest shift, means at the grid's ends). */
static int make_basis(ml_basis *b, uint32_t S, uint32_t k, int extreme, uint64_t *s)
{
    const ml_allocator a = alloc_default();
    const uint32_t n = 3 * S;
    int32_t *mean = malloc(n * sizeof(int32_t)), *beta = malloc(((size_t)k * n + 1) * sizeof(int32_t));
    uint8_t *bits = malloc(k + 1), *exps = malloc(k + 1);
    uint32_t i, j;
    int r;
    for (i = 0; i < n; i++)
        mean[i] = extreme ? ((test_rng_next(s) & 1) ? ML_BASIS_GRID_MAX : -ML_BASIS_GRID_MAX)
                          : (int32_t)(test_rng_next(s) % 60001) - 30000;
    for (j = 0; j < k; j++) {
        bits[j] = (uint8_t)(extreme ? (j ? 4 + test_rng_next(s) % 13 : 16) : 4 + test_rng_next(s) % 13);
        exps[j] = (uint8_t)(extreme ? (j == 0 ? 0 : 15) : bits[j] - 2 + test_rng_next(s) % 7);
        for (i = 0; i < n; i++) {
            const int32_t lim = (1 << (bits[j] - 1)) - 1;
            beta[(size_t)j * n + i] = extreme ? ((test_rng_next(s) & 1) ? lim : -lim)
                                              : (int32_t)(test_rng_next(s) % (2 * (uint32_t)lim + 1)) - lim;
        }
    }
    if (extreme && k > 1) exps[0] = 0;   /* E = 15, vector 0 scaled by 2^15: |B'| = 32767 * 2^15 */
    r = ml_basis_init(b, &a, S, k, mean, beta, bits, exps);
    free(mean); free(beta); free(bits); free(exps);
    return r;
}

/* Every path the bound allows (and the 64-bit one always) against the reference,
 * the double path with each kernel this processor runs (isa, down to the build's
 * own): the whole range in one call, then in pieces of 1, 2, 3 and ML_BASIS_BATCH
 * frames (the decoder's batches; the last piece shorter when the range is not a
 * multiple), the paths visited downwards and then back up to the best, so each
 * switch lays the operands out again. */
static uint32_t double_shifted, double_compared;   /* double-path runs by epilogue */
static int isa_seen[3];                            /* double-path kernels run */

static void check_paths(const char *name, const ml_basis *b, const int32_t *coef, size_t stride, uint32_t V,
                        uint32_t t0, uint32_t t1)
{
    static const uint32_t pieces[] = { 0, 1, 2, 3, ML_BASIS_BATCH };
    const ml_allocator a = alloc_default();
    const size_t nout = (size_t)(t1 - t0) * V * 3 + 1;
    int32_t *ref = malloc(nout * sizeof(int32_t)), *got = malloc(nout * sizeof(int32_t));
    ml_basis_plan p;
    uint64_t cref, cgot;
    int path, best, pass, isa, best_isa;
    uint32_t pc, t;
    cref = ml_basis_reconstruct_reference(b, coef, stride, V, t0, t1, ref);
    CHECK(ml_basis_plan_init_all_paths(&p, &a, b, coef, stride, V) == ML_OK);
    best = p.path;
    best_isa = p.isa;
    CHECK(best_isa >= 0 && best_isa <= 2);
    for (pass = 0; pass < 2; pass++)
        for (path = pass ? ML_BASIS_PATH_64 : best; pass ? path <= best : path >= ML_BASIS_PATH_64; path += pass ? 1 : -1)
            for (pc = 0; pc < 5 * 3; pc++) {
                const uint32_t step = pieces[pc % 5] ? pieces[pc % 5] : t1 - t0;
                isa = best_isa - (int)(pc / 5);
                if (isa < 0 || (isa != best_isa && path != ML_BASIS_PATH_DOUBLE)) continue;
                p.path = path;
                p.isa = isa;
                if (path == ML_BASIS_PATH_DOUBLE) {
                    if (p.exact_shift) double_shifted++; else double_compared++;
                    isa_seen[isa] = 1;
                }
                memset(got, 0x55, nout * sizeof(int32_t));
                for (t = t0, cgot = 0; t < t1; t += step) {
                    const uint32_t te = t1 - t < step ? t1 : t + step;
                    cgot += ml_basis_reconstruct(&p, t, te, got + (size_t)(t - t0) * V * 3);
                }
                CHECK_MSG(cgot == cref && memcmp(ref, got, (nout - 1) * sizeof(int32_t)) == 0,
                          "%s: path %d isa %d in pieces of %u differs from the reference (clamped %llu / %llu)", name,
                          path, isa, step, (unsigned long long)cgot, (unsigned long long)cref);
                CHECK_MSG(got[nout - 1] == 0x55555555, "%s: path %d wrote past frame %u", name, path, t1 - 1);
            }
    ml_basis_plan_free(&p, &a);
    free(ref); free(got);
}

static void test_reconstruction(void)
{
    const ml_allocator a = alloc_default();
    uint64_t s = 17;
    struct { uint32_t S, k, V; int extreme; uint32_t cmax; } cs[] = {
        { 16, 8, 200, 0, 1000 },       /* 32-bit path */
        { 16, 8, 200, 0, 1u << 20 },   /* double */
        { 12, 20, 131, 0, 1u << 30 },  /* 64 */
        { 1, 3, 1, 0, 1u << 30 },      /* S = 1, V = 1 */
        { 1, 0, 70, 0, 0 },            /* k = 0 */
        { 5, 15, 64, 0, 1u << 12 },    /* one whole block */
        { 7, 21, 129, 1, 0 },          /* extreme: INT32_MIN/MAX coefficients, largest B', means at the ends */
        { 3, 9, 65, 1, 1u << 30 },
        { 40, 64, 300, 0, 1u << 14 },
        { 256, 32, 70, 0, 1u << 16 },
        /* V not a multiple of the block (4 or 8 vertices), S not one of the batch */
        { 13, 11, 7, 0, 1u << 12 },
        { 9, 27, 9, 0, 1u << 20 },
        { 17, 5, 13, 0, 1u << 30 },
        { 14, 40, 15, 1, 0 },
        { 21, 2, 3, 0, 1000 },
    };
    uint32_t c, i;
    for (c = 0; c < sizeof cs / sizeof cs[0]; c++) {
        ml_basis b;
        const uint32_t k = cs[c].k, V = cs[c].V, S = cs[c].S;
        const size_t stride = V + 3;
        int32_t *coef = malloc(((size_t)k * stride + 1) * sizeof(int32_t));
        char name[64];
        CHECK(make_basis(&b, S, k, cs[c].extreme, &s) == ML_OK);
        for (i = 0; i < k * stride; i++) {
            if (cs[c].cmax == 0) {
                const uint64_t r = test_rng_next(&s) % 3;
                coef[i] = r == 0 ? INT32_MIN : r == 1 ? INT32_MAX : (int32_t)(test_rng_next(&s) >> 32);
            } else
                coef[i] = (int32_t)(test_rng_next(&s) % (2 * (uint64_t)cs[c].cmax + 1)) - (int32_t)cs[c].cmax;
        }
        sprintf(name, "S %u k %u V %u%s", S, k, V, cs[c].extreme ? " extreme" : "");
        check_paths(name, &b, coef, stride, V, 0, S);
        if (S > 2) check_paths(name, &b, coef, stride, V, 1, S - 1);
        check_paths(name, &b, coef, stride, V, S - 1, S);
        {   /* small coefficients on the same basis: the fast paths' bounds */
            for (i = 0; i < k * stride; i++) coef[i] = (int32_t)(test_rng_next(&s) % 5) - 2;
            check_paths(name, &b, coef, stride, V, 0, S);
        }
        free(coef);
        ml_basis_free(&b, &a);
    }
    {   /* the bound's edge: |acc| = 2^31 - 2^14 takes the 32-bit path, 2^31 does not */
        ml_basis b;
        int32_t mean[3] = { 0, 0, 0 }, beta[3] = { 16384, -16384, 1 }, coef[65];
        uint8_t bits = 16, ex = 0;
        ml_basis_plan p;
        int32_t cm;
        CHECK(ml_basis_init(&b, &a, 1, 1, mean, beta, &bits, &ex) == ML_OK);
        for (cm = 131071; cm <= 131072; cm++) {
            for (i = 0; i < 65; i++) coef[i] = (i & 1) ? cm : -cm;
            CHECK(ml_basis_plan_init(&p, &a, &b, coef, 65, 65) == ML_OK);
            CHECK(p.path == (cm == 131071 ? ML_BASIS_PATH_32 : ML_BASIS_PATH_DOUBLE));
            ml_basis_plan_free(&p, &a);
            check_paths("edge", &b, coef, 65, 65, 0, 1);
        }
        ml_basis_free(&b, &a);
    }
    {   /* the double path's edges: E = 15 (vector 1), B'_0 = 2^14 * 2^15 = 2^29, the
         * bound |c_0| 2^29 + 280 + 2^14 (vector 1's term, the bias). |c_0| = 2^16 - 1:
         * below 2^(30+E) = 2^45, the lifted truncation; 2^16: the sums reach 2^45,
         * the comparisons; 2^24 - 1: sums up to 2^53 - 2^29, still the double path,
         * exact; 2^24: the bound reaches 2^53, the 64-bit path. Means of both signs
         * at the grid's ends, results clamped and not. */
        static const int32_t cms[] = { (1 << 16) - 1, 1 << 16, (1 << 24) - 1, 1 << 24 };
        ml_basis b;
        const uint32_t S = 3, V = 11;
        int32_t mean[9], beta[18], coef[2 * 11];
        uint8_t bits[2] = { 16, 4 }, ex[2] = { 0, 15 };
        ml_basis_plan p;
        int32_t cm;
        uint32_t e;
        for (i = 0; i < 3 * S; i++) {
            mean[i] = (i & 1) ? ML_BASIS_GRID_MAX : -ML_BASIS_GRID_MAX + (int32_t)i;
            beta[i] = (i % 3 == 0) ? 16384 : (i % 3 == 1) ? -16384 : 1;
            beta[3 * S + i] = (int32_t)(i % 15) - 7;
        }
        CHECK(ml_basis_init(&b, &a, S, 2, mean, beta, bits, ex) == ML_OK);
        CHECK(b.shift == 15 && b.scaled_max[0] == (1u << 29));
        for (e = 0; e < 4; e++) {
            cm = cms[e];
            for (i = 0; i < V; i++) {
                coef[i] = (i % 3 == 0) ? cm : (i % 3 == 1) ? -cm : (int32_t)i - 5;   /* some stay on the grid */
                coef[V + i] = (int32_t)(i * 7) - 30;
            }
            CHECK(ml_basis_plan_init(&p, &a, &b, coef, V, V) == ML_OK);
            CHECK_MSG(p.path == (e < 3 ? ML_BASIS_PATH_DOUBLE : ML_BASIS_PATH_64) && p.exact_shift == (e == 0),
                      "c %d: path %d, exact_shift %d, bound %llu", cm, p.path, p.exact_shift, (unsigned long long)p.bound);
            ml_basis_plan_free(&p, &a);
            check_paths("double edge", &b, coef, V, V, 0, S);
        }
        ml_basis_free(&b, &a);
    }
    /* both ends of the double path's result were checked: the lifted truncation
     * (ordinary bounds) and the comparisons (bounds near 2^53) */
    CHECK_MSG(double_shifted > 0 && double_compared > 0, "double path epilogues: shifted %u, compared %u",
              double_shifted, double_compared);
    CHECK(isa_seen[0]);   /* the build's own kernel, whatever the processor */
    {   /* an isa the build has no kernel for is the build's own, with its layout */
        ml_basis b;
        int32_t coef[2 * 9];
        CHECK(make_basis(&b, 5, 2, 0, &s) == ML_OK);
        for (i = 0; i < 2 * 9; i++) coef[i] = (int32_t)(test_rng_next(&s) % 200001) - 100000;
        {
            ml_basis_plan p;
            int32_t ref[5 * 9 * 3], got[5 * 9 * 3];
            int isa;
            CHECK(ml_basis_plan_init(&p, &a, &b, coef, 9, 9) == ML_OK);
            p.path = ML_BASIS_PATH_DOUBLE;
            for (isa = -1; isa <= 3; isa += 4) {
                p.isa = isa;
                CHECK(ml_basis_reconstruct(&p, 0, 5, got) == ml_basis_reconstruct_reference(&b, coef, 9, 9, 0, 5, ref));
                CHECK_MSG(memcmp(ref, got, sizeof ref) == 0, "isa %d differs from the reference", isa);
            }
            ml_basis_plan_free(&p, &a);
        }
        ml_basis_free(&b, &a);
    }
    printf("test_basis: double-path kernels run: build's own%s%s\n", isa_seen[1] ? ", AVX2 + FMA" : "",
           isa_seen[2] ? ", AVX-512" : "");
}

/* A trajectory that is exactly c * B'_j / 2^E comes back exactly, and the
 * open-loop coefficient is the rounded least-squares one. */
static void test_coefficients(void)
{
    const ml_allocator a = alloc_default();
    uint64_t s = 23;
    const uint32_t S = 9, n = 27, V = 100, k = 2;
    int32_t mean[27], beta[54], *fr = malloc((size_t)V * S * 3 * sizeof(int32_t)), cf[200], q[200];
    int32_t *rec = malloc((size_t)V * S * 3 * sizeof(int32_t));
    uint8_t bits[2] = { 10, 10 }, exps[2];
    ml_basis b;
    ml_basis_quant qz[2];
    uint32_t v, t, ax, i, j;
    int exact = 1, ls = 1;
    for (i = 0; i < n; i++) { mean[i] = (int32_t)(test_rng_next(&s) % 2001) - 1000; beta[i] = 0; beta[n + i] = 0; }
    for (t = 0; t < S; t++) { beta[t] = 256; beta[n + S + t] = 256; }    /* x and y blocks, e = 8: unit-ish */
    exps[0] = exps[1] = 8;
    CHECK(ml_basis_init(&b, &a, S, k, mean, beta, bits, exps) == ML_OK);
    for (v = 0; v < V; v++) {
        const int32_t c0 = (int32_t)(test_rng_next(&s) % 4001) - 2000, c1 = (int32_t)(test_rng_next(&s) % 41) - 20;
        for (t = 0; t < S; t++) {
            fr[((size_t)t * V + v) * 3 + 0] = mean[t] + c0;
            fr[((size_t)t * V + v) * 3 + 1] = mean[S + t] + c1;
            fr[((size_t)t * V + v) * 3 + 2] = mean[2 * S + t] + (int32_t)(v % 3) - 1;
        }
    }
    CHECK(ml_basis_coefficients(&a, &b, fr, V, k, NULL, cf) == ML_OK);
    for (j = 0; j < k; j++) { qz[j].step = 1; qz[j].rounding = 0; qz[j].offset = 0; }
    CHECK(ml_basis_coefficients(&a, &b, fr, V, k, qz, q) == ML_OK);
    CHECK(ml_basis_reconstruct_reference(&b, q, V, V, 0, S, rec) == 0);
    for (v = 0; v < V; v++) {
        /* x block: c0 * 256 / 2^8 per frame: the coefficient is c0 (norm 3) ... */
        const double d0 = fr[v * 3] - mean[0], d1 = fr[v * 3 + 1] - mean[S];
        /* least squares against beta / 2^8 = 1 per entry, 9 entries: mean of the block */
        if (cf[v] != (int32_t)floor(d0 * 9.0 / 9.0 + 0.5) || cf[V + v] != (int32_t)floor(d1 + 0.5)) ls = 0;
        for (t = 0; t < S; t++)
            for (ax = 0; ax < 2; ax++)
                if (rec[((size_t)t * V + v) * 3 + ax] != fr[((size_t)t * V + v) * 3 + ax]) exact = 0;
    }
    CHECK_MSG(ls, "open-loop coefficients");
    CHECK_MSG(exact, "closed loop with step 1 on an exact combination");
    CHECK(ml_basis_coefficients(&a, &b, fr, V, 3, NULL, cf) == ML_ERR_INVALID_ARGUMENT);
    {   /* rounding half away from zero, by exact division: 3 entries of 1/2^1 */
        int32_t m1[3] = { 0, 0, 0 }, be[3] = { 1, 1, 1 }, f1[3] = { 1, 0, 0 }, c1;
        uint8_t bt = 4, e1 = 0;
        ml_basis b1;
        CHECK(ml_basis_init(&b1, &a, 1, 1, m1, be, &bt, &e1) == ML_OK);
        CHECK(ml_basis_coefficients(&a, &b1, f1, 1, 1, NULL, &c1) == ML_OK && c1 == 0);   /* 1/3 */
        f1[1] = 1;
        CHECK(ml_basis_coefficients(&a, &b1, f1, 1, 1, NULL, &c1) == ML_OK && c1 == 1);   /* 2/3 */
        f1[0] = f1[1] = -1; f1[2] = -1;
        CHECK(ml_basis_coefficients(&a, &b1, f1, 1, 1, NULL, &c1) == ML_OK && c1 == -1);
        ml_basis_free(&b1, &a);
        /* extreme: residuals at the clamp, the largest exponent */
        be[0] = 1; be[1] = 0; be[2] = 0; e1 = 24; bt = 4;
        f1[0] = INT32_MAX; f1[1] = INT32_MIN; f1[2] = 0;
        CHECK(ml_basis_init(&b1, &a, 1, 1, m1, be, &bt, &e1) == ML_OK);
        CHECK(ml_basis_coefficients(&a, &b1, f1, 1, 1, NULL, &c1) == ML_OK && c1 == ML_BASIS_COEF_MAX);
        qz[0].step = 3; qz[0].rounding = 1; qz[0].offset = 1;
        CHECK(ml_basis_coefficients(&a, &b1, f1, 1, 1, qz, &c1) == ML_OK);
        CHECK((uint32_t)c1 <= ml_dequant_limit(3, 1));
        ml_basis_free(&b1, &a);
    }
    ml_basis_free(&b, &a);
    free(fr); free(rec);
}

/* A rank-3 animation: mean + three smooth modes with per-vertex weights, rounded
 * to the grid. Analysis, 16-bit basis, closed-loop coefficients at step 1 and 6,
 * reconstruction: the error is within the data's rounding plus the quantization. */
static void test_rank3(void)
{
    const ml_allocator a = alloc_default();
    uint64_t s = 31;
    const uint32_t V = 700, S = 24, n = 72, k = 3;
    int32_t *fr = malloc((size_t)V * S * 3 * sizeof(int32_t)), *rec = malloc((size_t)V * S * 3 * sizeof(int32_t));
    int32_t mean[72], *beta = malloc(k * n * sizeof(int32_t)), *q = malloc(k * V * sizeof(int32_t));
    double *C = malloc(n * n * sizeof(double)), vec[3 * 72], val[3], w[3 * 700], *model = malloc((size_t)V * n * sizeof(double));
    uint8_t bits[3] = { 16, 16, 16 }, exps[3];
    uint32_t v, t, ax, i, j, st;
    ml_basis b;
    for (v = 0; v < V; v++)
        for (j = 0; j < k; j++) w[v * 3 + j] = (unif(&s) - 0.5) * 4000.0 / (j + 1);
    for (v = 0; v < V; v++)
        for (t = 0; t < S; t++)
            for (ax = 0; ax < 3; ax++) {
                const double tt = (double)t / S;
                const double m = 500.0 * ax + w[v * 3] * sin(6.283 * tt + ax) + w[v * 3 + 1] * cos(12.566 * tt * (ax + 1))
                               + w[v * 3 + 2] * (tt - 0.5) * (ax == 1 ? 2.0 : 1.0);
                model[(size_t)v * n + ax * S + t] = m;
                fr[((size_t)t * V + v) * 3 + ax] = (int32_t)floor(m + 0.5);
            }
    ml_basis_mean(fr, V, S, mean);
    CHECK(ml_basis_covariance(&a, fr, V, S, mean, 1, C) == V);
    CHECK(ml_basis_eigen(&a, C, n, k, vec, val) == ML_OK);
    for (j = 0; j < k; j++) exps[j] = (uint8_t)ml_basis_quantize_vector(vec + j * n, n, bits[j], beta + j * n);
    CHECK(ml_basis_init(&b, &a, S, k, mean, beta, bits, exps) == ML_OK);
    for (st = 1; st <= 6; st += 5) {
        ml_basis_quant qz[3];
        double worst = 0, bound = 1.5, se = 0;   /* data rounding 0.5, mean 0.5, output 0.5 */
        for (j = 0; j < k; j++) {
            double mx = 0;
            qz[j].step = st; qz[j].rounding = (st * 6) >> 4; qz[j].offset = ml_dequant_offset(st, 0);
            for (i = 0; i < n; i++) if (fabs(ldexp(beta[j * n + i], -(int)exps[j])) > mx) mx = fabs(ldexp(beta[j * n + i], -(int)exps[j]));
            /* each coefficient within a step (closed loop: each vector sees the rest of
             * the earlier ones' error) plus the 16-bit basis' deviation */
            bound += (double)st * mx + 4000.0 * sqrt((double)n) * ldexp(1.0, -(int)exps[j]);
        }
        CHECK(ml_basis_coefficients(&a, &b, fr, V, k, qz, q) == ML_OK);
        for (j = 0; j < k; j++)
            for (v = 0; v < V; v++) q[j * V + v] = ml_dequantize(q[j * V + v], qz[j].step, qz[j].offset);
        CHECK(ml_basis_reconstruct_reference(&b, q, V, V, 0, S, rec) == 0);
        for (v = 0; v < V; v++)
            for (t = 0; t < S; t++)
                for (ax = 0; ax < 3; ax++) {
                    const double e = fabs(rec[((size_t)t * V + v) * 3 + ax] - model[(size_t)v * n + ax * S + t]);
                    if (e > worst) worst = e;
                    se += e * e;
                }
        CHECK_MSG(worst <= bound, "rank 3, step %u: max error %.3f > bound %.3f", st, worst, bound);
        CHECK_MSG(sqrt(se / ((double)V * n)) <= 0.6 + 0.35 * st, "rank 3, step %u: rms %.3f", st, sqrt(se / ((double)V * n)));
        check_paths("rank 3", &b, q, V, V, 0, S);
    }
    ml_basis_free(&b, &a);
    free(fr); free(rec); free(beta); free(q); free(C); free(model);
}

/* Version 6's 16-bit form: every kernel (plain, the build's SSE2, AVX2 and AVX-512
 * VNNI where the processor has them) gives the reference's values and clamp count,
 * for random operands at the edges of their ranges (|c|, |W| up to 32767, so sums
 * wrap modulo 2^32), any G, frame ranges that fill the 8-frame batches and ones
 * that do not, and vertex counts that leave partial blocks and odd block counts
 * (the two-block kernels' last block alone). */
static void test_form16(void)
{
    uint64_t s = 0x5EED16ull;
    int round;
    for (round = 0; round < 60; round++) {
        const uint32_t S = 1 + (uint32_t)(test_rng_next(&s) % 40), n = 3 * S;
        const uint32_t k = 1 + (uint32_t)(test_rng_next(&s) % (n < 70 ? n : 70));
        const uint32_t V = 1 + (uint32_t)(test_rng_next(&s) % 61);
        const int wide = round % 3 == 0;   /* full-range operands: many sums wrap */
        ml_basis b;
        ml_basis_plan p;
        const ml_allocator a = ml_allocator_resolve(NULL);
        int32_t *W = (int32_t *)malloc((size_t)k * n * sizeof(int32_t)), *mean = (int32_t *)malloc(n * sizeof(int32_t));
        int32_t *c = (int32_t *)malloc((size_t)k * V * sizeof(int32_t));
        int32_t *ref = (int32_t *)malloc((size_t)S * V * 3 * sizeof(int32_t)), *got = (int32_t *)malloc((size_t)S * V * 3 * sizeof(int32_t));
        uint32_t i, t0, t1;
        int isa;
        for (i = 0; i < k * n; i++) W[i] = (int32_t)(test_rng_next(&s) % (wide ? 65535 : 2001)) - (wide ? 32767 : 1000);
        for (i = 0; i < k * V; i++) c[i] = (int32_t)(test_rng_next(&s) % (wide ? 65535 : 4001)) - (wide ? 32767 : 2000);
        for (i = 0; i < n; i++) mean[i] = (int32_t)(test_rng_next(&s) % 2000001) - 1000000;
        if (round % 7 == 1) for (i = 0; i < k * V; i++) c[i] = 32767;   /* the largest sums */
        memset(&b, 0, sizeof b);
        b.frames = S; b.n = n; b.count = k; b.mean = mean; b.scaled = W; b.form16 = 1;
        b.shift = 1 + (uint32_t)(test_rng_next(&s) % 31);
        t0 = (uint32_t)(test_rng_next(&s) % S);
        t1 = t0 + 1 + (uint32_t)(test_rng_next(&s) % (S - t0));
        if (round % 2 == 0) { t0 = 0; t1 = S; }
        {
            const uint64_t cref = ml_basis_reconstruct_reference(&b, c, V, V, t0, t1, ref);
            int top;
            CHECK(ml_basis_plan_init(&p, &a, &b, c, V, V) == ML_OK && p.path == ML_BASIS_PATH_16);
            top = p.f16.isa;   /* AVX2 and AVX-512 VNNI only where the processor runs them */
            if (round == 0) printf("form 1 kernels: plain to %d\n", top);
            for (isa = -1; isa <= top; isa++) {
                uint64_t cg;
                p.f16.isa = isa;
                memset(got, 0x55, (size_t)S * V * 3 * sizeof(int32_t));
                cg = ml_basis_reconstruct(&p, t0, t1, got);
                CHECK_MSG(cg == cref && memcmp(ref, got, (size_t)(t1 - t0) * V * 3 * sizeof(int32_t)) == 0,
                          "form 1, round %d (S %u k %u V %u G %u frames %u..%u), kernel %d", round, S, k, V, b.shift, t0,
                          t1, isa);
            }
            ml_basis_plan_free(&p, &a);
        }
        free(W); free(mean); free(c); free(ref); free(got);
    }
}

/* The closed loop's residual update: the plain kernel and (where the processor has
 * it) the AVX2 and AVX-512F ones against the formula written out here, on random operands over
 * their whole ranges: accumulators that wrap modulo 2^64, every shift, both clamps
 * (|y| > 2^32, |d - y| > 2^26), lengths that leave every tail. */
static int64_t floor_shift_ref(uint64_t a, uint32_t E)
{
    /* floor(A / 2^E) for A the signed value of a */
    if (a < ((uint64_t)1 << 63)) return (int64_t)(a >> E);
    return -(int64_t)((~a) >> E) - 1;
}

static void test_residual_update(void)
{
    enum { N = 771 };
    uint64_t s = 0x5eed0007u, acc0[N], acc[3][N];
    int32_t d[N], bs[N], next[N], r[3][N], rref[N];
    const int isas = ml_basis_residual_isa() + 1;   /* the plain kernel and each one above it */
    uint32_t trial, i;
    int isa, clamped_y = 0, clamped_r = 0;
    for (trial = 0; trial < 400; trial++) {
        const uint32_t n = trial < 8 ? trial : (uint32_t)(test_rng_next(&s) % (N + 1));
        const uint32_t E = (uint32_t)(test_rng_next(&s) % 64);
        const int wide = (int)(test_rng_next(&s) % 3);   /* 0 small, 1 mid, 2 full range */
        const int32_t ch = trial % 7 == 0 ? INT32_MIN : trial % 11 == 0 ? INT32_MAX
                         : (int32_t)(uint32_t)test_rng_next(&s) >> (wide == 2 ? 0 : wide == 1 ? 12 : 24);
        int64_t dot_ref = 0;
        for (i = 0; i < n; i++) {
            acc0[i] = wide == 2 ? test_rng_next(&s) : (uint64_t)((int64_t)(test_rng_next(&s) >> 20) - ((int64_t)1 << 43));
            bs[i] = (int32_t)(uint32_t)test_rng_next(&s) >> (wide == 2 ? 0 : 10);
            d[i] = (int32_t)(test_rng_next(&s) % (2 * ((uint32_t)1 << 26) + 1)) - (1 << 26);
            next[i] = (int32_t)(test_rng_next(&s) % 65535) - 32767;
        }
        for (i = 0; i < n; i++) {
            const uint64_t a = acc0[i] + (uint64_t)(int64_t)ch * (uint64_t)(int64_t)bs[i];
            int64_t y = floor_shift_ref(a + ((((uint64_t)1) << E) >> 1), E), x;
            if (y > ((int64_t)1 << 32)) { y = (int64_t)1 << 32; clamped_y++; }
            if (y < -((int64_t)1 << 32)) { y = -((int64_t)1 << 32); clamped_y++; }
            x = (int64_t)d[i] - y;
            if (x > ((int64_t)1 << 26)) { x = (int64_t)1 << 26; clamped_r++; }
            if (x < -((int64_t)1 << 26)) { x = -((int64_t)1 << 26); clamped_r++; }
            rref[i] = (int32_t)x;
            dot_ref += x * next[i];
        }
        for (isa = 0; isa < isas; isa++) {
            int64_t dot;
            memcpy(acc[isa], acc0, n * sizeof(uint64_t));
            dot = ml_basis_residual_update(acc[isa], r[isa], d, bs, ch, E, next, n, isa);
            CHECK(dot == dot_ref);
            CHECK(n == 0 || memcmp(r[isa], rref, n * sizeof(int32_t)) == 0);
            for (i = 0; i < n; i++)
                if (acc[isa][i] != acc0[i] + (uint64_t)(int64_t)ch * (uint64_t)(int64_t)bs[i]) break;
            CHECK(i == n);
        }
    }
    /* the operands reached both clamps */
    CHECK(clamped_y > 0 && clamped_r > 0);
}

/* The open-loop projections: each kernel gives, bit for bit, the float of the dot
 * product summed in index order in binary64 (the reference loop below), for every
 * block size 1..16, even and odd vector counts, trajectories up to 2^40 and zeros. */
static void test_project(void)
{
    enum { NMAX = 771, JMAX = 7 };
    static int64_t blk[16 * NMAX];
    static double vec[JMAX * NMAX], scratch[16 * NMAX];
    static float out[2][JMAX * 16];
    uint64_t s = 0x5eed0011u;
    const int isas = ml_cpu_avx2() ? 2 : 1;
    uint32_t trial, i, r, j;
    int isa;
    for (trial = 0; trial < 60; trial++) {
        const uint32_t n = 1 + (uint32_t)(test_rng_next(&s) % NMAX), nb = 1 + trial % 16;
        const uint32_t j0 = (uint32_t)(test_rng_next(&s) % 3), j1 = j0 + 1 + (uint32_t)(test_rng_next(&s) % (JMAX - j0));
        const int shift = (int)(test_rng_next(&s) % 4) * 8;
        for (r = 0; r < nb; r++)
            for (i = 0; i < n; i++)
                blk[(size_t)r * n + i] = trial % 13 == 0 ? 0 : (int64_t)(test_rng_next(&s) >> (24 + shift)) - ((int64_t)1 << (39 - shift));
        for (j = 0; j < j1; j++)
            for (i = 0; i < n; i++) vec[(size_t)j * n + i] = ((double)(int64_t)(test_rng_next(&s) >> 11) - 4503599627370496.0) / 4503599627370496.0 / 20.0;
        if (trial % 2) {
            /* nearly cancelling pairs: the sum is far below its terms, so the products'
             * rounding (a fused multiply-add's would differ) shows in the float */
            for (r = 0; r < nb; r++)
                for (i = 1; i < n; i += 2) blk[(size_t)r * n + i] = blk[(size_t)r * n + i - 1];
            for (j = 0; j < j1; j++)
                for (i = 1; i < n; i += 2)
                    vec[(size_t)j * n + i] = -vec[(size_t)j * n + i - 1] * (1.0 + ldexp((double)(test_rng_next(&s) % 1024), -40));
        }
        for (isa = 0; isa < isas; isa++) {
            memset(out[isa], 0xFF, sizeof(out[isa]));
            ml_basis_project_block(blk, nb, n, vec, j0, j1, out[isa], 16, scratch, isa);
            for (j = j0; j < j1; j++)
                for (r = 0; r < 16; r++) {
                    const float got = out[isa][(size_t)(j - j0) * 16 + r];
                    if (r < nb) {
                        double c = 0.0;
                        for (i = 0; i < n; i++) c += (double)blk[(size_t)r * n + i] * vec[(size_t)j * n + i];
                        CHECK_MSG(memcmp(&got, &(float){ (float)c }, sizeof(float)) == 0,
                                  "projection isa %d trial %u vector %u row %u", isa, trial, j, r);
                    } else {
                        uint32_t bits;
                        memcpy(&bits, &got, sizeof bits);
                        CHECK_MSG(bits == 0xFFFFFFFFu, "projection isa %d wrote past the block (row %u)", isa, r);
                    }
                }
        }
    }
}

/* ml_floor_shift64 against floor division written out with the quotient's sign
 * handled by hand, over |x| < 2^62 and every h < 63, the edges included. */
static void test_floor_shift(void)
{
    uint64_t s = 0x5EEDF100u;
    uint32_t trial, h;
    const int64_t edge = ((int64_t)1 << 62) - 1;
    for (trial = 0; trial < 20000; trial++) {
        int64_t x = (int64_t)(test_rng_next(&s) >> (2 + trial % 60));
        int64_t want;
        if (trial & 1) x = -x;
        if (trial % 997 == 0) x = trial & 2 ? edge : -edge;
        h = (uint32_t)(test_rng_next(&s) % 63);
        {
            const int64_t d = (int64_t)1 << h, q = x / d, r = x % d;   /* C99: q truncates toward 0 */
            want = (r != 0 && x < 0) ? q - 1 : q;
        }
        CHECK_MSG(ml_floor_shift64(x, h) == want, "ml_floor_shift64(%lld, %u)", (long long)x, h);
    }
}

int main(void)
{
    test_floor_shift();
    test_form16();
    test_residual_update();
    test_project();
    test_eigen();
    test_mean_covariance();
    test_quantize_vector();
    test_field_rules();
    test_reconstruction();
    test_coefficients();
    test_rank3();
    TEST_MAIN_END("test_basis");
}
