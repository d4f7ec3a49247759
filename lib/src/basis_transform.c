/* The basis mode's fixed-point basis, encoder coefficients and decoder
 * reconstruction (basis_transform.h; spec/format.md section 14). */
#include "basis_transform.h"
#include "basis_residual.h"

#include <math.h>
#include <string.h>
#include "cpu_features.h"
#include "quantizer.h"

#define SIGN64 ((uint64_t)1 << 63)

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

int ml_basis_form16(ml_basis *b, const uint32_t *steps, uint32_t u, uint32_t h)
{
    const uint32_t n = b->n, k = b->count;
    const int64_t half = ((int64_t)1 << h) >> 1;
    uint32_t i, j;
    if (u > 4 || h > 31 || b->shift + u < h + 1 || b->shift + u - h > 31) return ML_ERR_CORRUPT;
    /* first every W checked, then written: a failure leaves the basis as it was (the
     * check of a whole row at once, without a branch per value) */
    for (j = 0; j < k; j++) {
        uint64_t out = 0;
        for (i = 0; i < n; i++) {
            const int64_t x = (int64_t)steps[j] * b->scaled[(size_t)j * n + i] + half;   /* |.| < 2^54 */
            /* |w| > ML_F16_MAX as one unsigned comparison */
            out |= (uint64_t)ml_floor_shift64(x, h) + ML_F16_MAX > 2 * (uint64_t)ML_F16_MAX;
        }
        if (out) return ML_ERR_CORRUPT;
    }
    for (j = 0; j < k; j++) {
        uint32_t mx = 0;
        for (i = 0; i < n; i++) {
            const int64_t x = (int64_t)steps[j] * b->scaled[(size_t)j * n + i] + half;
            const int32_t w = (int32_t)ml_floor_shift64(x, h);
            const uint32_t m = (uint32_t)(w < 0 ? -w : w);
            b->scaled[(size_t)j * n + i] = w;
            if (m > mx) mx = m;
        }
        b->scaled_max[j] = mx;
    }
    b->shift = b->shift + u - h;
    b->form16 = 1;
    return ML_OK;
}

/* ---- the reconstruction formula ---- */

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
                /* form 1: the same products, their sum modulo 2^32 */
                o[(size_t)v * 3 + a] = b->form16 ? ml_form16_value((uint32_t)acc, E, b->mean[i], &clamped)
                                                 : to_grid(b->mean[i], ml_basis_shift_acc(acc, E), &clamped);
            }
    }
    return clamped;
}

uint64_t ml_basis_reconstruct_reference(const ml_basis *b, const int32_t *coef, size_t stride, uint32_t V,
                                        uint32_t t0, uint32_t t1, int32_t *out)
{
    return reconstruct_range(b, coef, stride, V, 0, V, t0, t1, out);
}

/* ---- the fast path ----
 *
 * The segment is the matrix product X (V x 3S) = C (V x k) B' (k x 3S) plus the
 * mean, so the work is k multiply-adds per value and the arithmetic, not the
 * memory, bounds it once the operands stay in cache. The plan therefore lays the
 * operands out in the arithmetic's type:
 *   coefficients vertex-blocked, cl[(blk * k + j) * vb + u] = c_j(blk * vb + u),
 *     the last block padded with zero coefficients (no scalar tail: the padded
 *     vertices are computed and not stored): for the integer paths all blocks
 *     once per segment; for the double path one block at a time, converted when
 *     the loop comes to it (once per CACHE_T frames: a small part of the work,
 *     k vb conversions for 2 CACHE_T k vb multiply-adds, and no copy of all the
 *     coefficients, 8 k V bytes, to hold);
 *   the basis frame by frame, each value rep times (1 or 2),
 *     bl[((t * k + j) * 3 + a) * rep + {0 .. rep-1}] = B'_j[a * S + t];
 * and the kernel keeps a block of vb vertices x 3 axes x 2 frames of sums in
 * registers while it runs over j: per j it loads vb coefficients and 6 basis
 * values for 6 vb multiply-adds. vb is 4 for SSE2 (two vectors of 2 doubles;
 * 12 sums, 2 coefficient vectors and a temporary fill the 16 xmm registers),
 * 8 for AVX, 16 for AVX-512. On SSE2 a basis value is stored twice and read
 * as a pair: the vector (c_u, c_u+1) then meets it as a plain load instead of a
 * broadcast, which there is a shuffle and a register more per value; with AVX
 * a broadcast from memory is a plain load, and values are stored once. */

