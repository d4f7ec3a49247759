/* srans.h: a prototype coefficient coder for coef_probe (not the format's): static
 * multi-symbol rANS, tables per GOP, with the tokens, contexts and lock-step axes of
 * arans.h (which it includes). The encoder counts each (band, axis, context)'s tokens
 * over the GOP and sends normalised 11-bit frequencies (their cost estimated, not
 * coded); the decoder builds a slot -> (token, frequency, offset) table of 2048
 * entries per used context and decodes a token with one lookup. Escapes: the length
 * L with a static table per band and axis, the suffix as uniform symbols. */
#ifndef ML_BENCH_SRANS_H
#define ML_BENCH_SRANS_H

#include "arans.h"

#define SR_PBITS 11
#define SR_M (1u << SR_PBITS)
#define SR_NCTX (AR_CLASSES + 1)   /* the token contexts, then the escape length's */

typedef struct sr_tables {
    uint16_t freq[AR_BANDS][3][SR_NCTX][AR_NSYM];   /* 0: unused symbol; all 0: unused context */
    double table_bits;
} sr_tables;

/* counts -> frequencies summing to SR_M, every used symbol at least 1 */
static void sr_normalise(const uint32_t *count, uint16_t *freq)
{
    uint32_t total = 0, s, sum = 0, best = 0;
    for (s = 0; s < AR_NSYM; s++) total += count[s];
    for (s = 0; s < AR_NSYM; s++) freq[s] = 0;
    if (!total) return;
    for (s = 0; s < AR_NSYM; s++) {
        uint32_t f = count[s] ? (uint32_t)(((uint64_t)count[s] * SR_M) / total) : 0;
        if (count[s] && f == 0) f = 1;
        freq[s] = (uint16_t)f;
        sum += f;
        if (count[s] > count[best]) best = s;
    }
    while (sum > SR_M) {   /* take from the largest that can spare */
        uint32_t big = 0;
        for (s = 0; s < AR_NSYM; s++) if (freq[s] > freq[big]) big = s;
        freq[big]--;
        sum--;
    }
    freq[best] = (uint16_t)(freq[best] + (SR_M - sum));
}

static void sr_push_sym(ar_ops *o, uint32_t st, const uint16_t *freq, uint32_t s)
{
    uint32_t start = 0, i;
    for (i = 0; i < s; i++) start += freq[i];
    ar_push(o, st, start, freq[s]);
}

static void sr_push_bits(ar_ops *o, uint32_t st, uint32_t bits, uint32_t nb)
{
    ar_push(o, st, bits << (SR_PBITS - nb), 1u << (SR_PBITS - nb));
}

/* Which context each value of a frame's arrays uses: walks as the decoder does. */
#define SR_WALK(...)                                                                    \
    for (k = 0; k + 2 < g->count; k += 3) {                                              \
        const uint32_t band = g->band[k];                                                \
        uint32_t act[3], na = 0, a, i, ca[3] = { 0, 0, 0 }, cb[3] = { 0, 0, 0 }, ps[3] = { 0, 0, 0 }; \
        for (a = 0; a < 3; a++) {                                                        \
            const int32_t *v = g->val + (size_t)(k + a) * V;                             \
            for (i = 0; i < V && !v[i]; i++) continue;                                   \
            if (i < V) act[na++] = a;                                                    \
            FLAG_HOOK                                                                    \
        }                                                                                \
        for (i = 0; i < V; i++)                                                          \
            for (a = 0; a < na; a++) {                                                   \
                const uint32_t ax = act[a];                                              \
                const int32_t x = g->val[(size_t)(k + ax) * V + i];                      \
                const uint32_t s = ar_token_of(x), cx = AR_CTX(ca[ax], cb[ax], ps[ax]);  \
                __VA_ARGS__                                                               \
                cb[ax] = ca[ax];                                                         \
                ca[ax] = ar_ctx_mag(s);                                                  \
                ps[ax] = x == 0 ? 0u : x > 0 ? 1u : 2u;                                  \
            }                                                                            \
    }

static uint32_t sr_esc_len(int32_t x, uint32_t *val)
{
    const uint32_t m = x < 0 ? (uint32_t)0 - (uint32_t)x : (uint32_t)x;
    uint32_t L = 0;
    *val = m - AR_ESC_MAG + 1;
    while ((*val >> (L + 1)) != 0) L++;
    return L;
}

