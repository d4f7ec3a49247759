/* The basis mode's 16-bit reconstruction (basis_form16.h; spec/format.md 14.3.1). */
#include "basis_form16.h"
#include "cpu_features.h"

#include <string.h>

#if (defined(__x86_64__) || defined(__i386__)) && defined(__SSE2__) && !defined(ML_F16_PLAIN)
#define ML_F16_SSE2 1
#include <emmintrin.h>
#endif
/* AVX2 kernels beside the build's own (gcc's and clang's target attribute), taken
 * when the processor runs them; the same wrapped sums, so the same output. */
#if defined(ML_F16_SSE2) && defined(ML_CPU_DISPATCH)
#define ML_F16_AVX2 1
#include <immintrin.h>
#endif

#define VB ML_F16_VB
#define FB 8   /* frames a kernel call keeps sums for */

/* The low and high halves of a pair as signed 16-bit values (portably). */
static int32_t lo16(uint32_t x) { const int32_t v = (int32_t)(x & 0xFFFFu); return v - ((v & 0x8000) << 1); }
static int32_t hi16(uint32_t x) { return lo16(x >> 16); }
static uint32_t pair(int32_t a, int32_t b) { return ((uint32_t)a & 0xFFFFu) | (((uint32_t)b & 0xFFFFu) << 16); }

int32_t ml_form16_value(uint32_t acc, uint32_t shift, int32_t mean, uint64_t *clamped)
{
    const int64_t A = acc >= 0x80000000u ? (int64_t)acc - ((int64_t)1 << 32) : (int64_t)acc;
    const int64_t r = ml_floor_shift64(A + ((int64_t)1 << (shift - 1)), shift);
    const int64_t g = (int64_t)mean + r;
    if (g > (1 << 24) - 1) { ++*clamped; return (1 << 24) - 1; }
    if (g < -((1 << 24) - 1)) { ++*clamped; return -((1 << 24) - 1); }
    return (int32_t)g;
}

uint32_t *ml_form16_pairs_alloc(const ml_allocator *a, uint32_t k, uint32_t V)
{
    const size_t nb = ((size_t)V + VB - 1) / VB, K2 = ((size_t)k + 1) / 2;
    return (uint32_t *)ml_alloc_zeroed(a, nb * K2 * VB + 1, sizeof(uint32_t));
}

void ml_form16_pairs_put(uint32_t *cp, uint32_t k, uint32_t V, uint32_t j, const int32_t *row)
{
    const size_t nb = (size_t)V / VB, K2 = ((size_t)k + 1) / 2, q = j / 2;
    /* row j is the low half of pair j / 2 when j is even, the high half when odd */
    const uint32_t keep = (j & 1) ? 0xFFFFu : 0xFFFF0000u, sh = (j & 1) ? 16 : 0;
    size_t blk, u;
    for (blk = 0; blk < nb; blk++) {
        uint32_t *d = cp + (blk * K2 + q) * VB;
        const int32_t *c = row + blk * VB;
        for (u = 0; u < VB; u++) d[u] = (d[u] & keep) | (((uint32_t)c[u] & 0xFFFFu) << sh);
    }
    if (nb * VB < V) {   /* the last block, partly past V (the rest stays 0) */
        uint32_t *d = cp + (nb * K2 + q) * VB;
        for (u = 0; nb * VB + u < V; u++) d[u] = (d[u] & keep) | (((uint32_t)row[nb * VB + u] & 0xFFFFu) << sh);
    }
}

int ml_form16_plan_init_pairs(ml_form16_plan *p, const ml_allocator *a, const int32_t *W, const int32_t *mean,
                              uint32_t S, uint32_t k, uint32_t shift, uint32_t *cp, uint32_t V)
{
    const uint32_t n = 3 * S, K2 = (k + 1) / 2;
    uint32_t q, i;
    memset(p, 0, sizeof *p);
    p->V = V; p->S = S; p->k = k; p->K2 = K2; p->shift = shift; p->mean = mean;
    p->cp = cp;
    /* FB - 1 rows of zeros past the last: the vector kernels always read a batch of
     * FB frames, and a segment's last batch may hold fewer (their sums are not used) */
    p->wp = (uint32_t *)ml_alloc_array(a, ((size_t)n + FB) * K2 + 1, sizeof(uint32_t));
    if (!p->cp || !p->wp) { ml_form16_plan_free(p, a); return ML_ERR_OUT_OF_MEMORY; }
    memset(p->wp + (size_t)n * K2, 0, ((size_t)FB * K2 + 1) * sizeof(uint32_t));
    for (i = 0; i < n; i++)
        for (q = 0; q < K2; q++)
            p->wp[(size_t)i * K2 + q] = pair(W[(size_t)(2 * q) * n + i], 2 * q + 1 < k ? W[(size_t)(2 * q + 1) * n + i] : 0);
    p->isa = ml_cpu_avx512_vnni() ? 2 : ml_cpu_avx2();
    return ML_OK;
}