/* ML_BASIS_PLAIN (a build flag) keeps to the plain-C kernels, as a compiler
 * without gcc's vector extensions would: for testing that path. */
#if defined(__GNUC__) && !defined(ML_BASIS_PLAIN)
#define ML_BASIS_VECTORS 1
#endif
/* On x86 the double path also has kernels built for AVX2 + FMA and AVX-512
 * (gcc's and clang's target attribute), taken when the processor runs them
 * (cpu_features.h): a default build (SSE2) then gets the wide kernels
 * too. Their sums are the same exact integers, so the output is the same. */
#if defined(ML_BASIS_VECTORS) && defined(ML_CPU_DISPATCH)
#define ML_BASIS_DISPATCH 1
#endif

#if defined(ML_BASIS_VECTORS) && defined(__AVX512F__)
#define VB 16       /* vertices per block: 2 vectors of 8 doubles */
#define DREP 1      /* basis values once: a broadcast from memory is a plain load */
#elif defined(ML_BASIS_VECTORS) && defined(__AVX__)
#define VB 8        /* vertices per block: 2 vectors of 4 doubles */
#define DREP 1
#else
#define VB 4        /* vertices per block: 2 vectors of 2 doubles */
#define DREP 2      /* basis values twice (the pair trick above) */
#endif
#define QB 4        /* vertices per call of the plain-C kernel */
#define CACHE_T 64  /* frames per pass over the blocks: their basis stays in L2 */

#define VB_MAX 16

/* The kernel ml_basis_reconstruct runs for isa: without dispatch, always the
 * build's own, whatever a caller set. */
static int run_isa(int isa)
{
#if defined(ML_BASIS_DISPATCH)
    return isa == 1 || isa == 2 ? isa : 0;
#else
    (void)isa;
    return 0;
#endif
}

/* The block and the basis repetition of the layout for path and isa: the double
 * path's dispatched kernels (isa 1: AVX2 + FMA, 2: AVX-512) take blocks of 8 and
 * 16 vertices and single basis values; everything else the build's VB and DREP
 * (the integer paths' plain kernels pairs). */
static uint32_t layout_vb(int path, int isa)
{
    isa = run_isa(isa);
    return path != ML_BASIS_PATH_DOUBLE || isa == 0 ? VB : isa == 1 ? 8 : 16;
}
static uint32_t layout_rep(int path, int isa)
{
    isa = run_isa(isa);
    return path != ML_BASIS_PATH_DOUBLE ? 2 : isa == 0 ? DREP : 1;
}
static size_t plan_blocks(uint32_t V, uint32_t vb) { return ((size_t)V + vb - 1) / vb; }

/* Lays coefficients and basis out for p->path and p->isa (8-byte slots). */
static void plan_layout(ml_basis_plan *p)
{
    const ml_basis *b = p->basis;
    const uint32_t k = b->count, S = b->frames, V = p->V;
    const uint32_t vb = layout_vb(p->path, p->isa), r = layout_rep(p->path, p->isa);
    const size_t nb = plan_blocks(V, vb);
    size_t blk;
    uint32_t j, u, t, a;
    void *cl = p->coef_slots;
    void *bl = p->basis_slots;
    size_t o;
    for (blk = 0; blk < nb && cl && p->path != ML_BASIS_PATH_DOUBLE; blk++)
        for (j = 0; j < k; j++) {
            const int32_t *c = p->coef + (size_t)j * p->stride + blk * vb;
            const size_t o = (blk * k + j) * vb;
            for (u = 0; u < vb; u++) {
                const int32_t x = blk * vb + u < V ? c[u] : 0;
                if (p->path == ML_BASIS_PATH_32) ((uint32_t *)cl)[o + u] = (uint32_t)x;
                else if (p->path == ML_BASIS_PATH_DOUBLE) ((double *)cl)[o + u] = (double)x;
                else ((uint64_t *)cl)[o + u] = (uint64_t)(int64_t)x;
            }
        }
    for (t = 0; t < S; t++)
        for (j = 0; j < k; j++)
            for (a = 0; a < 3; a++) {
                const int32_t x = b->scaled[(size_t)j * b->n + a * S + t];
                o = (((size_t)t * k + j) * 3 + a) * r;
                if (p->path == ML_BASIS_PATH_32) ((uint32_t *)bl)[o] = ((uint32_t *)bl)[o + r - 1] = (uint32_t)x;
                else if (p->path == ML_BASIS_PATH_DOUBLE) ((double *)bl)[o] = ((double *)bl)[o + r - 1] = (double)x;
                else ((uint64_t *)bl)[o] = ((uint64_t *)bl)[o + r - 1] = (uint64_t)(int64_t)x;
            }
    p->layout_path = p->path;
    p->layout_isa = p->isa;
}

