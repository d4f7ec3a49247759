/* arans.h: a prototype coefficient coder for coef_probe (not the format's): adaptive
 * multi-symbol rANS with the three axes of a coefficient frame decoded in lock step.
 *
 * Each value is one token of 16 (0; +1, -1, ..., +7, -7 as 2|v| - (v > 0); 15 an escape:
 * |v| >= 8, then a sign bit, the Exp-Golomb length of |v| - 8 as a token of an adaptive
 * table of its own and the suffix as uniform symbols), coded with an adaptive table per
 * band, axis and context: the format's class of |v[i-1]| + |v[i-2]| times the sign of
 * v[i-1] (18; the class alone cost 3 points more). A table holds cumulative counts
 * c[0..16] of a total of 2^15 - 16, the frequency of token s being c[s+1] - c[s] + 1
 * (never zero); after each token every c[i] moves 1/2^rate of the way toward 0
 * (i <= s) or the total (i > s), rounded up (so a table can go all the way to a
 * symbol's floor), the rate 4, 5, 6 then 7 after 16, 48 and 128 uses (as AV1's; a
 * fixed rate cost 1-3 points more). Each array starts with an adaptive "all zero"
 * flag (a two-symbol table). rANS: 32-bit states in [2^16, 2^32), 15-bit frequencies,
 * 16-bit renormalisation (one word at most per symbol), one state per axis; the
 * decoder interleaves the three axes' symbols value by value (so their serial chains
 * overlap) and reads every state's words from one stream in the order it decodes. The
 * encoder simulates the decoder's models forward, recording each symbol's (state,
 * start, frequency), then codes the records backwards. The search for a token and the
 * table's update take SSE2 (two vectors of 8 counts) where the build has it. */
#ifndef ML_BENCH_ARANS_H
#define ML_BENCH_ARANS_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define AR_PBITS 15
#define AR_M (1u << AR_PBITS)
#define AR_L (1u << 16)
#define AR_NSYM 16
#define AR_TOTAL (AR_M - AR_NSYM)
#define AR_ESC 15
#define AR_ESC_MAG 8
#define AR_BANDS 9
#define AR_CLASSES 18
#define AR_CTX(CA, CB, PS) (ar_class_of_sum[(CA) + (CB)] * 3u + (PS))

#if defined(__SSE2__) && defined(__GNUC__)
#include <emmintrin.h>
#define AR_SSE2 1
#endif
/* the decoder's steps inlined into its loops (gcc kept them calls, the states in memory) */
#if defined(__GNUC__)
#define AR_INLINE __attribute__((always_inline))
#else
#define AR_INLINE
#endif

/* c[0..15] one aligned 32-byte row (two SSE2 vectors); c[16] = AR_TOTAL */
typedef struct ar_cdf { uint16_t c[AR_NSYM + 1]; uint16_t count; uint16_t pad[14]; } ar_cdf;
typedef struct ar_flag { uint16_t p; } ar_flag;   /* frequency of 0 (all zero) */

typedef struct ar_model {
    ar_cdf tok[AR_BANDS][3][AR_CLASSES];
    ar_flag flag[AR_BANDS][3];
    ar_cdf esc[AR_BANDS][3];       /* an escape's Exp-Golomb length L (15: 15 + 4 raw bits) */
} ar_model;

static const unsigned char ar_class_of_sum[19] = { 0, 1, 2, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5 };

static void ar_model_init(ar_model *m)
{
    uint32_t b, a, k, i;
    for (b = 0; b < AR_BANDS; b++)
        for (a = 0; a < 3; a++) {
            for (k = 0; k < AR_CLASSES; k++) {
                for (i = 0; i <= AR_NSYM; i++) m->tok[b][a][k].c[i] = (uint16_t)(i * AR_TOTAL / AR_NSYM);
                m->tok[b][a][k].count = 0;
            }
            m->flag[b][a].p = AR_M / 2;
            for (i = 0; i <= AR_NSYM; i++) m->esc[b][a].c[i] = (uint16_t)(i * AR_TOTAL / AR_NSYM);
            m->esc[b][a].count = 0;
        }
}