int ml_form16_plan_init(ml_form16_plan *p, const ml_allocator *a, const int32_t *W, const int32_t *mean,
                        uint32_t S, uint32_t k, uint32_t shift, const int32_t *coef, size_t stride, uint32_t V)
{
    uint32_t *cp = ml_form16_pairs_alloc(a, k, V), j;
    if (cp)
        for (j = 0; j < k; j++) ml_form16_pairs_put(cp, k, V, j, coef + (size_t)j * stride);
    return ml_form16_plan_init_pairs(p, a, W, mean, S, k, shift, cp, V);
}

void ml_form16_plan_free(ml_form16_plan *p, const ml_allocator *a)
{
    ml_free(a, p->cp);
    ml_free(a, p->wp);
    p->cp = p->wp = NULL;
}

/* Writes sums s[f][u] of frames t .. t + nf - 1, axis a, vertices v0 .. v0 + nu - 1. */
static uint64_t finish_scalar(const ml_form16_plan *p, uint32_t s[FB][VB], uint32_t nf, uint32_t t, uint32_t t0,
                              uint32_t a, uint32_t v0, uint32_t nu, int32_t *out)
{
    uint64_t clamped = 0;
    uint32_t f, u;
    for (f = 0; f < nf; f++) {
        const int32_t m = p->mean[a * p->S + t + f];
        int32_t *o = out + ((size_t)(t + f - t0) * p->V + v0) * 3 + a;
        for (u = 0; u < nu; u++) o[3 * u] = ml_form16_value(s[f][u], p->shift, m, &clamped);
    }
    return clamped;
}

/* The plain kernel: the sums of one block, axis, frame range, pair by pair. */
static void sums_plain(const ml_form16_plan *p, size_t blk, uint32_t a, uint32_t t, uint32_t nf, uint32_t s[FB][VB])
{
    const uint32_t K2 = p->K2;
    const uint32_t *cp = p->cp + blk * K2 * VB;
    uint32_t f, q, u;
    for (f = 0; f < nf; f++) {
        const uint32_t *w = p->wp + (size_t)(a * p->S + t + f) * K2;
        for (u = 0; u < VB; u++) s[f][u] = 0;
        for (q = 0; q < K2; q++) {
            const int32_t w0 = lo16(w[q]), w1 = hi16(w[q]);
            for (u = 0; u < VB; u++) {
                const uint32_t c = cp[q * VB + u];
                /* each product below 2^30 in magnitude; the sum wraps modulo 2^32 */
                s[f][u] += (uint32_t)(lo16(c) * w0) + (uint32_t)(hi16(c) * w1);
            }
        }
    }
}

#if defined(ML_F16_SSE2)
/* SSE2: two vectors of 4 pairs for the block's 8 vertices, pmaddwd per pair. */
static void sums_sse2(const ml_form16_plan *p, size_t blk, uint32_t a, uint32_t t, uint32_t nf, uint32_t s[FB][VB])
{
    const uint32_t K2 = p->K2;
    const uint32_t *cp = p->cp + blk * K2 * VB;
    uint32_t f, q;
    for (f = 0; f < nf; f++) {
        const uint32_t *w = p->wp + (size_t)(a * p->S + t + f) * K2;
        __m128i s0 = _mm_setzero_si128(), s1 = _mm_setzero_si128();
        for (q = 0; q < K2; q++) {
            const __m128i wv = _mm_set1_epi32((int)w[q]);
            s0 = _mm_add_epi32(s0, _mm_madd_epi16(_mm_loadu_si128((const __m128i *)(const void *)(cp + q * VB)), wv));
            s1 = _mm_add_epi32(s1, _mm_madd_epi16(_mm_loadu_si128((const __m128i *)(const void *)(cp + q * VB + 4)), wv));
        }
        _mm_storeu_si128((__m128i *)(void *)&s[f][0], s0);
        _mm_storeu_si128((__m128i *)(void *)&s[f][4], s1);
    }
}
#endif