/* The fastest dispatched double kernel this processor runs (0: the build's own). */
static int cpu_isa(void)
{
#if defined(ML_BASIS_DISPATCH)
    if (ml_cpu_avx512f()) return 2;
    if (ml_cpu_avx2_fma()) return 1;
#endif
    return 0;
}

static int plan_init(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, const int32_t *coef,
                     size_t stride, uint32_t V, int all_paths)
{
    const uint32_t k = b->count;
    const uint64_t cap = SIGN64;
    uint64_t bound = ((uint64_t)1 << b->shift) >> 1;
    uint32_t j, v;
    size_t basis_n, block_n, coef_n;
    memset(p, 0, sizeof *p);
    p->basis = b; p->coef = coef; p->stride = stride; p->V = V;
    if (b->form16) {
        /* form 1 has one exact way, the 16-bit pairs (any bound: the sums wrap) */
        p->path = p->layout_path = ML_BASIS_PATH_16;
        return ml_form16_plan_init(&p->f16, a, b->scaled, b->mean, b->frames, k, b->shift, coef, stride, V);
    }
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
    {   /* finish_double_shifted's condition; 30 + E <= 61 */
        const uint64_t lift = (uint64_t)1 << (30 + b->shift);
        p->exact_shift = bound < lift && bound + lift < ((uint64_t)1 << 53);
    }
    p->path = bound < ((uint64_t)1 << 31) ? ML_BASIS_PATH_32
            : bound < ((uint64_t)1 << 53) ? ML_BASIS_PATH_DOUBLE : ML_BASIS_PATH_64;
    p->isa = cpu_isa();
    /* 8-byte slots whatever the path; all the blocked coefficients only where an
     * integer path may run */
    basis_n = (size_t)b->frames * k * 6;
    block_n = (size_t)k * VB_MAX;
    coef_n = all_paths || p->path != ML_BASIS_PATH_DOUBLE ? plan_blocks(V, VB_MAX) * VB_MAX * k : 0;
    p->scratch = ml_alloc_array(a, basis_n + block_n + coef_n + 1, 8);
    if (!p->scratch) return ML_ERR_OUT_OF_MEMORY;
    p->basis_slots = (uint64_t *)p->scratch;
    p->cblock = (double *)(void *)(p->basis_slots + basis_n);
    p->coef_slots = coef_n ? p->basis_slots + basis_n + block_n : NULL;
    plan_layout(p);
    return ML_OK;
}

int ml_basis_plan_init(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, const int32_t *coef,
                       size_t stride, uint32_t V)
{
    return plan_init(p, a, b, coef, stride, V, 0);
}

int ml_basis_plan_init_pairs(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, uint32_t *cp, uint32_t V)
{
    memset(p, 0, sizeof *p);
    if (!b->form16) { ml_free(a, cp); return ML_ERR_INVALID_ARGUMENT; }
    p->basis = b; p->V = V;
    p->path = p->layout_path = ML_BASIS_PATH_16;
    return ml_form16_plan_init_pairs(&p->f16, a, b->scaled, b->mean, b->frames, b->count, b->shift, cp, V);
}

int ml_basis_plan_init_all_paths(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, const int32_t *coef,
                                 size_t stride, uint32_t V)
{
    return plan_init(p, a, b, coef, stride, V, 1);
}

/* The double path's block blk of VBN vertices, converted into p->cblock in the
 * blocked layout, zero beyond V (a loop of constant trip count, which the
 * vectorisers turn into a few conversions per row). */
#define DEFINE_DOUBLE_BLOCK(NAME, VBN, ATTR)                                                       \
    ATTR static void NAME##_block(const ml_basis_plan *p, size_t blk)                              \
    {                                                                                          \
        const uint32_t k = p->basis->count, v0 = (uint32_t)(blk * VBN);                        \
        const uint32_t nu = p->V - v0 < VBN ? p->V - v0 : VBN;                                 \
        double *d = p->cblock;                                                                 \
        uint32_t j, u;                                                                         \
        for (j = 0; j < k; j++, d += VBN) {                                                    \
            const int32_t *c = p->coef + (size_t)j * p->stride + v0;                           \
            if (nu == VBN)                                                                     \
                for (u = 0; u < VBN; u++) d[u] = (double)c[u];                                 \
            else                                                                               \
                for (u = 0; u < VBN; u++) d[u] = u < nu ? (double)c[u] : 0.0;                  \
        }                                                                                      \
    }

