/* The basis encoder's closed-loop residual update (basis_residual.h). */
#include "basis_residual.h"
#include "cpu_features.h"

/* AVX2 beside the build's own code (gcc's and clang's target attribute), taken when
 * the processor runs it, as basis_form16.c does; exact integers either way. */
#if defined(ML_CPU_DISPATCH) && !defined(ML_F16_PLAIN)
#define ML_RESIDUAL_AVX2 1
#include <immintrin.h>
#endif

#define SIGN64 ((uint64_t)1 << 63)
#define Y_MAX ((int64_t)1 << 32)
#define R_MAX ML_BASIS_RESIDUAL_MAX

static inline int64_t clamp64(int64_t x, int64_t m) { return x > m ? m : x < -m ? -m : x; }

/* Entries i0 .. n-1 one at a time (the plain kernel, and the AVX2 one's tail). */
static int64_t update_plain(uint64_t *acc, int32_t *r, const int32_t *d, const int32_t *bs, int32_t ch, uint32_t E,
                            const int32_t *next, uint32_t i0, uint32_t n)
{
    const uint64_t cu = (uint64_t)(int64_t)ch;
    int64_t dot = 0;
    uint32_t i;
    for (i = i0; i < n; i++) {
        int64_t y;
        acc[i] += cu * (uint64_t)(int64_t)bs[i];
        y = clamp64(ml_basis_shift_acc(acc[i], E), Y_MAX);
        r[i] = (int32_t)clamp64((int64_t)d[i] - y, R_MAX);
        dot += (int64_t)r[i] * next[i];
    }
    return dot;
}

#if defined(ML_RESIDUAL_AVX2)
#define ML_RESIDUAL_TARGET __attribute__((target("avx2")))

/* x clamped to +-m, 4 signed 64-bit lanes (64-bit compares: AVX2 has them). */
ML_RESIDUAL_TARGET static inline __m256i clamp4(__m256i x, __m256i m, __m256i neg_m)
{
    x = _mm256_blendv_epi8(x, m, _mm256_cmpgt_epi64(x, m));
    return _mm256_blendv_epi8(x, neg_m, _mm256_cmpgt_epi64(neg_m, x));
}

/* Four entries a step: the products by vpmuldq (signed 32 x 32 -> 64 bits: ch and bs
 * are 32-bit, so is r after its clamp), the shift as ml_basis_shift_acc writes it
 * (logical shifts of the offset value). */
ML_RESIDUAL_TARGET static int64_t update_avx2(uint64_t *acc, int32_t *r, const int32_t *d, const int32_t *bs,
                                              int32_t ch, uint32_t E, const int32_t *next, uint32_t n)
{
    const __m256i c = _mm256_set1_epi64x((int64_t)ch);
    const __m256i half = _mm256_set1_epi64x((int64_t)(((uint64_t)1 << E) >> 1));
    const __m256i sign = _mm256_set1_epi64x((int64_t)SIGN64);
    const __m256i bias = _mm256_set1_epi64x((int64_t)(SIGN64 >> E));
    const __m256i ymax = _mm256_set1_epi64x(Y_MAX), nymax = _mm256_set1_epi64x(-Y_MAX);
    const __m256i rmax = _mm256_set1_epi64x(R_MAX), nrmax = _mm256_set1_epi64x(-R_MAX);
    const __m256i low_halves = _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6);
    const __m128i count = _mm_cvtsi32_si128((int)E);
    __m256i dot4 = _mm256_setzero_si256();
    int64_t lanes[4], dot;
    uint32_t i;
    for (i = 0; i + 4 <= n; i += 4) {
        const __m256i b = _mm256_cvtepi32_epi64(_mm_loadu_si128((const __m128i *)(const void *)(bs + i)));
        const __m256i dv = _mm256_cvtepi32_epi64(_mm_loadu_si128((const __m128i *)(const void *)(d + i)));
        const __m256i nx = _mm256_cvtepi32_epi64(_mm_loadu_si128((const __m128i *)(const void *)(next + i)));
        __m256i a = _mm256_loadu_si256((const __m256i *)(const void *)(acc + i)), y, rv;
        a = _mm256_add_epi64(a, _mm256_mul_epi32(c, b));
        _mm256_storeu_si256((__m256i *)(void *)(acc + i), a);
        y = _mm256_sub_epi64(_mm256_srl_epi64(_mm256_xor_si256(_mm256_add_epi64(a, half), sign), count), bias);
        y = clamp4(y, ymax, nymax);
        rv = clamp4(_mm256_sub_epi64(dv, y), rmax, nrmax);
        dot4 = _mm256_add_epi64(dot4, _mm256_mul_epi32(rv, nx));
        _mm_storeu_si128((__m128i *)(void *)(r + i),
                         _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(rv, low_halves)));
    }
    _mm256_storeu_si256((__m256i *)(void *)lanes, dot4);
    /* lane sums modulo 2^64, then the tail: the exact sum, as it fits 64 bits */
    dot = ml_to_signed64((uint64_t)lanes[0] + (uint64_t)lanes[1] + (uint64_t)lanes[2] + (uint64_t)lanes[3]);
    return ml_to_signed64((uint64_t)dot + (uint64_t)update_plain(acc, r, d, bs, ch, E, next, i, n));
}
/* Eight entries a step in AVX-512F: the same operations, with 64-bit min and max
 * for the clamps (AVX2 has none) and the residuals narrowed by vpmovqd. */