#if defined(ML_F16_AVX2)
#define ML_F16_TARGET __attribute__((target("avx2")))
/* AVX2, a full batch of FB frames: FB sums of 8 pairs in registers over the pairs,
 * one coefficient load and FB broadcasts of basis pairs per pair. */
ML_F16_TARGET static void sums_avx2_full(const ml_form16_plan *p, size_t blk, uint32_t a, uint32_t t,
                                         uint32_t s[FB][VB])
{
    const uint32_t K2 = p->K2;
    const uint32_t *cp = p->cp + blk * K2 * VB;
    const uint32_t *w = p->wp + (size_t)(a * p->S + t) * K2;
    __m256i s0 = _mm256_setzero_si256(), s1 = s0, s2 = s0, s3 = s0, s4 = s0, s5 = s0, s6 = s0, s7 = s0;
    uint32_t q;
    for (q = 0; q < K2; q++) {
        const __m256i c = _mm256_loadu_si256((const __m256i *)(const void *)(cp + q * VB));
        s0 = _mm256_add_epi32(s0, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[q])));
        s1 = _mm256_add_epi32(s1, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[K2 + q])));
        s2 = _mm256_add_epi32(s2, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[2 * K2 + q])));
        s3 = _mm256_add_epi32(s3, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[3 * K2 + q])));
        s4 = _mm256_add_epi32(s4, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[4 * K2 + q])));
        s5 = _mm256_add_epi32(s5, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[5 * K2 + q])));
        s6 = _mm256_add_epi32(s6, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[6 * K2 + q])));
        s7 = _mm256_add_epi32(s7, _mm256_madd_epi16(c, _mm256_set1_epi32((int)w[7 * K2 + q])));
    }
    _mm256_storeu_si256((__m256i *)(void *)s[0], s0); _mm256_storeu_si256((__m256i *)(void *)s[1], s1);
    _mm256_storeu_si256((__m256i *)(void *)s[2], s2); _mm256_storeu_si256((__m256i *)(void *)s[3], s3);
    _mm256_storeu_si256((__m256i *)(void *)s[4], s4); _mm256_storeu_si256((__m256i *)(void *)s[5], s5);
    _mm256_storeu_si256((__m256i *)(void *)s[6], s6); _mm256_storeu_si256((__m256i *)(void *)s[7], s7);
}

/* AVX2, two full blocks (16 vertices) at once, FB frames in two halves of 4: each
 * broadcast basis pair serves both blocks' coefficient vectors (8 sums in
 * registers), a third fewer instructions per product than one block at a time. */