void ml_basis_plan_free(ml_basis_plan *p, const ml_allocator *a)
{
    ml_form16_plan_free(&p->f16, a);
    ml_free(a, p->scratch);
    p->scratch = NULL;
    p->basis_slots = p->coef_slots = NULL;
    p->cblock = NULL;
}

/* The plain-C kernel: s[f][a][o + u] = sum_j c[j * VB + u] * b_f[j][a], u < QB, for
 * two frames (b1 may be b0 when only one is wanted), in the wrapping (unsigned) or
 * exact (double) sums of type T, the basis in pairs. Written as plain loops of
 * constant trip count for the vectorisers; the unroll pragma (gcc and clang;
 * _Pragma because it sits in a macro) lets -O2 keep the sums in registers, where
 * it would otherwise leave the u loop rolled and the sums in memory. */
#define DEFINE_KERNEL(name, T)                                                           \
    static void name(const T *c, const T *b0, const T *b1, uint32_t k, T s[2][3][VB], uint32_t o) \
    {                                                                                    \
        T s00[QB], s01[QB], s02[QB], s10[QB], s11[QB], s12[QB];                          \
        uint32_t j, u;                                                                   \
        for (u = 0; u < QB; u++) s00[u] = s01[u] = s02[u] = s10[u] = s11[u] = s12[u] = 0; \
        for (j = 0; j < k; j++, c += VB, b0 += 6, b1 += 6) {                             \
            _Pragma("GCC unroll 8")                                                      \
            for (u = 0; u < QB; u++) {                                                   \
                const T cu = c[u];                                                       \
                s00[u] += cu * b0[u & 1]; s01[u] += cu * b0[2 + (u & 1)]; s02[u] += cu * b0[4 + (u & 1)]; \
                s10[u] += cu * b1[u & 1]; s11[u] += cu * b1[2 + (u & 1)]; s12[u] += cu * b1[4 + (u & 1)]; \
            }                                                                            \
        }                                                                                \
        for (u = 0; u < QB; u++) {                                                       \
            s[0][0][o + u] = s00[u]; s[0][1][o + u] = s01[u]; s[0][2][o + u] = s02[u];   \
            s[1][0][o + u] = s10[u]; s[1][1][o + u] = s11[u]; s[1][2][o + u] = s12[u];   \
        }                                                                                \
    }

DEFINE_KERNEL(kernel_64, uint64_t)
DEFINE_KERNEL(kernel_32, uint32_t)
#if !defined(ML_BASIS_VECTORS)
DEFINE_KERNEL(kernel_double_plain, double)
#endif

/* gcc in ISO C mode never fuses a * b + c; clang does within an expression. Every
 * product and sum of the double path is an integer below 2^53, exact, so the fused
 * and the separate forms give the same bits, and the fused one halves the work
 * where the target has FMA. */
#if defined(__GNUC__) && !defined(__clang__)
#define ML_FUSE __attribute__((optimize("fp-contract=fast")))
#else
#define ML_FUSE
#endif

#if defined(ML_BASIS_VECTORS)
/* The double kernel in gcc's and clang's generic vectors (no instruction set named:
 * SSE2 pairs by default, AVX with -march or a target attribute): the same sums as
 * the plain kernel over all VBN vertices, two vectors of VWN, but with the twelve
 * sums as named vector variables, which both compilers keep in registers (the
 * plain loops vectorise well only under gcc -O2 without AVX; clang spills them,
 * gcc -march=native shuffles). BT and LD: the basis value as a vector (LD
 * loads a pair, R = 2) or as a scalar the product broadcasts (R = 1). */