static inline unsigned ar_rate(const ar_cdf *t) { return 4u + (t->count > 15) + (t->count > 47) + (t->count > 127); }

AR_INLINE static inline void ar_update(ar_cdf *t, uint32_t s)
#if defined(AR_SSE2)
{
    const unsigned rate = ar_rate(t);
    const __m128i idx0 = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7), idx1 = _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15);
    const __m128i sv = _mm_set1_epi16((short)s), r1 = _mm_set1_epi16((short)((1u << rate) - 1u));
    const __m128i tot = _mm_set1_epi16((short)AR_TOTAL), sh = _mm_cvtsi32_si128((int)rate);
    __m128i c0 = _mm_loadu_si128((const __m128i *)(const void *)t->c);
    __m128i c1 = _mm_loadu_si128((const __m128i *)(const void *)(t->c + 8));
    const __m128i g0 = _mm_cmpgt_epi16(idx0, sv), g1 = _mm_cmpgt_epi16(idx1, sv);
    const __m128i u0 = _mm_srl_epi16(_mm_add_epi16(_mm_sub_epi16(tot, c0), r1), sh);
    const __m128i u1 = _mm_srl_epi16(_mm_add_epi16(_mm_sub_epi16(tot, c1), r1), sh);
    const __m128i d0 = _mm_srl_epi16(_mm_add_epi16(c0, r1), sh), d1 = _mm_srl_epi16(_mm_add_epi16(c1, r1), sh);
    c0 = _mm_add_epi16(c0, _mm_sub_epi16(_mm_and_si128(g0, u0), _mm_andnot_si128(g0, d0)));
    c1 = _mm_add_epi16(c1, _mm_sub_epi16(_mm_and_si128(g1, u1), _mm_andnot_si128(g1, d1)));
    _mm_storeu_si128((__m128i *)(void *)t->c, c0);
    _mm_storeu_si128((__m128i *)(void *)(t->c + 8), c1);
    t->count = (uint16_t)(t->count + (t->count < 255));
}
#else
{
    const unsigned rate = ar_rate(t);
    uint32_t i;
    for (i = 1; i < AR_NSYM; i++) {
        const uint32_t c = t->c[i];
        t->c[i] = (uint16_t)(i <= s ? c - ((c + (1u << rate) - 1) >> rate) : c + ((AR_TOTAL - c + (1u << rate) - 1) >> rate));
    }
    t->count = (uint16_t)(t->count + (t->count < 255));
}
#endif

static inline void ar_flag_update(ar_flag *f, int bit)
{
    if (!bit) f->p = (uint16_t)(f->p + ((AR_M - 64 - f->p) >> 4));
    else f->p = (uint16_t)(f->p - ((f->p - 64) >> 4));   /* within [64, AR_M - 64] */
}

static inline uint32_t ar_token_of(int32_t v)
{
    const uint32_t m = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    if (m >= AR_ESC_MAG) return AR_ESC;
    return m == 0 ? 0 : 2 * m - (v > 0);
}

/* the magnitude a token gives the context (an escape counts as 9, the largest the
 * class tells apart) */
static inline uint32_t ar_ctx_mag(uint32_t s) { return s == AR_ESC ? 9u : (s + 1) >> 1; }

/* ------------------------------------------------------------------ encoder */

typedef struct ar_op { uint16_t start, freq; uint8_t st; } ar_op;
typedef struct ar_ops { ar_op *op; size_t n, cap; } ar_ops;

static void ar_push(ar_ops *o, uint32_t st, uint32_t start, uint32_t freq)
{
    if (o->n == o->cap) o->op = (ar_op *)realloc(o->op, sizeof(ar_op) * (o->cap = o->cap ? 2 * o->cap : 4096));
    o->op[o->n].start = (uint16_t)start;
    o->op[o->n].freq = (uint16_t)freq;
    o->op[o->n].st = (uint8_t)st;
    o->n++;
}

