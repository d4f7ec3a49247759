/* The basis mode's fixed-point basis, encoder coefficients and decoder
 * reconstruction (basis_transform.h; spec/format.md section 14). */
#include "basis_transform.h"

#include <math.h>
#include <string.h>
#include "quantizer.h"

#define SIGN64 ((uint64_t)1 << 63)
#define RESIDUAL_MAX ((int64_t)1 << 26)

int ml_basis_quantize_vector(const double *u, uint32_t n, uint32_t bits, int32_t *beta)
{
    const double lim = (double)((1 << (bits - 1)) - 1);
    double M = 0.0;
    uint32_t i;
    int e = 0;
    for (i = 0; i < n; i++) if (fabs(u[i]) > M) M = fabs(u[i]);
    if (M > 0.0) {
        /* the largest e with floor(M 2^e + 1/2) <= lim: grow while the next one fits */
        while (e < ML_BASIS_EXP_MAX && floor(M * ldexp(1.0, e + 1) + 0.5) <= lim) e++;
        while (e > 0 && floor(M * ldexp(1.0, e) + 0.5) > lim) e--;
    }
    for (i = 0; i < n; i++) beta[i] = (int32_t)floor(u[i] * ldexp(1.0, e) + 0.5);
    return e;
}

void ml_basis_free(ml_basis *b, const ml_allocator *a)
{
    ml_free(a, b->mean); ml_free(a, b->scaled); ml_free(a, b->beta);
    ml_free(a, b->exps); ml_free(a, b->norm2); ml_free(a, b->scaled_max);
    memset(b, 0, sizeof *b);
}

int ml_basis_init(ml_basis *b, const ml_allocator *a, uint32_t S, uint32_t k, const int32_t *mean,
                  const int32_t *beta, const uint8_t *bits, const uint8_t *exps)
{
    const uint32_t n = 3 * S;
    uint32_t i, j, E = 0;
    memset(b, 0, sizeof *b);
    if (S == 0 || S > 1024 || k > n) return ML_ERR_CORRUPT;
    for (i = 0; i < n; i++)
        if (mean[i] > ML_BASIS_GRID_MAX || mean[i] < -ML_BASIS_GRID_MAX) return ML_ERR_CORRUPT;
    for (j = 0; j < k; j++) {
        if (bits[j] < ML_BASIS_BITS_MIN || bits[j] > ML_BASIS_BITS_MAX || exps[j] > ML_BASIS_EXP_MAX)
            return ML_ERR_CORRUPT;
        if (exps[j] > E) E = exps[j];
    }
    for (j = 0; j < k; j++) {
        const int32_t lim = (1 << (bits[j] - 1)) - 1;
        if (bits[j] + E - exps[j] > ML_BASIS_SCALED_BITS) return ML_ERR_CORRUPT;
        for (i = 0; i < n; i++)
            if (beta[(size_t)j * n + i] > lim || beta[(size_t)j * n + i] < -lim) return ML_ERR_CORRUPT;
    }
    b->frames = S; b->n = n; b->count = k; b->shift = E;
    b->mean = ml_alloc_array(a, n, sizeof(int32_t));
    b->scaled = ml_alloc_array(a, (size_t)k * n, sizeof(int32_t));
    b->beta = ml_alloc_array(a, (size_t)k * n, sizeof(int32_t));
    b->exps = ml_alloc_array(a, k, 1);
    b->norm2 = ml_alloc_array(a, k, sizeof(int64_t));
    b->scaled_max = ml_alloc_array(a, k, sizeof(uint32_t));
    if (!b->mean || !b->scaled || !b->beta || !b->exps || !b->norm2 || !b->scaled_max) {
        ml_basis_free(b, a);
        return ML_ERR_OUT_OF_MEMORY;
    }
    memcpy(b->mean, mean, n * sizeof(int32_t));
    if (k) {
        memcpy(b->beta, beta, (size_t)k * n * sizeof(int32_t));
        memcpy(b->exps, exps, k);
    }
    for (j = 0; j < k; j++) {
        const uint32_t sh = E - exps[j];
        int64_t nn = 0;
        uint32_t mx = 0;
        for (i = 0; i < n; i++) {
            const int32_t x = beta[(size_t)j * n + i];
            const uint32_t m = (uint32_t)(x < 0 ? -x : x) << sh;   /* < 2^30 */
            b->scaled[(size_t)j * n + i] = x < 0 ? -(int32_t)m : (int32_t)m;
            nn += (int64_t)x * x;
            if (m > mx) mx = m;
        }
        b->norm2[j] = nn;
        b->scaled_max[j] = mx;
    }
    return ML_OK;
}