#define ML_RESIDUAL_TARGET512 __attribute__((target("avx2,avx512f")))
ML_RESIDUAL_TARGET512 static int64_t update_avx512(uint64_t *acc, int32_t *r, const int32_t *d, const int32_t *bs,
                                                  int32_t ch, uint32_t E, const int32_t *next, uint32_t n)
{
    const __m512i c = _mm512_set1_epi64((int64_t)ch);
    const __m512i half = _mm512_set1_epi64((int64_t)(((uint64_t)1 << E) >> 1));
    const __m512i sign = _mm512_set1_epi64((int64_t)SIGN64);
    const __m512i bias = _mm512_set1_epi64((int64_t)(SIGN64 >> E));
    const __m512i ymax = _mm512_set1_epi64(Y_MAX), nymax = _mm512_set1_epi64(-Y_MAX);
    const __m512i rmax = _mm512_set1_epi64(R_MAX), nrmax = _mm512_set1_epi64(-R_MAX);
    const __m128i count = _mm_cvtsi32_si128((int)E);
    __m512i dot8 = _mm512_setzero_si512();
    int64_t lanes[8];
    uint64_t dot = 0;
    uint32_t i, l;
    for (i = 0; i + 8 <= n; i += 8) {
        const __m512i b = _mm512_cvtepi32_epi64(_mm256_loadu_si256((const __m256i *)(const void *)(bs + i)));
        const __m512i dv = _mm512_cvtepi32_epi64(_mm256_loadu_si256((const __m256i *)(const void *)(d + i)));
        const __m512i nx = _mm512_cvtepi32_epi64(_mm256_loadu_si256((const __m256i *)(const void *)(next + i)));
        __m512i a = _mm512_loadu_si512((const void *)(acc + i)), y, rv;
        a = _mm512_add_epi64(a, _mm512_mul_epi32(c, b));
        _mm512_storeu_si512((void *)(acc + i), a);
        y = _mm512_sub_epi64(_mm512_srl_epi64(_mm512_xor_si512(_mm512_add_epi64(a, half), sign), count), bias);
        y = _mm512_min_epi64(_mm512_max_epi64(y, nymax), ymax);
        rv = _mm512_min_epi64(_mm512_max_epi64(_mm512_sub_epi64(dv, y), nrmax), rmax);
        dot8 = _mm512_add_epi64(dot8, _mm512_mul_epi32(rv, nx));
        _mm256_storeu_si256((__m256i *)(void *)(r + i), _mm512_cvtepi64_epi32(rv));
    }
    _mm512_storeu_si512((void *)lanes, dot8);
    for (l = 0; l < 8; l++) dot += (uint64_t)lanes[l];   /* modulo 2^64, as the sum fits */
    return ml_to_signed64(dot + (uint64_t)update_plain(acc, r, d, bs, ch, E, next, i, n));
}
#endif

int64_t ml_basis_residual_update(uint64_t *acc, int32_t *r, const int32_t *d, const int32_t *bs, int32_t ch,
                                 uint32_t E, const int32_t *next, uint32_t n, int isa)
{
#if defined(ML_RESIDUAL_AVX2)
    if (isa == 2) return update_avx512(acc, r, d, bs, ch, E, next, n);
    if (isa == 1) return update_avx2(acc, r, d, bs, ch, E, next, n);
#endif
    (void)isa;
    return update_plain(acc, r, d, bs, ch, E, next, 0, n);
}

int ml_basis_residual_isa(void)
{
#if defined(ML_RESIDUAL_AVX2)
    if (ml_cpu_avx512f()) return 2;
    if (ml_cpu_avx2()) return 1;
#endif
    return 0;
}