/* Encodes GOP g; fills the tables; returns the rANS bytes (8 of padding after). The
 * "all zero" flags of the arrays are counted as one bit each (in the estimate). */
static uint8_t *sr_encode_gop(const gop_arrays *g, uint32_t V, sr_tables *t, size_t *size)
{
    static uint32_t count[AR_BANDS][3][SR_NCTX][AR_NSYM];
    ar_ops o = { NULL, 0, 0 };
    uint32_t k, b, a2, c2, s2;
    uint8_t *out;
    memset(count, 0, sizeof count);
    t->table_bits = 0;
#define FLAG_HOOK t->table_bits += 1;
    SR_WALK({
        count[band][ax][cx][s]++;
        if (s == AR_ESC) { uint32_t val, L = sr_esc_len(x, &val); count[band][ax][AR_CLASSES][L < 15 ? L : 15]++; }
    })
#undef FLAG_HOOK
    for (b = 0; b < AR_BANDS; b++)
        for (a2 = 0; a2 < 3; a2++)
            for (c2 = 0; c2 < SR_NCTX; c2++) {
                uint16_t *f = t->freq[b][a2][c2];
                int used = 0;
                sr_normalise(count[b][a2][c2], f);
                for (s2 = 0; s2 < AR_NSYM; s2++) if (f[s2]) { used = 1; t->table_bits += 7; }
                t->table_bits += used ? 5 : 1;
            }
#define FLAG_HOOK
    SR_WALK({
        sr_push_sym(&o, ax, t->freq[band][ax][cx], s);
        if (s == AR_ESC) {
            uint32_t val, L = sr_esc_len(x, &val), kk;
            sr_push_bits(&o, ax, x < 0, 1);
            sr_push_sym(&o, ax, t->freq[band][ax][AR_CLASSES], L < 15 ? L : 15);
            if (L >= 15) sr_push_bits(&o, ax, L - 15, 4);
            for (kk = L; kk > 0;) {
                const uint32_t nb = kk > SR_PBITS - 3 ? SR_PBITS - 3 : kk;
                kk -= nb;
                sr_push_bits(&o, ax, (val >> kk) & ((1u << nb) - 1u), nb);
            }
        }
    })
#undef FLAG_HOOK
    out = ar_finish_bits(&o, size, SR_PBITS);
    free(o.op);
    return out;
}

/* ------------------------------------------------------------------ decoder */

typedef struct sr_dec_tables {
    uint32_t *lut[AR_BANDS][3][SR_NCTX];   /* SR_M entries: token | freq << 4 | offset << 16 */
    uint32_t *pool;
} sr_dec_tables;

static void sr_build(sr_dec_tables *d, const sr_tables *t, uint32_t *pool)
{
    uint32_t b, a, c, s, used = 0;
    for (b = 0; b < AR_BANDS; b++)
        for (a = 0; a < 3; a++)
            for (c = 0; c < SR_NCTX; c++) {
                const uint16_t *f = t->freq[b][a][c];
                uint32_t start = 0, *L;
                for (s = 0; s < AR_NSYM && !f[s]; s++) continue;
                if (s == AR_NSYM) { d->lut[b][a][c] = NULL; continue; }
                L = d->lut[b][a][c] = pool + (size_t)used++ * SR_M;
                for (s = 0; s < AR_NSYM; s++) {
                    uint32_t j;
                    for (j = 0; j < f[s]; j++) L[start + j] = s | ((uint32_t)f[s] << 4) | (j << 16);
                    start += f[s];
                }
            }
}

AR_INLINE static inline uint32_t sr_get(uint32_t *x, const uint8_t **p, const uint32_t *lut)
{
    const uint32_t e = lut[*x & (SR_M - 1)];
    *x = ((e >> 4) & 0xFFFu) * (*x >> SR_PBITS) + (e >> 16);
    ar_renorm(x, p);
    return e & 15u;
}

static int32_t sr_get_escape(uint32_t *x, const uint8_t **p, const uint32_t *lut)
{
    const uint32_t neg = ar_get_bits_of(x, p, 1, SR_PBITS), L = sr_get(x, p, lut);
    return ar_escape_rest(x, p, neg, L, SR_PBITS);
}