/* ---- the reconstruction formula ---- */

static inline int64_t to_signed64(uint64_t u)
{
    return u < SIGN64 ? (int64_t)u : -(int64_t)(~u) - 1;
}

/* floor(A / 2^E), A = (acc + floor(2^E / 2)) mod 2^64 as a signed value. */
static inline int64_t shift_acc(uint64_t acc, uint32_t E)
{
    const uint64_t a = acc + (((uint64_t)1 << E) >> 1);
    return to_signed64(((a ^ SIGN64) >> E) - (SIGN64 >> E));
}

/* mean + r clamped to the grid; |mean| <= 2^24 - 1 (ml_basis_init). */
static inline int32_t to_grid(int32_t mean, int64_t r, uint64_t *clamped)
{
    int64_t x;
    if (r > ((int64_t)1 << 32)) r = (int64_t)1 << 32;
    if (r < -((int64_t)1 << 32)) r = -((int64_t)1 << 32);
    x = mean + r;
    if (x > ML_BASIS_GRID_MAX) { ++*clamped; return ML_BASIS_GRID_MAX; }
    if (x < -ML_BASIS_GRID_MAX) { ++*clamped; return -ML_BASIS_GRID_MAX; }
    return (int32_t)x;
}

/* Vertices [va, vb) of frames [t0, t1) by the formula, value by value. */
static uint64_t reconstruct_range(const ml_basis *b, const int32_t *coef, size_t stride, uint32_t V,
                                  uint32_t va, uint32_t vb, uint32_t t0, uint32_t t1, int32_t *out)
{
    const uint32_t S = b->frames, k = b->count, n = b->n, E = b->shift;
    uint64_t clamped = 0;
    uint32_t t, v, a, j;
    for (t = t0; t < t1; t++) {
        int32_t *o = out + (size_t)(t - t0) * V * 3;
        for (v = va; v < vb; v++)
            for (a = 0; a < 3; a++) {
                const uint32_t i = a * S + t;
                uint64_t acc = 0;
                for (j = 0; j < k; j++)
                    acc += (uint64_t)(int64_t)coef[(size_t)j * stride + v] * (uint64_t)(int64_t)b->scaled[(size_t)j * n + i];
                o[(size_t)v * 3 + a] = to_grid(b->mean[i], shift_acc(acc, E), &clamped);
            }
    }
    return clamped;
}

uint64_t ml_basis_reconstruct_reference(const ml_basis *b, const int32_t *coef, size_t stride, uint32_t V,
                                        uint32_t t0, uint32_t t1, int32_t *out)
{
    return reconstruct_range(b, coef, stride, V, 0, V, t0, t1, out);
}

/* ---- the fast path ---- */

int ml_basis_plan_init(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, const int32_t *coef,
                       size_t stride, uint32_t V)
{
    const uint32_t k = b->count;
    const uint64_t cap = SIGN64;
    uint64_t bound = ((uint64_t)1 << b->shift) >> 1;
    uint32_t j, v;
    memset(p, 0, sizeof *p);
    p->basis = b; p->coef = coef; p->stride = stride; p->V = V;
    /* block of coefficients, then the basis transposed: (t * k + j) * 3 + a */
    p->scratch = ml_alloc_array(a, (size_t)k * ML_BASIS_BLOCK + (size_t)b->frames * k * 3, 8);
    if (!p->scratch) return ML_ERR_OUT_OF_MEMORY;
    for (j = 0; j < k; j++) {
        const int32_t *c = coef + (size_t)j * stride;
        uint32_t mx = 0;
        uint64_t term;
        for (v = 0; v < V; v++) {
            const uint32_t m = c[v] < 0 ? (uint32_t)0 - (uint32_t)c[v] : (uint32_t)c[v];
            if (m > mx) mx = m;
        }
        term = (uint64_t)mx * b->scaled_max[j];   /* < 2^31 * 2^30 */
        bound = bound + term > cap ? cap : bound + term;
    }
    p->bound = bound;
    p->path = bound < ((uint64_t)1 << 31) ? ML_BASIS_PATH_32
            : bound < ((uint64_t)1 << 53) ? ML_BASIS_PATH_DOUBLE : ML_BASIS_PATH_64;
    return ML_OK;
}