ML_F16_TARGET static void sums_avx2_pair(const ml_form16_plan *p, size_t blk, uint32_t a, uint32_t t,
                                         uint32_t s0[FB][VB], uint32_t s1[FB][VB])
{
    const uint32_t K2 = p->K2;
    const uint32_t *cp0 = p->cp + blk * K2 * VB, *cp1 = cp0 + K2 * VB;
    uint32_t h, q;
    for (h = 0; h < FB; h += 4) {
        const uint32_t *w0 = p->wp + (size_t)(a * p->S + t + h) * K2, *w1 = w0 + K2, *w2 = w1 + K2, *w3 = w2 + K2;
        __m256i a0 = _mm256_setzero_si256(), a1 = a0, a2 = a0, a3 = a0, b0 = a0, b1 = a0, b2 = a0, b3 = a0;
        for (q = 0; q < K2; q++) {
            const __m256i c0 = _mm256_loadu_si256((const __m256i *)(const void *)(cp0 + q * VB));
            const __m256i c1 = _mm256_loadu_si256((const __m256i *)(const void *)(cp1 + q * VB));
            __m256i w = _mm256_set1_epi32((int)w0[q]);
            a0 = _mm256_add_epi32(a0, _mm256_madd_epi16(c0, w));
            b0 = _mm256_add_epi32(b0, _mm256_madd_epi16(c1, w));
            w = _mm256_set1_epi32((int)w1[q]);
            a1 = _mm256_add_epi32(a1, _mm256_madd_epi16(c0, w));
            b1 = _mm256_add_epi32(b1, _mm256_madd_epi16(c1, w));
            w = _mm256_set1_epi32((int)w2[q]);
            a2 = _mm256_add_epi32(a2, _mm256_madd_epi16(c0, w));
            b2 = _mm256_add_epi32(b2, _mm256_madd_epi16(c1, w));
            w = _mm256_set1_epi32((int)w3[q]);
            a3 = _mm256_add_epi32(a3, _mm256_madd_epi16(c0, w));
            b3 = _mm256_add_epi32(b3, _mm256_madd_epi16(c1, w));
        }
        _mm256_storeu_si256((__m256i *)(void *)s0[h], a0); _mm256_storeu_si256((__m256i *)(void *)s0[h + 1], a1);
        _mm256_storeu_si256((__m256i *)(void *)s0[h + 2], a2); _mm256_storeu_si256((__m256i *)(void *)s0[h + 3], a3);
        _mm256_storeu_si256((__m256i *)(void *)s1[h], b0); _mm256_storeu_si256((__m256i *)(void *)s1[h + 1], b1);
        _mm256_storeu_si256((__m256i *)(void *)s1[h + 2], b2); _mm256_storeu_si256((__m256i *)(void *)s1[h + 3], b3);
    }
}

#if defined(ML_F16_AVX2)
#define ML_F16_TARGET_VNNI __attribute__((target("avx2,avx512f,avx512bw,avx512vnni")))
/* acc + the pair products of c and the basis pair *w in every lane (vpdpwssd). gcc 12
 * copies all eight sums between registers around each vpdpwssd of the intrinsic;
 * written out, the instruction is the one clang emits for it, the basis pair
 * broadcast from memory. */
ML_F16_TARGET_VNNI static inline __m512i dpwssd_broadcast(__m512i acc, __m512i c, const uint32_t *w)
{
#if defined(__clang__)
    return _mm512_dpwssd_epi32(acc, c, _mm512_set1_epi32((int)*w));
#else
    __asm__("vpdpwssd %2%{1to16%}, %1, %0" : "+v"(acc) : "v"(c), "m"(*w));
    return acc;
#endif
}

/* AVX-512 VNNI, two full blocks (16 vertices) at once, all FB frames: a vector holds
 * one pair of both blocks' coefficients, and vpdpwssd multiplies the pairs and adds
 * to the 32-bit sums in one instruction where AVX2 takes a pmaddwd and an add per 8
 * vertices. The same wrapped sums: each lane's two products sum below 2^31 in
 * magnitude (|c|, |W| <= 32767) and the accumulation wraps modulo 2^32. s[f] holds
 * frame t + f's sums of the 16 vertices, the first block's first. */
ML_F16_TARGET_VNNI static void sums_vnni_pair(const ml_form16_plan *p, size_t blk, uint32_t a, uint32_t t,
                                             uint32_t s[FB][2 * VB])
{
    const size_t K2 = p->K2;
    const uint32_t *cp0 = p->cp + blk * K2 * VB;
    const uint32_t *w0 = p->wp + (size_t)(a * p->S + t) * K2, *w1 = w0 + K2, *w2 = w1 + K2, *w3 = w2 + K2;
    const uint32_t *w4 = w3 + K2, *w5 = w4 + K2, *w6 = w5 + K2, *w7 = w6 + K2;
    __m512i a0 = _mm512_setzero_si512(), a1 = a0, a2 = a0, a3 = a0, a4 = a0, a5 = a0, a6 = a0, a7 = a0;
    size_t q;
    for (q = 0; q < K2; q++) {
        const uint32_t *c0 = cp0 + q * VB;
        const __m512i c = _mm512_inserti64x4(_mm512_castsi256_si512(_mm256_loadu_si256((const __m256i *)(const void *)c0)),
                                             _mm256_loadu_si256((const __m256i *)(const void *)(c0 + K2 * VB)), 1);
        a0 = dpwssd_broadcast(a0, c, w0 + q);
        a1 = dpwssd_broadcast(a1, c, w1 + q);
        a2 = dpwssd_broadcast(a2, c, w2 + q);
        a3 = dpwssd_broadcast(a3, c, w3 + q);
        a4 = dpwssd_broadcast(a4, c, w4 + q);
        a5 = dpwssd_broadcast(a5, c, w5 + q);
        a6 = dpwssd_broadcast(a6, c, w6 + q);
        a7 = dpwssd_broadcast(a7, c, w7 + q);
    }
    _mm512_storeu_si512((void *)s[0], a0); _mm512_storeu_si512((void *)s[1], a1);
    _mm512_storeu_si512((void *)s[2], a2); _mm512_storeu_si512((void *)s[3], a3);
    _mm512_storeu_si512((void *)s[4], a4); _mm512_storeu_si512((void *)s[5], a5);
    _mm512_storeu_si512((void *)s[6], a6); _mm512_storeu_si512((void *)s[7], a7);
}