/* nb < AR_PBITS raw bits as a uniform symbol */
static void ar_push_bits(ar_ops *o, uint32_t st, uint32_t bits, uint32_t nb)
{
    ar_push(o, st, bits << (AR_PBITS - nb), 1u << (AR_PBITS - nb));
}

static void ar_push_token(ar_ops *o, uint32_t st, ar_cdf *t, uint32_t s)
{
    const uint32_t lo = t->c[s] + s, hi = t->c[s + 1] + s + 1;
    ar_push(o, st, lo, hi - lo);
    ar_update(t, s);
}

static void ar_push_token(ar_ops *o, uint32_t st, ar_cdf *t, uint32_t s);
static void ar_push_escape(ar_ops *o, uint32_t st, ar_cdf *esc, int32_t v)
{
    const uint32_t m = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v, val = m - AR_ESC_MAG + 1;
    uint32_t L = 0, k;
    while ((val >> (L + 1)) != 0) L++;
    ar_push_bits(o, st, v < 0, 1);
    ar_push_token(o, st, esc, L < 15 ? L : 15);
    if (L >= 15) ar_push_bits(o, st, L - 15, 4);
    for (k = L; k > 0;) {
        const uint32_t nb = k > AR_PBITS - 3 ? AR_PBITS - 3 : k;
        k -= nb;
        ar_push_bits(o, st, (val >> k) & ((1u << nb) - 1u), nb);
    }
}

/* The symbols of the three arrays v[0..2] (n values each) of one coefficient frame. */
static void ar_encode_frame(ar_ops *o, ar_model *m, uint32_t band, const int32_t *const v[3], uint32_t n)
{
    uint32_t a, i, act[3], na = 0, ca[3] = { 0, 0, 0 }, cb[3] = { 0, 0, 0 }, ps[3] = { 0, 0, 0 };
    for (a = 0; a < 3; a++) {
        ar_flag *f = &m->flag[band][a];
        int any = 0;
        for (i = 0; i < n; i++) if (v[a][i]) { any = 1; break; }
        if (!any) ar_push(o, a, 0, f->p);
        else { ar_push(o, a, f->p, AR_M - f->p); act[na++] = a; }
        ar_flag_update(f, any);
    }
    for (i = 0; i < n; i++)
        for (a = 0; a < na; a++) {
            const uint32_t ax = act[a];
            const int32_t x = v[ax][i];
            const uint32_t s = ar_token_of(x);
            ar_push_token(o, ax, &m->tok[band][ax][AR_CTX(ca[ax], cb[ax], ps[ax])], s);
            ps[ax] = x == 0 ? 0u : x > 0 ? 1u : 2u;
            if (s == AR_ESC) ar_push_escape(o, ax, &m->esc[band][ax], x);
            cb[ax] = ca[ax];
            ca[ax] = ar_ctx_mag(s);
        }
}

static void ar_put16(uint8_t *p, uint32_t w) { p[0] = (uint8_t)w; p[1] = (uint8_t)(w >> 8); }

/* Codes the records backwards; returns a malloc'ed buffer (8 bytes of padding after). */
static uint8_t *ar_finish_bits(const ar_ops *o, size_t *size, unsigned pbits)
{
    size_t cap = o->n * 2 + 64, k;
    uint8_t *buf = (uint8_t *)malloc(cap), *ptr = buf + cap, *out;
    uint32_t x[3] = { AR_L, AR_L, AR_L }, s;
    for (k = o->n; k-- > 0;) {
        const ar_op *op = &o->op[k];
        uint32_t *st = &x[op->st];
        if ((uint64_t)*st >= ((uint64_t)op->freq << (32 - pbits))) { ptr -= 2; ar_put16(ptr, *st & 0xFFFFu); *st >>= 16; }
        *st = ((*st / op->freq) << pbits) + (*st % op->freq) + op->start;
    }
    for (s = 3; s-- > 0;) { ptr -= 4; ar_put16(ptr, x[s] & 0xFFFFu); ar_put16(ptr + 2, x[s] >> 16); }
    *size = (size_t)(buf + cap - ptr);
    out = (uint8_t *)malloc(*size + 8);
    memcpy(out, ptr, *size);
    memset(out + *size, 0, 8);
    free(buf);
    return out;
}