#define DEFINE_DOUBLE_KERNEL(NAME, VBN, VWN, BT, LD, R, ATTR)                                      \
    typedef double NAME##_vd __attribute__((vector_size(VWN * sizeof(double))));                  \
    ATTR static void NAME##_kernel(const double *c, const double *b0, const double *b1, uint32_t k, \
                                   double s[2][3][VBN])                                          \
    {                                                                                          \
        const NAME##_vd z = { 0 };                                                             \
        NAME##_vd p0 = z, p1 = z, p2 = z, p3 = z, p4 = z, p5 = z;                              \
        NAME##_vd q0 = z, q1 = z, q2 = z, q3 = z, q4 = z, q5 = z;                              \
        uint32_t j;                                                                            \
        for (j = 0; j < k; j++, c += VBN, b0 += 3 * R, b1 += 3 * R) {                          \
            NAME##_vd c0, c1;                                                                  \
            BT w;                                                                              \
            memcpy(&c0, c, sizeof c0);                                                         \
            memcpy(&c1, c + VWN, sizeof c1);                                                   \
            w = LD(b0);         p0 += c0 * w; q0 += c1 * w;                                    \
            w = LD(b0 + R);     p1 += c0 * w; q1 += c1 * w;                                    \
            w = LD(b0 + 2 * R); p2 += c0 * w; q2 += c1 * w;                                    \
            w = LD(b1);         p3 += c0 * w; q3 += c1 * w;                                    \
            w = LD(b1 + R);     p4 += c0 * w; q4 += c1 * w;                                    \
            w = LD(b1 + 2 * R); p5 += c0 * w; q5 += c1 * w;                                    \
        }                                                                                      \
        memcpy(s[0][0], &p0, sizeof p0); memcpy(s[0][0] + VWN, &q0, sizeof q0);                \
        memcpy(s[0][1], &p1, sizeof p1); memcpy(s[0][1] + VWN, &q1, sizeof q1);                \
        memcpy(s[0][2], &p2, sizeof p2); memcpy(s[0][2] + VWN, &q2, sizeof q2);                \
        memcpy(s[1][0], &p3, sizeof p3); memcpy(s[1][0] + VWN, &q3, sizeof q3);                \
        memcpy(s[1][1], &p4, sizeof p4); memcpy(s[1][1] + VWN, &q4, sizeof q4);                \
        memcpy(s[1][2], &p5, sizeof p5); memcpy(s[1][2] + VWN, &q5, sizeof q5);                \
    }

#define LD_SCALAR(p) (*(p))
#if DREP == 1
DEFINE_DOUBLE_KERNEL(base, VB, VB / 2, double, LD_SCALAR, 1, ML_FUSE)
#else
typedef double ml_v2d __attribute__((vector_size(2 * sizeof(double))));
static inline ml_v2d ld_pair(const double *p) { ml_v2d v; memcpy(&v, p, sizeof v); return v; }
DEFINE_DOUBLE_KERNEL(base, VB, 2, ml_v2d, ld_pair, 2, ML_FUSE)
#endif
#else
static void base_kernel(const double *c, const double *b0, const double *b1, uint32_t k, double s[2][3][VB])
{
    uint32_t h;
    for (h = 0; h < VB; h += QB) kernel_double_plain(c + h, b0, b1, k, s, h);
}
#endif

/* floor(A / 2^E), A the signed value of a (|A| < 2^31). */
static inline int64_t shift32(uint32_t a, uint32_t E)
{
    return (int64_t)((a ^ 0x80000000u) >> E) - (int64_t)(0x80000000u >> E);
}

/* mean + r, |r| <= 2^32, clamped to the grid. */
static inline int32_t to_grid_small(int32_t mean, int64_t r, uint64_t *clamped)
{
    const int64_t x = mean + r;
    if (x > ML_BASIS_GRID_MAX) { ++*clamped; return ML_BASIS_GRID_MAX; }
    if (x < -ML_BASIS_GRID_MAX) { ++*clamped; return -ML_BASIS_GRID_MAX; }
    return (int32_t)x;
}

/* The double sums of one frame's block to the grid, value by value (the plans
 * with a bound too large for the shifted form below: hostile streams): acc is an
 * integer below 2^53 - 2^(E-1) in magnitude (the plan's bound), so acc + bias and
 * the scaling by 2^-E are exact, and floor(y) is floor(A / 2^E). y is limited to
 * +-2^26 first, which changes no clamped result (|mean| < 2^24) and keeps the
 * conversion to int32 in range. s[a * vb + u]. */
static void finish_double(const double *s, uint32_t vb, const int32_t m[3], double bias, double scale,
                          uint32_t nu, int32_t *o, uint64_t *clamped)
{
    const double lim = 67108864.0;
    uint32_t a, u;
    for (u = 0; u < nu; u++)
        for (a = 0; a < 3; a++) {
            double y = (s[a * vb + u] + bias) * scale;
            int32_t r;
            y = y < lim ? y : lim;
            y = y > -lim ? y : -lim;
            r = (int32_t)y;                 /* toward zero ... */
            if ((double)r > y) r--;         /* ... then down: floor */
            o[3 * u + a] = to_grid_small(m[a], r, clamped);
        }
}