/* finish_vector for the 16 sums of a pair of blocks (AVX-512F): the same rounding,
 * mean and clamp, the clamped lanes counted from the comparison masks. */
ML_F16_TARGET_VNNI static inline __m512i finish_vector16(const ml_form16_plan *p, const uint32_t *s, int32_t mean,
                                                         uint64_t *clamped)
{
    const __m128i g = _mm_cvtsi32_si128((int)p->shift), g1 = _mm_cvtsi32_si128((int)p->shift - 1);
    const __m512i hi = _mm512_set1_epi32((1 << 24) - 1), lo = _mm512_set1_epi32(-((1 << 24) - 1));
    const __m512i A = _mm512_loadu_si512((const void *)s);
    const __m512i r = _mm512_add_epi32(_mm512_sra_epi32(A, g), _mm512_and_si512(_mm512_sra_epi32(A, g1), _mm512_set1_epi32(1)));
    const __m512i x = _mm512_add_epi32(r, _mm512_set1_epi32(mean));
    unsigned over = (unsigned)(_mm512_cmpgt_epi32_mask(x, hi) | _mm512_cmpgt_epi32_mask(lo, x));
    while (over) { ++*clamped; over &= over - 1; }
    return _mm512_max_epi32(_mm512_min_epi32(x, hi), lo);
}

/* The three axes' sums of FB frames of 16 vertices (a pair of full blocks), finished
 * and stored interleaved, x y z per vertex: 48 values a frame in three vector
 * stores, each vector's lanes gathered from the axes by one permutation and two
 * masked ones (lane i of output vector j is axis (16 j + i) mod 3 of vertex
 * (16 j + i) / 3). */
ML_F16_TARGET_VNNI static uint64_t finish_avx512_xyz(const ml_form16_plan *p, uint32_t s[3][FB][2 * VB], uint32_t nf,
                                                     uint32_t t, uint32_t t0, uint32_t v0, int32_t *out)
{
    const __m512i i0 = _mm512_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5);
    const __m512i i1 = _mm512_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7, 8, 8, 8, 9, 9, 9, 10, 10);
    const __m512i i2 = _mm512_setr_epi32(10, 11, 11, 11, 12, 12, 12, 13, 13, 13, 14, 14, 14, 15, 15, 15);
    /* the lanes of each output vector that hold y and z (x: the rest) */
    const __mmask16 y0 = 0x2492, z0 = 0x4924, y1 = 0x9249, z1 = 0x2492, y2 = 0x4924, z2 = 0x9249;
    uint64_t clamped = 0;
    uint32_t f;
    for (f = 0; f < nf; f++) {
        int32_t *o = out + ((size_t)(t + f - t0) * p->V + v0) * 3;
        const __m512i x = finish_vector16(p, s[0][f], p->mean[t + f], &clamped);
        const __m512i y = finish_vector16(p, s[1][f], p->mean[p->S + t + f], &clamped);
        const __m512i z = finish_vector16(p, s[2][f], p->mean[2 * p->S + t + f], &clamped);
        _mm512_storeu_si512((void *)o, _mm512_mask_permutexvar_epi32(_mm512_mask_permutexvar_epi32(
                                _mm512_permutexvar_epi32(i0, x), y0, i0, y), z0, i0, z));
        _mm512_storeu_si512((void *)(o + 16), _mm512_mask_permutexvar_epi32(_mm512_mask_permutexvar_epi32(
                                _mm512_permutexvar_epi32(i1, x), y1, i1, y), z1, i1, z));
        _mm512_storeu_si512((void *)(o + 32), _mm512_mask_permutexvar_epi32(_mm512_mask_permutexvar_epi32(
                                _mm512_permutexvar_epi32(i2, x), y2, i2, y), z2, i2, z));
    }
    return clamped;
}
#endif