void ml_basis_plan_free(ml_basis_plan *p, const ml_allocator *a)
{
    ml_free(a, p->scratch);
    p->scratch = NULL;
}

#define BLK ML_BASIS_BLOCK

static uint64_t recon_blocks_64(const ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out)
{
    const ml_basis *b = p->basis;
    const uint32_t S = b->frames, k = b->count, n = b->n, V = p->V, E = b->shift;
    uint64_t *cb = p->scratch, *bt = cb + (size_t)k * BLK, clamped = 0;
    uint32_t v0, t, j, u, a;
    for (t = t0; t < t1; t++)
        for (j = 0; j < k; j++)
            for (a = 0; a < 3; a++)
                bt[((size_t)(t - t0) * k + j) * 3 + a] = (uint64_t)(int64_t)b->scaled[(size_t)j * n + a * S + t];
    for (v0 = 0; v0 + BLK <= V; v0 += BLK) {
        for (j = 0; j < k; j++)
            for (u = 0; u < BLK; u++) cb[(size_t)j * BLK + u] = (uint64_t)(int64_t)p->coef[(size_t)j * p->stride + v0 + u];
        for (t = t0; t < t1; t++) {
            uint64_t acc0[BLK], acc1[BLK], acc2[BLK];
            const uint64_t *bj = bt + (size_t)(t - t0) * k * 3;
            const int32_t m0 = b->mean[t], m1 = b->mean[S + t], m2 = b->mean[2 * S + t];
            int32_t *o = out + ((size_t)(t - t0) * V + v0) * 3;
            for (u = 0; u < BLK; u++) acc0[u] = acc1[u] = acc2[u] = 0;
            for (j = 0; j < k; j++, bj += 3) {
                const uint64_t *c = cb + (size_t)j * BLK, b0 = bj[0], b1 = bj[1], b2 = bj[2];
                for (u = 0; u < BLK; u++) { acc0[u] += c[u] * b0; acc1[u] += c[u] * b1; acc2[u] += c[u] * b2; }
            }
            for (u = 0; u < BLK; u++) {
                o[3 * u] = to_grid(m0, shift_acc(acc0[u], E), &clamped);
                o[3 * u + 1] = to_grid(m1, shift_acc(acc1[u], E), &clamped);
                o[3 * u + 2] = to_grid(m2, shift_acc(acc2[u], E), &clamped);
            }
        }
    }
    return clamped + reconstruct_range(b, p->coef, p->stride, V, v0, V, t0, t1, out);
}

/* |s| < 2^53: floor(s / 2^E) without >> on a negative value. */
static inline int64_t shift_small(int64_t s, uint32_t E)
{
    return ((s + ((int64_t)1 << 62)) >> E) - (((int64_t)1 << 62) >> E);
}

/* mean + r, |r| < 2^53, clamped to the grid. */
static inline int32_t to_grid_small(int32_t mean, int64_t r, uint64_t *clamped)
{
    const int64_t x = mean + r;
    if (x > ML_BASIS_GRID_MAX) { ++*clamped; return ML_BASIS_GRID_MAX; }
    if (x < -ML_BASIS_GRID_MAX) { ++*clamped; return -ML_BASIS_GRID_MAX; }
    return (int32_t)x;
}