static uint8_t *ar_finish(const ar_ops *o, size_t *size) { return ar_finish_bits(o, size, AR_PBITS); }

/* ------------------------------------------------------------------ decoder */

typedef struct ar_dec { uint32_t x[3]; const uint8_t *p; } ar_dec;

static inline uint32_t ar_get16(const uint8_t *p) { return (uint32_t)p[0] | ((uint32_t)p[1] << 8); }

static void ar_dec_init(ar_dec *d, const uint8_t *p)
{
    uint32_t s;
    for (s = 0; s < 3; s++) d->x[s] = ar_get16(p + 4 * s) | (ar_get16(p + 4 * s + 2) << 16);
    d->p = p + 12;
}

static inline void ar_renorm(uint32_t *x, const uint8_t **p)
{
    const uint32_t need = *x < AR_L, w = ar_get16(*p);
    *x = need ? (*x << 16) | w : *x;
    *p += 2 * need;
}

AR_INLINE static inline uint32_t ar_get_token(uint32_t *x, const uint8_t **p, ar_cdf *t)
{
    const uint32_t slot = *x & (AR_M - 1);
    uint32_t s = 0, lo, hi;
#if defined(AR_SSE2)
    {
        const __m128i idx0 = _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7), idx1 = _mm_setr_epi16(8, 9, 10, 11, 12, 13, 14, 15);
        const __m128i sv = _mm_set1_epi16((short)slot);
        const __m128i q0 = _mm_add_epi16(_mm_loadu_si128((const __m128i *)(const void *)t->c), idx0);
        const __m128i q1 = _mm_add_epi16(_mm_loadu_si128((const __m128i *)(const void *)(t->c + 8)), idx1);
        const unsigned gtm = (unsigned)_mm_movemask_epi8(_mm_packs_epi16(_mm_cmpgt_epi16(q0, sv), _mm_cmpgt_epi16(q1, sv)));
        s = gtm ? (uint32_t)__builtin_ctz(gtm) - 1u : 15u;
    }
#else
    {
        uint32_t i;
        for (i = 1; i < AR_NSYM; i++) s += (uint32_t)(t->c[i] + i <= slot);
    }
#endif
    lo = t->c[s] + s;
    hi = t->c[s + 1] + s + 1;
    *x = (hi - lo) * (*x >> AR_PBITS) + slot - lo;
    ar_renorm(x, p);
    ar_update(t, s);
    return s;
}

/* nb raw bits as a uniform symbol of a coder of pbits-bit frequencies (nb < pbits) */
static inline uint32_t ar_get_bits_of(uint32_t *x, const uint8_t **p, uint32_t nb, uint32_t pbits)
{
    const uint32_t slot = *x & ((1u << pbits) - 1u), sh = pbits - nb, v = slot >> sh;
    *x = (*x >> pbits << sh) + (slot & ((1u << sh) - 1u));
    ar_renorm(x, p);
    return v;
}

static inline uint32_t ar_get_bits(uint32_t *x, const uint8_t **p, uint32_t nb) { return ar_get_bits_of(x, p, nb, AR_PBITS); }

static int ar_get_flag(uint32_t *x, const uint8_t **p, ar_flag *f)
{
    const uint32_t slot = *x & (AR_M - 1), bit = slot >= f->p;
    const uint32_t lo = bit ? f->p : 0, fr = bit ? AR_M - f->p : f->p;
    *x = fr * (*x >> AR_PBITS) + slot - lo;
    ar_renorm(x, p);
    ar_flag_update(f, (int)bit);
    return (int)bit;
}

/* An escape's value after its sign and length token L: the length's extension,
 * then the suffix in chunks below pbits bits (both coders' escapes). */