/* The finish of 8 sums A of one axis and frame in AVX2: floor((A + 2^(G-1)) / 2^G)
 * as (A >> G) + ((A >> (G-1)) & 1), the mean added (|mean| < 2^24, |r| < 2^30: no
 * overflow), clamped; *clamped counts the clamped lanes below nu. */
ML_F16_TARGET static inline __m256i finish_vector(const ml_form16_plan *p, const uint32_t *s, int32_t mean, uint32_t nu,
                                           uint64_t *clamped)
{
    const __m128i g = _mm_cvtsi32_si128((int)p->shift), g1 = _mm_cvtsi32_si128((int)p->shift - 1);
    const __m256i hi = _mm256_set1_epi32((1 << 24) - 1), lo = _mm256_set1_epi32(-((1 << 24) - 1));
    const __m256i A = _mm256_loadu_si256((const __m256i *)(const void *)s);
    const __m256i r = _mm256_add_epi32(_mm256_sra_epi32(A, g), _mm256_and_si256(_mm256_sra_epi32(A, g1), _mm256_set1_epi32(1)));
    const __m256i x = _mm256_add_epi32(r, _mm256_set1_epi32(mean));
    const __m256i over = _mm256_or_si256(_mm256_cmpgt_epi32(x, hi), _mm256_cmpgt_epi32(lo, x));
    unsigned mask = (unsigned)_mm256_movemask_ps(_mm256_castsi256_ps(over)) & ((1u << nu) - 1u);
    while (mask) { ++*clamped; mask &= mask - 1; }
    return _mm256_max_epi32(_mm256_min_epi32(x, hi), lo);
}

/* The finish of FB frames x 8 vertices of one axis; the values go to their
 * interleaved places one by one (a partial block: nu vertices). */
ML_F16_TARGET static uint64_t finish_avx2(const ml_form16_plan *p, uint32_t s[FB][VB], uint32_t nf, uint32_t t,
                                          uint32_t t0, uint32_t a, uint32_t v0, uint32_t nu, int32_t *out)
{
    uint64_t clamped = 0;
    uint32_t f, u;
    for (f = 0; f < nf; f++) {
        int32_t v[VB];
        int32_t *o = out + ((size_t)(t + f - t0) * p->V + v0) * 3 + a;
        _mm256_storeu_si256((__m256i *)(void *)v, finish_vector(p, s[f], p->mean[a * p->S + t + f], nu, &clamped));
        for (u = 0; u < nu; u++) o[3 * u] = v[u];
    }
    return clamped;
}
#endif

#if defined(ML_F16_AVX2)
/* The three axes' sums of FB frames of a full block of 8 vertices, finished by
 * finish_vector and stored interleaved (x y z per vertex, 24 values a frame, 3
 * vector stores): each output vector picks its lanes from the three axes'
 * vectors by one permutation each and two blends (a scalar store per value was a
 * third of the reconstruction's time). */
ML_F16_TARGET static uint64_t finish_avx2_xyz(const ml_form16_plan *p, uint32_t s[3][FB][VB], uint32_t nf, uint32_t t,
                                              uint32_t t0, uint32_t v0, int32_t *out)
{
    const __m256i i0 = _mm256_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2), i1 = _mm256_setr_epi32(2, 3, 3, 3, 4, 4, 4, 5);
    const __m256i i2 = _mm256_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7);
    uint64_t clamped = 0;
    uint32_t f, a;
    for (f = 0; f < nf; f++) {
        __m256i y[3];
        int32_t *o = out + ((size_t)(t + f - t0) * p->V + v0) * 3;
        for (a = 0; a < 3; a++) y[a] = finish_vector(p, s[a][f], p->mean[a * p->S + t + f], VB, &clamped);
        _mm256_storeu_si256((__m256i *)(void *)o,
                            _mm256_blend_epi32(_mm256_blend_epi32(_mm256_permutevar8x32_epi32(y[0], i0),
                                                                  _mm256_permutevar8x32_epi32(y[1], i0), 0x92),
                                               _mm256_permutevar8x32_epi32(y[2], i0), 0x24));
        _mm256_storeu_si256((__m256i *)(void *)(o + 8),
                            _mm256_blend_epi32(_mm256_blend_epi32(_mm256_permutevar8x32_epi32(y[0], i1),
                                                                  _mm256_permutevar8x32_epi32(y[1], i1), 0x24),
                                               _mm256_permutevar8x32_epi32(y[2], i1), 0x49));
        _mm256_storeu_si256((__m256i *)(void *)(o + 16),
                            _mm256_blend_epi32(_mm256_blend_epi32(_mm256_permutevar8x32_epi32(y[0], i2),
                                                                  _mm256_permutevar8x32_epi32(y[1], i2), 0x49),
                                               _mm256_permutevar8x32_epi32(y[2], i2), 0x92));
    }
    return clamped;
}
#endif