#define SR_ONE(X, T, E, CA, CB, PS, OUT)                                      \
    do {                                                                      \
        const uint32_t s_ = sr_get(&(X), &p, (T)[AR_CTX(CA, CB, PS)]);         \
        int32_t v_;                                                           \
        if (s_ != AR_ESC) {                                                   \
            /* +m for odd tokens, -m for even, without a branch */           \
            const int32_t m_ = (int32_t)((s_ + 1) >> 1);                      \
            v_ = m_ - 2 * m_ * (int32_t)((s_ & 1u) ^ 1u);                     \
        } else {                                                              \
            uint32_t xx_ = (X);                                               \
            const uint8_t *pp_ = p;                                           \
            v_ = sr_get_escape(&xx_, &pp_, (E));                              \
            (X) = xx_;                                                        \
            p = pp_;                                                          \
        }                                                                     \
        (OUT) = v_;                                                           \
        (CB) = (CA);                                                          \
        (CA) = ar_ctx_mag(s_);                                                \
        (PS) = (uint32_t)(v_ > 0) + 2u * (uint32_t)(v_ < 0);                  \
    } while (0)

/* Decodes GOP g's arrays (the active axes known from the values, as the flags would
 * say) into dst. */
static void sr_decode_gop(const gop_arrays *g, uint32_t V, const sr_tables *t, const uint8_t *bytes, int32_t *dst,
                          uint32_t *pool)
{
    sr_dec_tables d;
    ar_dec st;
    const uint8_t *p;
    uint32_t k, x0, x1, x2;
    sr_build(&d, t, pool);
    ar_dec_init(&st, bytes);
    p = st.p; x0 = st.x[0]; x1 = st.x[1]; x2 = st.x[2];
    for (k = 0; k + 2 < g->count; k += 3) {
        const uint32_t band = g->band[k];
        int32_t *v0 = dst + (size_t)k * V, *v1 = v0 + V, *v2 = v1 + V;
        const int32_t *o0 = g->val + (size_t)k * V, *o1 = o0 + V, *o2 = o1 + V;
        uint32_t i, n0 = 0, n1 = 0, n2 = 0;
        /* (the flags: taken from the original here, one bit each in the estimate) */
        for (i = 0; i < V && !o0[i]; i++) continue;
        n0 = i < V;
        for (i = 0; i < V && !o1[i]; i++) continue;
        n1 = i < V;
        for (i = 0; i < V && !o2[i]; i++) continue;
        n2 = i < V;
        if (n0 && n1 && n2) {
            uint32_t *const *t0 = d.lut[band][0], *const *t1 = d.lut[band][1], *const *t2 = d.lut[band][2];
            uint32_t a0 = 0, b0 = 0, a1 = 0, b1 = 0, a2 = 0, b2 = 0, p0 = 0, p1 = 0, p2 = 0;
            for (i = 0; i < V; i++) {
                SR_ONE(x0, t0, t0[AR_CLASSES], a0, b0, p0, v0[i]);
                SR_ONE(x1, t1, t1[AR_CLASSES], a1, b1, p1, v1[i]);
                SR_ONE(x2, t2, t2[AR_CLASSES], a2, b2, p2, v2[i]);
            }
        } else {
            uint32_t xs[3], ca[3] = { 0, 0, 0 }, cb[3] = { 0, 0, 0 }, ps[3] = { 0, 0, 0 }, act[3], na = 0, a;
            int32_t *vv[3];
            vv[0] = v0; vv[1] = v1; vv[2] = v2;
            xs[0] = x0; xs[1] = x1; xs[2] = x2;
            if (n0) act[na++] = 0; else memset(v0, 0, V * sizeof(int32_t));
            if (n1) act[na++] = 1; else memset(v1, 0, V * sizeof(int32_t));
            if (n2) act[na++] = 2; else memset(v2, 0, V * sizeof(int32_t));
            for (i = 0; i < V; i++)
                for (a = 0; a < na; a++) {
                    const uint32_t ax = act[a];
                    uint32_t *const *tt = d.lut[band][ax];
                    SR_ONE(xs[ax], tt, tt[AR_CLASSES], ca[ax], cb[ax], ps[ax], vv[ax][i]);
                }
            x0 = xs[0]; x1 = xs[1]; x2 = xs[2];
        }
    }
}

#endif