static uint64_t recon_blocks_double(const ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out)
{
    const ml_basis *b = p->basis;
    const uint32_t S = b->frames, k = b->count, n = b->n, V = p->V, E = b->shift;
    const int64_t bias = ((int64_t)1 << E) >> 1;
    double *cb = p->scratch, *bt = cb + (size_t)k * BLK;
    uint64_t clamped = 0;
    uint32_t v0, t, j, u, a;
    for (t = t0; t < t1; t++)
        for (j = 0; j < k; j++)
            for (a = 0; a < 3; a++)
                bt[((size_t)(t - t0) * k + j) * 3 + a] = (double)b->scaled[(size_t)j * n + a * S + t];
    for (v0 = 0; v0 + BLK <= V; v0 += BLK) {
        for (j = 0; j < k; j++)
            for (u = 0; u < BLK; u++) cb[(size_t)j * BLK + u] = (double)p->coef[(size_t)j * p->stride + v0 + u];
        for (t = t0; t < t1; t++) {
            double acc0[BLK], acc1[BLK], acc2[BLK];
            const double *bj = bt + (size_t)(t - t0) * k * 3;
            const int32_t m0 = b->mean[t], m1 = b->mean[S + t], m2 = b->mean[2 * S + t];
            int32_t *o = out + ((size_t)(t - t0) * V + v0) * 3;
            for (u = 0; u < BLK; u++) acc0[u] = acc1[u] = acc2[u] = 0.0;
            for (j = 0; j < k; j++, bj += 3) {
                const double *c = cb + (size_t)j * BLK, b0 = bj[0], b1 = bj[1], b2 = bj[2];
                for (u = 0; u < BLK; u++) { acc0[u] += c[u] * b0; acc1[u] += c[u] * b1; acc2[u] += c[u] * b2; }
            }
            /* every product and partial sum is an integer below 2^53: exact */
            for (u = 0; u < BLK; u++) {
                o[3 * u] = to_grid_small(m0, shift_small((int64_t)acc0[u] + bias, E), &clamped);
                o[3 * u + 1] = to_grid_small(m1, shift_small((int64_t)acc1[u] + bias, E), &clamped);
                o[3 * u + 2] = to_grid_small(m2, shift_small((int64_t)acc2[u] + bias, E), &clamped);
            }
        }
    }
    return clamped + reconstruct_range(b, p->coef, p->stride, V, v0, V, t0, t1, out);
}

/* floor(A / 2^E), A the signed value of a (|A| < 2^31). */
static inline int64_t shift32(uint32_t a, uint32_t E)
{
    return (int64_t)((a ^ 0x80000000u) >> E) - (int64_t)(0x80000000u >> E);
}

static uint64_t recon_blocks_32(const ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out)
{
    const ml_basis *b = p->basis;
    const uint32_t S = b->frames, k = b->count, n = b->n, V = p->V, E = b->shift;
    const uint32_t bias = (uint32_t)(((uint64_t)1 << E) >> 1);
    uint32_t *cb = p->scratch, *bt = cb + (size_t)k * BLK;
    uint64_t clamped = 0;
    uint32_t v0, t, j, u, a;
    for (t = t0; t < t1; t++)
        for (j = 0; j < k; j++)
            for (a = 0; a < 3; a++)
                bt[((size_t)(t - t0) * k + j) * 3 + a] = (uint32_t)b->scaled[(size_t)j * n + a * S + t];
    for (v0 = 0; v0 + BLK <= V; v0 += BLK) {
        for (j = 0; j < k; j++)
            for (u = 0; u < BLK; u++) cb[(size_t)j * BLK + u] = (uint32_t)p->coef[(size_t)j * p->stride + v0 + u];
        for (t = t0; t < t1; t++) {
            uint32_t acc0[BLK], acc1[BLK], acc2[BLK];
            const uint32_t *bj = bt + (size_t)(t - t0) * k * 3;
            const int32_t m0 = b->mean[t], m1 = b->mean[S + t], m2 = b->mean[2 * S + t];
            int32_t *o = out + ((size_t)(t - t0) * V + v0) * 3;
            for (u = 0; u < BLK; u++) acc0[u] = acc1[u] = acc2[u] = bias;
            for (j = 0; j < k; j++, bj += 3) {
                const uint32_t *c = cb + (size_t)j * BLK, b0 = bj[0], b1 = bj[1], b2 = bj[2];
                for (u = 0; u < BLK; u++) { acc0[u] += c[u] * b0; acc1[u] += c[u] * b1; acc2[u] += c[u] * b2; }
            }
            /* |acc + bias| < 2^31 (the plan's bound): the wrapped sum is exact */
            for (u = 0; u < BLK; u++) {
                o[3 * u] = to_grid_small(m0, shift32(acc0[u], E), &clamped);
                o[3 * u + 1] = to_grid_small(m1, shift32(acc1[u], E), &clamped);
                o[3 * u + 2] = to_grid_small(m2, shift32(acc2[u], E), &clamped);
            }
        }
    }
    return clamped + reconstruct_range(b, p->coef, p->stride, V, v0, V, t0, t1, out);
}

uint64_t ml_basis_reconstruct(const ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out)
{
    if (t0 >= t1) return 0;
    switch (p->path) {
    case ML_BASIS_PATH_32: return recon_blocks_32(p, t0, t1, out);
    case ML_BASIS_PATH_DOUBLE: return recon_blocks_double(p, t0, t1, out);
    default: return recon_blocks_64(p, t0, t1, out);
    }
}