/* Frames t0 <= t < t1 of block blk (out as ml_form16_reconstruct's), by the plan's
 * isa, with s as scratch. */
static uint64_t reconstruct_block(const ml_form16_plan *p, size_t blk, uint32_t t0, uint32_t t1, int32_t *out,
                                  uint32_t s[FB][VB])
{
    const uint32_t v0 = (uint32_t)(blk * VB), nu = p->V - v0 < VB ? p->V - v0 : VB;
    uint64_t clamped = 0;
    uint32_t t, a;
    for (t = t0; t < t1; t += FB) {
        const uint32_t nf = t1 - t < FB ? t1 - t : FB;
#if defined(ML_F16_AVX2)
        /* (a batch of fewer than FB frames reads the basis's zero rows past its end) */
        if (p->isa >= 1 && nu == VB) {
            uint32_t s3[3][FB][VB];
            for (a = 0; a < 3; a++) sums_avx2_full(p, blk, a, t, s3[a]);
            clamped += finish_avx2_xyz(p, s3, nf, t, t0, v0, out);
            continue;
        }
#endif
        for (a = 0; a < 3; a++) {
#if defined(ML_F16_AVX2)
            if (p->isa >= 1) {
                sums_avx2_full(p, blk, a, t, s);
                clamped += finish_avx2(p, s, nf, t, t0, a, v0, nu, out);
                continue;
            }
#endif
#if defined(ML_F16_SSE2)
            if (p->isa >= 0) sums_sse2(p, blk, a, t, nf, s);
            else
#endif
                sums_plain(p, blk, a, t, nf, s);
            clamped += finish_scalar(p, s, nf, t, t0, a, v0, nu, out);
        }
    }
    return clamped;
}

uint64_t ml_form16_reconstruct(const ml_form16_plan *p, uint32_t t0, uint32_t t1, int32_t *out)
{
    const size_t nb = ((size_t)p->V + VB - 1) / VB;
    uint32_t s[FB][VB];
    uint64_t clamped = 0;
    size_t blk;
    for (blk = 0; blk < nb; blk++) {
#if defined(ML_F16_AVX2)
        const uint32_t v0 = (uint32_t)(blk * VB);
        if (p->isa >= 1 && p->V - v0 >= 2 * VB) {
            /* two full blocks together, a batch of FB frames at a time (the last
             * batch may be short: the kernels read zero rows past the basis) */
            uint32_t s3[3][FB][VB], u3[3][FB][VB], w3[3][FB][2 * VB], t, a;
            for (t = t0; t < t1; t += FB) {
                const uint32_t nf = t1 - t < FB ? t1 - t : FB;
                if (p->isa == 2) {
                    for (a = 0; a < 3; a++) sums_vnni_pair(p, blk, a, t, w3[a]);
                    clamped += finish_avx512_xyz(p, w3, nf, t, t0, v0, out);
                    continue;
                }
                for (a = 0; a < 3; a++) sums_avx2_pair(p, blk, a, t, s3[a], u3[a]);
                clamped += finish_avx2_xyz(p, s3, nf, t, t0, v0, out);
                clamped += finish_avx2_xyz(p, u3, nf, t, t0, v0 + VB, out);
            }
            blk++;
            continue;
        }
#endif
        clamped += reconstruct_block(p, blk, t0, t1, out, s);
    }
    return clamped;
}