/* The double path over frames [t0, t1) with the kernel NAME##_kernel on blocks of
 * VBN vertices; the epilogue, when the plan's bound allows (p->exact_shift:
 * bound < 2^(30+E) and bound + 2^(30+E) < 2^53): A + 2^(30+E) (A = acc + bias) is
 * then a positive integer below 2^53 and below 2^(31+E), exact in double, its
 * scaling by 2^-E is exact and below 2^31, so truncating it to int32 is
 * floor(A / 2^E) + 2^30: no comparison in double at all (gcc leaves those as
 * branches, -ftrapping-math), and the clamp and its count work on
 * |mean + r| < 2^31 in int32, vectorised over the block. The padded vertices
 * (zero coefficients: x = mean) are computed, never clamped, and not stored. */
#define DEFINE_DOUBLE_LOOP(NAME, VBN, ATTR)                                                        \
    ATTR static uint64_t NAME##_recon(const ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out) \
    {                                                                                          \
        const ml_basis *b = p->basis;                                                          \
        const uint32_t S = b->frames, k = b->count, V = p->V, E = b->shift;                    \
        const uint32_t r = layout_rep(ML_BASIS_PATH_DOUBLE, p->isa);                           \
        const size_t nb = plan_blocks(V, VBN);                                                 \
        const uint64_t bias64 = ((uint64_t)1 << E) >> 1;                                       \
        const double biasd = (double)bias64, scale = 1.0 / (double)((uint64_t)1 << E);         \
        const double off = (double)(bias64 + ((uint64_t)1 << (30 + E)));   /* < 2^62: exact */ \
        const double *bl = (const double *)(const void *)p->basis_slots;                       \
        uint64_t clamped = 0;                                                                  \
        uint32_t tc, t, f, a, u;                                                               \
        size_t blk;                                                                            \
        for (tc = t0; tc < t1; tc += CACHE_T) {                                                \
            const uint32_t tce = t1 - tc < CACHE_T ? t1 : tc + CACHE_T;                        \
            for (blk = 0; blk < nb; blk++) {                                                   \
                const uint32_t v0 = (uint32_t)(blk * VBN), nu = V - v0 < VBN ? V - v0 : VBN;    \
                NAME##_block(p, blk);                                                          \
                for (t = tc; t < tce; t += 2) {                                                \
                    const uint32_t nf = t + 1 < tce ? 2 : 1, t2 = t + nf - 1;                  \
                    double s[2][3][VBN];                                                       \
                    NAME##_kernel(p->cblock, bl + (size_t)t * k * 3 * r, bl + (size_t)t2 * k * 3 * r, k, s); \
                    for (f = 0; f < nf; f++) {                                                 \
                        int32_t m[3], x[3][VBN], *o = out + ((size_t)(t + f - t0) * V + v0) * 3; \
                        uint32_t n = 0;                                                        \
                        for (a = 0; a < 3; a++) m[a] = b->mean[a * S + t + f];                 \
                        if (!p->exact_shift) {                                                 \
                            finish_double(&s[f][0][0], VBN, m, biasd, scale, nu, o, &clamped); \
                            continue;                                                          \
                        }                                                                      \
                        for (a = 0; a < 3; a++) {                                              \
                            const int32_t mo = m[a] - (1 << 30);                               \
                            for (u = 0; u < VBN; u++) x[a][u] = mo + (int32_t)((s[f][a][u] + off) * scale); \
                        }                                                                      \
                        for (a = 0; a < 3; a++)                                                \
                            for (u = 0; u < VBN; u++) {                                        \
                                const int32_t v = x[a][u];                                     \
                                n += (uint32_t)(v > ML_BASIS_GRID_MAX) + (uint32_t)(v < -ML_BASIS_GRID_MAX); \
                                x[a][u] = v > ML_BASIS_GRID_MAX ? ML_BASIS_GRID_MAX                \
                                        : v < -ML_BASIS_GRID_MAX ? -ML_BASIS_GRID_MAX : v;        \
                            }                                                                  \
                        for (u = 0; u < nu; u++) {                                             \
                            o[3 * u] = x[0][u];                                                \
                            o[3 * u + 1] = x[1][u];                                            \
                            o[3 * u + 2] = x[2][u];                                            \
                        }                                                                      \
                        clamped += n;                                                          \
                    }                                                                          \
                }                                                                              \
            }                                                                                  \
        }                                                                                      \
        return clamped;                                                                        \
    }