/* ---- encoder: coefficients ---- */

/* round(2^e * dot / nrm), half away from zero, clamped to +-ML_BASIS_COEF_MAX, by
 * exact long division: |dot| < 2^53, nrm < 2^42. */
static int32_t project_round(int64_t dot, int64_t nrm, uint32_t e)
{
    const uint64_t D = (uint64_t)nrm;
    uint64_t m, q, rem;
    uint32_t sh = e;
    if (nrm <= 0 || dot == 0) return 0;
    m = dot < 0 ? (uint64_t)0 - (uint64_t)dot : (uint64_t)dot;
    q = m / D;
    rem = m % D;
    while (sh > 0 && q <= ML_BASIS_COEF_MAX) {
        const uint32_t s = sh < 16 ? sh : 16;
        q = (q << s) + ((rem << s) / D);   /* rem < 2^42: no overflow */
        rem = (rem << s) % D;
        sh -= s;
    }
    if (sh == 0 && 2 * rem >= D) q++;
    if (q > ML_BASIS_COEF_MAX) q = ML_BASIS_COEF_MAX;
    return dot < 0 ? -(int32_t)q : (int32_t)q;
}

static int32_t clamp_residual(int64_t r)
{
    return (int32_t)(r > RESIDUAL_MAX ? RESIDUAL_MAX : r < -RESIDUAL_MAX ? -RESIDUAL_MAX : r);
}

int ml_basis_coefficients(const ml_allocator *a, const ml_basis *b, const int32_t *frames, uint32_t V,
                          uint32_t k, const ml_basis_quant *quant, int32_t *out)
{
    const uint32_t S = b->frames, n = b->n, E = b->shift;
    int32_t *d, *r;
    uint64_t *acc = NULL;
    uint32_t v, t, ax, i, j;
    if (k > b->count) return ML_ERR_INVALID_ARGUMENT;
    d = ml_alloc_array(a, n, sizeof(int32_t));
    r = ml_alloc_array(a, n, sizeof(int32_t));
    if (quant) acc = ml_alloc_array(a, n, sizeof(uint64_t));
    if (!d || !r || (quant && !acc)) {
        ml_free(a, d); ml_free(a, r); ml_free(a, acc);
        return ML_ERR_OUT_OF_MEMORY;
    }
    for (v = 0; v < V; v++) {
        for (t = 0; t < S; t++)
            for (ax = 0; ax < 3; ax++) {
                const uint32_t idx = ax * S + t;
                d[idx] = clamp_residual((int64_t)frames[((size_t)t * V + v) * 3 + ax] - b->mean[idx]);
            }
        memcpy(r, d, n * sizeof(int32_t));
        if (acc) memset(acc, 0, n * sizeof(uint64_t));
        for (j = 0; j < k; j++) {
            const int32_t *beta = b->beta + (size_t)j * n;
            int64_t dot = 0;
            int32_t c;
            for (i = 0; i < n; i++) dot += (int64_t)r[i] * beta[i];
            c = project_round(dot, b->norm2[j], b->exps[j]);
            if (!quant) { out[(size_t)j * V + v] = c; continue; }
            {
                const ml_basis_quant *qz = quant + j;
                const uint32_t lim = ml_dequant_limit(qz->step, qz->offset);
                int32_t q = ml_quantize(c, qz->step, qz->rounding), ch;
                if (q > (int32_t)lim) q = (int32_t)lim;
                if (q < -(int32_t)lim) q = -(int32_t)lim;
                out[(size_t)j * V + v] = q;
                ch = ml_dequantize(q, qz->step, qz->offset);
                if (ch) {
                    const int32_t *bs = b->scaled + (size_t)j * n;
                    const uint64_t cu = (uint64_t)(int64_t)ch;
                    for (i = 0; i < n; i++) {
                        int64_t y;
                        acc[i] += cu * (uint64_t)(int64_t)bs[i];
                        y = shift_acc(acc[i], E);
                        y = y > ((int64_t)1 << 32) ? ((int64_t)1 << 32) : y < -((int64_t)1 << 32) ? -((int64_t)1 << 32) : y;
                        r[i] = clamp_residual((int64_t)d[i] - y);
                    }
                }
            }
        }
    }
    ml_free(a, d); ml_free(a, r); ml_free(a, acc);
    return ML_OK;
}