static int32_t ar_escape_rest(uint32_t *x, const uint8_t **p, uint32_t neg, uint32_t L, uint32_t pbits)
{
    uint32_t val = 1;
    if (L == 15) L += ar_get_bits_of(x, p, 4, pbits);
    while (L > 0) {
        const uint32_t nb = L > pbits - 3 ? pbits - 3 : L;
        L -= nb;
        val = (val << nb) | ar_get_bits_of(x, p, nb, pbits);
    }
    val = val - 1 + AR_ESC_MAG;
    return neg ? -(int32_t)val : (int32_t)val;
}

static int32_t ar_get_escape(uint32_t *x, const uint8_t **p, ar_cdf *esc)
{
    const uint32_t neg = ar_get_bits(x, p, 1), L = ar_get_token(x, p, esc);
    return ar_escape_rest(x, p, neg, L, AR_PBITS);
}

/* token s (not the escape) to its value */
static inline int32_t ar_value_of(uint32_t s) { const int32_t m = (int32_t)((s + 1) >> 1); return s & 1 ? m : -m; }

#define AR_ONE(X, T, E, CA, CB, PS, OUT)                                                     \
    do {                                                                                \
        const uint32_t s_ = ar_get_token(&(X), &p, &(T)[AR_CTX(CA, CB, PS)]);         \
        int32_t v_;                                                                     \
        v_ = s_ != AR_ESC ? ar_value_of(s_) : ar_get_escape(&(X), &p, (E));              \
        (OUT) = v_;                                                                     \
        (CB) = (CA);                                                                    \
        (CA) = ar_ctx_mag(s_);                                                          \
        (PS) = v_ == 0 ? 0u : v_ > 0 ? 1u : 2u;                                         \
    } while (0)

static void ar_decode_frame(ar_dec *d, ar_model *m, uint32_t band, int32_t *const v[3], uint32_t n)
{
    const uint8_t *p = d->p;
    uint32_t x0 = d->x[0], x1 = d->x[1], x2 = d->x[2];
    uint32_t act[3], na = 0, a, i;
    if (ar_get_flag(&x0, &p, &m->flag[band][0])) act[na++] = 0; else memset(v[0], 0, n * sizeof(int32_t));
    if (ar_get_flag(&x1, &p, &m->flag[band][1])) act[na++] = 1; else memset(v[1], 0, n * sizeof(int32_t));
    if (ar_get_flag(&x2, &p, &m->flag[band][2])) act[na++] = 2; else memset(v[2], 0, n * sizeof(int32_t));
    if (na == 3) {
        ar_cdf *t0 = m->tok[band][0], *t1 = m->tok[band][1], *t2 = m->tok[band][2];
        int32_t *v0 = v[0], *v1 = v[1], *v2 = v[2];
        uint32_t a0 = 0, b0 = 0, a1 = 0, b1 = 0, a2 = 0, b2 = 0, p0 = 0, p1 = 0, p2 = 0;
        for (i = 0; i < n; i++) {
            AR_ONE(x0, t0, &m->esc[band][0], a0, b0, p0, v0[i]);
            AR_ONE(x1, t1, &m->esc[band][1], a1, b1, p1, v1[i]);
            AR_ONE(x2, t2, &m->esc[band][2], a2, b2, p2, v2[i]);
        }
    } else if (na) {
        uint32_t ca[3] = { 0, 0, 0 }, cb[3] = { 0, 0, 0 }, ps[3] = { 0, 0, 0 };
        uint32_t xs[3];
        xs[0] = x0; xs[1] = x1; xs[2] = x2;
        for (i = 0; i < n; i++)
            for (a = 0; a < na; a++) {
                const uint32_t ax = act[a];
                AR_ONE(xs[ax], m->tok[band][ax], &m->esc[band][ax], ca[ax], cb[ax], ps[ax], v[ax][i]);
            }
        x0 = xs[0]; x1 = xs[1]; x2 = xs[2];
    }
    d->x[0] = x0; d->x[1] = x1; d->x[2] = x2;
    d->p = p;
}

#endif