DEFINE_DOUBLE_BLOCK(base, VB, )
DEFINE_DOUBLE_LOOP(base, VB, )
#if defined(ML_BASIS_DISPATCH)
#define ML_AVX2 __attribute__((target("avx2,fma"))) ML_FUSE
#define ML_AVX512 __attribute__((target("avx512f"))) ML_FUSE
DEFINE_DOUBLE_KERNEL(avx2, 8, 4, double, LD_SCALAR, 1, ML_AVX2)
DEFINE_DOUBLE_BLOCK(avx2, 8, ML_AVX2)
DEFINE_DOUBLE_LOOP(avx2, 8, ML_AVX2)
DEFINE_DOUBLE_KERNEL(avx512, 16, 8, double, LD_SCALAR, 1, ML_AVX512)
DEFINE_DOUBLE_BLOCK(avx512, 16, ML_AVX512)
DEFINE_DOUBLE_LOOP(avx512, 16, ML_AVX512)
#endif

uint64_t ml_basis_reconstruct(ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out)
{
    const ml_basis *b = p->basis;
    const uint32_t S = b->frames, k = b->count, V = p->V, E = b->shift;
    const size_t nb = plan_blocks(V, VB);
    const uint64_t bias64 = ((uint64_t)1 << E) >> 1;
    uint64_t clamped = 0;
    uint32_t tc, t, f, a, u;
    size_t blk;
    if (t0 >= t1) return 0;
    if (b->form16) return ml_form16_reconstruct(&p->f16, t0, t1, out);
    if (p->layout_path != p->path || p->layout_isa != p->isa) plan_layout(p);
    if (p->path == ML_BASIS_PATH_DOUBLE) {
#if defined(ML_BASIS_DISPATCH)
        if (run_isa(p->isa) == 2) return avx512_recon(p, t0, t1, out);
        if (run_isa(p->isa) == 1) return avx2_recon(p, t0, t1, out);
#endif
        return base_recon(p, t0, t1, out);
    }
    /* an integer path set by the caller on a plan without room for it */
    if (!p->coef_slots) return reconstruct_range(b, p->coef, p->stride, V, 0, V, t0, t1, out);
    for (tc = t0; tc < t1; tc += CACHE_T) {
        const uint32_t tce = t1 - tc < CACHE_T ? t1 : tc + CACHE_T;
        for (blk = 0; blk < nb; blk++) {
            const uint32_t v0 = (uint32_t)(blk * VB), nu = V - v0 < VB ? V - v0 : VB;
            for (t = tc; t < tce; t += 2) {
                const uint32_t nf = t + 1 < tce ? 2 : 1, t2 = t + nf - 1;
                const size_t cb = blk * k * VB;
                const size_t b0 = (size_t)t * k * 6, b1 = (size_t)t2 * k * 6;   /* pairs */
                uint32_t h;
                if (p->path == ML_BASIS_PATH_32) {
                    const uint32_t *cl = (const uint32_t *)(const void *)p->coef_slots;
                    const uint32_t *bl = (const uint32_t *)(const void *)p->basis_slots;
                    uint32_t s[2][3][VB];
                    for (h = 0; h < VB; h += QB) kernel_32(cl + cb + h, bl + b0, bl + b1, k, s, h);
                    /* |acc + bias| < 2^31 (the plan's bound): the wrapped sum is exact */
                    for (f = 0; f < nf; f++) {
                        int32_t *o = out + ((size_t)(t + f - t0) * V + v0) * 3;
                        for (a = 0; a < 3; a++) {
                            const int32_t m = b->mean[a * S + t + f];
                            for (u = 0; u < nu; u++)
                                o[3 * u + a] = to_grid_small(m, shift32(s[f][a][u] + (uint32_t)bias64, E), &clamped);
                        }
                    }
                } else {
                    const uint64_t *cl = p->coef_slots, *bl = p->basis_slots;
                    uint64_t s[2][3][VB];
                    for (h = 0; h < VB; h += QB) kernel_64(cl + cb + h, bl + b0, bl + b1, k, s, h);
                    for (f = 0; f < nf; f++) {
                        int32_t *o = out + ((size_t)(t + f - t0) * V + v0) * 3;
                        for (a = 0; a < 3; a++) {
                            const int32_t m = b->mean[a * S + t + f];
                            for (u = 0; u < nu; u++)
                                o[3 * u + a] = to_grid(m, ml_basis_shift_acc(s[f][a][u], E), &clamped);
                        }
                    }
                }
            }
        }
    }
    return clamped;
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
    const int64_t m = ML_BASIS_RESIDUAL_MAX;
    return (int32_t)(r > m ? m : r < -m ? -m : r);
}

/* sum_i r[i] beta[i]: fits 64 bits (|r| <= 2^26, |beta| < 2^15, n <= 768) */
static int64_t residual_dot(const int32_t *r, const int32_t *beta, uint32_t n)
{
    int64_t dot = 0;
    uint32_t i;
    for (i = 0; i < n; i++) dot += (int64_t)r[i] * beta[i];
    return dot;
}

void ml_basis_centred_block(const int32_t *frames, uint32_t V, uint32_t S, const int32_t *mean, uint32_t v0,
                            uint32_t nb, int64_t *out)
{
    const uint32_t n = 3 * S;
    uint32_t t, r, ax;
    for (t = 0; t < S; t++) {
        const int32_t *f = frames + ((size_t)t * V + v0) * 3;
        for (r = 0; r < nb; r++)
            for (ax = 0; ax < 3; ax++)
                out[(size_t)r * n + ax * S + t] = (int64_t)f[(size_t)r * 3 + ax] - mean[ax * S + t];
    }
}

int ml_basis_coefficients(const ml_allocator *a, const ml_basis *b, const int32_t *frames, uint32_t V,
                          uint32_t k, const ml_basis_quant *quant, int32_t *out)
{
    const uint32_t S = b->frames, n = b->n, E = b->shift;
    int32_t *d, *r;
    const int isa = ml_basis_residual_isa();
    int64_t *blk, dot;
    uint64_t *acc = NULL;
    uint32_t v, i, j;
    if (k > b->count) return ML_ERR_INVALID_ARGUMENT;
    d = ml_alloc_array(a, n, sizeof(int32_t));
    r = ml_alloc_array(a, n, sizeof(int32_t));
    blk = ml_alloc_array(a, (size_t)n * ML_BASIS_BLOCK, sizeof(int64_t));
    if (quant) acc = ml_alloc_array(a, n, sizeof(uint64_t));
    if (!d || !r || !blk || (quant && !acc)) {
        ml_free(a, d); ml_free(a, r); ml_free(a, blk); ml_free(a, acc);
        return ML_ERR_OUT_OF_MEMORY;
    }
    for (v = 0; v < V; v++) {
        if (v % ML_BASIS_BLOCK == 0)
            ml_basis_centred_block(frames, V, S, b->mean, v, V - v < ML_BASIS_BLOCK ? V - v : ML_BASIS_BLOCK, blk);
        for (i = 0; i < n; i++) d[i] = clamp_residual(blk[(size_t)(v % ML_BASIS_BLOCK) * n + i]);
        memcpy(r, d, n * sizeof(int32_t));
        if (acc) memset(acc, 0, n * sizeof(uint64_t));
        /* dot: the residual's product with vector j's beta; in the closed loop the
         * update of the residual by vector j also sums its product with vector
         * j + 1's (one pass over the residual instead of two; integer sums, so the
         * order does not matter) */
        dot = k > 0 ? residual_dot(r, b->beta, n) : 0;
        for (j = 0; j < k; j++) {
            const int32_t *next = j + 1 < k ? b->beta + (size_t)(j + 1) * n : NULL;
            int32_t c;
            c = project_round(dot, b->norm2[j], b->exps[j]);
            if (!quant) {
                out[(size_t)j * V + v] = c;
                if (next) dot = residual_dot(r, next, n);
                continue;
            }
            {
                const ml_basis_quant *qz = quant + j;
                const uint32_t lim = b->form16 ? ml_basis_form16_limit(qz->form16_u, qz->bias)
                                               : ml_dequant_limit(qz->step, qz->offset);
                int32_t q = ml_quantize(c, qz->step, qz->rounding), ch;
                if (q > (int32_t)lim) q = (int32_t)lim;
                if (q < -(int32_t)lim) q = -(int32_t)lim;
                out[(size_t)j * V + v] = q;
                /* form 1: the coefficient in units of step / 2^u against W */
                ch = b->form16 ? ml_basis_form16_coef(q, qz->form16_u, qz->bias) : ml_dequantize(q, qz->step, qz->offset);
                /* (after the last vector the residual is not needed) */
                if (next)
                    dot = ch ? ml_basis_residual_update(acc, r, d, b->scaled + (size_t)j * n, ch, E, next, n, isa)
                             : residual_dot(r, next, n);
            }
        }
    }
    ml_free(a, d); ml_free(a, r); ml_free(a, blk); ml_free(a, acc);
    return ML_OK;
}
