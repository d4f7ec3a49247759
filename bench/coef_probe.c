/* coef_probe: what another coefficient coder would buy, measured on a real stream
 * (prototypes for a format change; the format is not changed).
 *
 *   coef_probe IN.mlf [--repeat R] [--only NAME]
 *
 * Takes every coefficient array of every GOP of IN.mlf (the prediction residuals the
 * range coder codes), re-codes each GOP's arrays with
 *   base    the format's coder (ml_coef_encode; must give the stream's own bytes back),
 *   block B (B = 8, 16, 32) one adaptive "block has a nonzero value" flag before each
 *           block of B values (context: the previous block's flag), then the values of
 *           nonzero blocks as in the format,
 *   3 streams  the format's coder with each axis in a range-coded stream of its own,
 *           decoded in lock step (see encode_axis3),
 *   runs    run mode: where the format's context is class 0 (the last two values
 *           zero), the number of zeros before the next nonzero value (or the array's
 *           end) as adaptive Exp-Golomb (prefix bits adaptive by position, suffix
 *           bypass); the value after a run is then known to be nonzero,
 *   rans    a static multi-symbol coder: per GOP, one table per band, axis and context
 *           of 16 symbols (|v| 0..14, 15 = escape), rANS with 12-bit frequencies and
 *           two interleaved states; sign and escape (Exp-Golomb of |v| - 15) as raw
 *           bits in a separate bit stream. Contexts: "rans-noctx" none; "rans-class"
 *           the format's class of |v[i-1]| + |v[i-2]| (a chain from value to value);
 *           "rans-time" the class of the same vertex's value in the band's previous
 *           coefficient frame of the GOP (known before the array is decoded, so the
 *           values do not wait for each other). The tables' cost is estimated as 8
 *           bits per used context and 8 bits per nonzero frequency, and added;
 *   arans   adaptive multi-symbol rANS, one token per value (0, +-1 .. +-7, escape)
 *           with contexts of class and previous sign, the three axes of a frame in
 *           lock step, one rANS state each (arans.h);
 *   srans   the same tokens, contexts and lock step with static 11-bit tables per
 *           GOP: a lookup per token; the tables' cost estimated (7 bits per used
 *           frequency, 5 per used context, a bit per array flag), their building
 *           timed with the decode and printed apart (srans.h);
 *   machine the format's bytes (base) decoded by a state machine of one adaptive
 *           decision a step without a branch on the decision (coef_machine.h);
 * and decodes each variant R times (default 9) in this process (--only NAME: the base and
 * that variant), the medians compared
 * with ml_coef_decode on the base bytes. Prints the bytes of the coefficient data
 * and of the stream, bpvf, adaptive decisions per value, and decode throughput in
 * values per second. Every variant's decode is checked against the arrays. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "meshlift.h"
#include "bytes.h"
#include "coef_coder.h"
#include "gop_codec.h"
#include "header.h"
#include "memory.h"
#include "range_coder.h"
#include "arans.h"

#define RANS_BITS 12
#define RANS_M (1u << RANS_BITS)
#define RANS_L (1u << 23)
#define RANS_SYMS 16
#define RANS_CTX 7

typedef struct gop_arrays {
    uint32_t count;        /* arrays */
    uint32_t *band;        /* band of each array (its model) */
    int32_t *val;          /* count * V values */
} gop_arrays;

#include "srans.h"
#include "coef_machine.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

static uint32_t band_at(uint32_t levels, uint32_t i) { return i == 0 ? 0 : levels + 1 - i; }

/* ------------------------------------------------------------------ variants */

typedef struct var_model {
    ml_coef_model coef[ML_MAX_LEVELS + 1][3];
    ml_prob block[ML_MAX_LEVELS + 1][3][2];
    ml_prob run[ML_MAX_LEVELS + 1][3][32];
} var_model;

static void var_model_init(var_model *m)
{
    uint32_t b, a, k;
    for (b = 0; b <= ML_MAX_LEVELS; b++)
        for (a = 0; a < 3; a++) {
            ml_coef_model_init(&m->coef[b][a]);
            m->block[b][a][0] = m->block[b][a][1] = ML_PROB_INIT;
            for (k = 0; k < 32; k++) m->run[b][a][k] = ML_PROB_INIT;
        }
}

static const unsigned char class_of_sum[19] = { 0, 1, 2, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5 };
static const int class_group[ML_COEF_CLASSES] = { 0, 0, 0, 1, 1, 2 };
static uint32_t mag(int32_t v) { return v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v; }

/* The format's binarisation of one value after its zero flag said nonzero. */
static void enc_nonzero(ml_range_encoder *e, ml_coef_model *m, int32_t x, unsigned cls, unsigned sctx)
{
    const uint32_t am = mag(x);
    ml_renc_bit(e, &m->sign[sctx], x < 0);
    ml_renc_bit(e, &m->gt1[cls], am > 1);
    if (am > 1) {
        uint32_t val = am - 1;
        int L = 0, k;
        ml_prob *pp = m->prefix[class_group[cls]];
        while ((val >> (L + 1)) != 0) L++;
        for (k = 0; k < L; k++) ml_renc_bit(e, &pp[k], 1);
        ml_renc_bit(e, &pp[L], 0);
        ml_renc_bypass(e, val & ((1u << L) - 1u), L);
    }
}

static inline int32_t dec_nonzero(ml_range_decoder *r, ml_coef_model *m, unsigned cls, unsigned sctx, uint32_t *am_out)
{
    const int neg = ml_rdec_bit(r, &m->sign[sctx]);
    uint32_t am = 1;
    if (ml_rdec_bit(r, &m->gt1[cls])) {
        ml_prob *pp = m->prefix[class_group[cls]];
        int L = 0;
        while (ml_rdec_bit(r, &pp[L]) && L < 29) L++;
        am = ((1u << L) | ml_rdec_bypass(r, L)) + 1;
    }
    *am_out = am;
    return neg ? -(int32_t)am : (int32_t)am;
}

/* block B: flag per block, then the format's coding of the values of nonzero blocks
 * (contexts carried across blocks as if the skipped values were coded). */
static void enc_block(ml_range_encoder *e, var_model *vm, uint32_t band, uint32_t ax, const int32_t *v, uint32_t n,
                      uint32_t B)
{
    ml_coef_model *m = &vm->coef[band][ax];
    uint32_t i, j, a = 0, b = 0, prevblk = 0;
    unsigned sctx = 0;
    int any = 0;
    for (i = 0; i < n; i++) if (v[i]) { any = 1; break; }
    ml_renc_bit(e, &m->all_zero, any);
    if (!any) return;
    for (i = 0; i < n; i += B) {
        const uint32_t end = i + B < n ? i + B : n;
        int nz = 0;
        for (j = i; j < end; j++) if (v[j]) { nz = 1; break; }
        ml_renc_bit(e, &vm->block[band][ax][prevblk], nz);
        prevblk = (uint32_t)nz;
        if (!nz) { a = b = 0; sctx = 0; continue; }
        for (j = i; j < end; j++) {
            const unsigned cls = class_of_sum[a + b];
            const uint32_t am = mag(v[j]);
            ml_renc_bit(e, &m->zero[cls], v[j] != 0);
            if (v[j]) enc_nonzero(e, m, v[j], cls, sctx);
            b = a;
            a = am > 9 ? 9 : am;
            sctx = v[j] == 0 ? 0u : (v[j] > 0 ? 1u : 2u);
        }
    }
}

static void dec_block(ml_range_decoder *rd, var_model *vm, uint32_t band, uint32_t ax, int32_t *v, uint32_t n,
                      uint32_t B)
{
    ml_range_decoder rr = *rd, *r = &rr;   /* a local copy, as ml_coef_decode keeps */
    ml_coef_model *m = &vm->coef[band][ax];
    uint32_t i, j, a = 0, b = 0, prevblk = 0;
    unsigned sctx = 0;
    if (!ml_rdec_bit(r, &m->all_zero)) { memset(v, 0, n * sizeof(int32_t)); *rd = rr; return; }
    for (i = 0; i < n; i += B) {
        const uint32_t end = i + B < n ? i + B : n;
        const int nz = ml_rdec_bit(r, &vm->block[band][ax][prevblk]);
        prevblk = (uint32_t)nz;
        if (!nz) { memset(v + i, 0, (end - i) * sizeof(int32_t)); a = b = 0; sctx = 0; continue; }
        for (j = i; j < end; j++) {
            const unsigned cls = class_of_sum[a + b];
            uint32_t am = 0;
            int32_t x = 0;
            if (ml_rdec_bit(r, &m->zero[cls])) x = dec_nonzero(r, m, cls, sctx, &am);
            v[j] = x;
            b = a;
            a = am > 9 ? 9 : am;
            sctx = x == 0 ? 0u : (x > 0 ? 1u : 2u);
        }
    }
    *rd = rr;
}

/* runs: in class 0, the length of the zero run as Exp-Golomb (run + 1 = 2^L + rest). */
static void enc_runs(ml_range_encoder *e, var_model *vm, uint32_t band, uint32_t ax, const int32_t *v, uint32_t n)
{
    ml_coef_model *m = &vm->coef[band][ax];
    ml_prob *rp = vm->run[band][ax];
    uint32_t i = 0, a = 0, b = 0;
    unsigned sctx = 0;
    int any = 0;
    for (i = 0; i < n; i++) if (v[i]) { any = 1; break; }
    ml_renc_bit(e, &m->all_zero, any);
    if (!any) return;
    i = 0;
    while (i < n) {
        unsigned cls = class_of_sum[a + b];
        if (cls == 0) {
            uint32_t run = 0, val;
            int L = 0, k;
            while (i + run < n && v[i + run] == 0) run++;
            val = run + 1;
            while ((val >> (L + 1)) != 0) L++;
            for (k = 0; k < L; k++) ml_renc_bit(e, &rp[k < 31 ? k : 31], 1);
            ml_renc_bit(e, &rp[L < 31 ? L : 31], 0);
            ml_renc_bypass(e, val & ((1u << L) - 1u), L);
            i += run;
            if (i == n) break;
            if (run) { sctx = 0; }
            /* v[i] is nonzero: no zero flag */
            enc_nonzero(e, m, v[i], 0, sctx);
            b = 0;
            a = mag(v[i]) > 9 ? 9 : mag(v[i]);
            sctx = v[i] > 0 ? 1u : 2u;
            i++;
            continue;
        }
        {
            const uint32_t am = mag(v[i]);
            ml_renc_bit(e, &m->zero[cls], v[i] != 0);
            if (v[i]) enc_nonzero(e, m, v[i], cls, sctx);
            b = a;
            a = am > 9 ? 9 : am;
            sctx = v[i] == 0 ? 0u : (v[i] > 0 ? 1u : 2u);
            i++;
        }
    }
}

static void dec_runs(ml_range_decoder *rd, var_model *vm, uint32_t band, uint32_t ax, int32_t *v, uint32_t n)
{
    ml_range_decoder rr = *rd, *r = &rr;
    ml_coef_model *m = &vm->coef[band][ax];
    ml_prob *rp = vm->run[band][ax];
    uint32_t i = 0, a = 0, b = 0;
    unsigned sctx = 0;
    if (!ml_rdec_bit(r, &m->all_zero)) { memset(v, 0, n * sizeof(int32_t)); *rd = rr; return; }
    while (i < n) {
        unsigned cls = class_of_sum[a + b];
        uint32_t am = 0;
        int32_t x = 0;
        if (cls == 0) {
            uint32_t run;
            int L = 0;
            while (L < 31 && ml_rdec_bit(r, &rp[L])) L++;
            run = ((1u << L) | ml_rdec_bypass(r, L)) - 1;
            if (run > n - i) run = n - i;
            memset(v + i, 0, run * sizeof(int32_t));
            i += run;
            if (i == n) break;
            if (run) sctx = 0;
            x = dec_nonzero(r, m, 0, sctx, &am);
            v[i++] = x;
            b = 0;
            a = am > 9 ? 9 : am;
            sctx = x > 0 ? 1u : 2u;
            continue;
        }
        if (ml_rdec_bit(r, &m->zero[cls])) x = dec_nonzero(r, m, cls, sctx, &am);
        v[i++] = x;
        b = a;
        a = am > 9 ? 9 : am;
        sctx = x == 0 ? 0u : (x > 0 ? 1u : 2u);
    }
    *rd = rr;
}

/* ------------------------------------------------------------------ rANS */

typedef struct rans_table {
    uint32_t freq[RANS_SYMS], start[RANS_SYMS];
    uint8_t lut[RANS_M];
    int used;
} rans_table;

typedef struct rans_gop {
    rans_table t[ML_MAX_LEVELS + 1][3][RANS_CTX];
    uint8_t *bytes;      /* rANS words, decoded forward */
    size_t nbytes;
    uint8_t *raw;        /* raw bits */
    size_t nraw;
    double table_bits;
} rans_gop;

enum { CTX_NONE, CTX_CLASS, CTX_TIME };

static unsigned mag_class(uint32_t m)
{
    return m == 0 ? 0u : m == 1 ? 1u : m == 2 ? 2u : m < 5 ? 3u : m < 9 ? 4u : 5u;
}

/* The context of every value of array k of GOP g (mode CTX_TIME): from the array of
 * the same band and axis one coefficient frame earlier, else 6. */
static const int32_t *time_ref(const gop_arrays *g, uint32_t k, uint32_t V)
{
    if (k >= 3 && g->band[k - 3] == g->band[k]) return g->val + (size_t)(k - 3) * V;
    return NULL;
}

static void rans_build(rans_table *t, const uint32_t *count)
{
    uint32_t total = 0, s, sum = 0, best = 0;
    for (s = 0; s < RANS_SYMS; s++) total += count[s];
    t->used = total > 0;
    if (!total) return;
    for (s = 0; s < RANS_SYMS; s++) {
        t->freq[s] = count[s] ? (uint32_t)(((uint64_t)count[s] * RANS_M + total / 2) / total) : 0;
        if (count[s] && t->freq[s] == 0) t->freq[s] = 1;
        sum += t->freq[s];
        if (t->freq[s] > t->freq[best]) best = s;
    }
    /* make the sum exactly RANS_M, taking from or giving to the largest */
    if (sum > RANS_M) {
        while (sum > RANS_M) {
            uint32_t big = 0;
            for (s = 0; s < RANS_SYMS; s++) if (t->freq[s] > t->freq[big]) big = s;
            t->freq[big]--;
            sum--;
        }
    } else {
        t->freq[best] += RANS_M - sum;
    }
    for (s = 0, sum = 0; s < RANS_SYMS; s++) {
        uint32_t i;
        t->start[s] = sum;
        for (i = 0; i < t->freq[s]; i++) t->lut[sum + i] = (uint8_t)s;
        sum += t->freq[s];
    }
}

typedef struct bitw { uint8_t *p; size_t n, cap; uint64_t acc; int fill; } bitw;
static void bw_put(bitw *w, uint32_t v, int nb)
{
    int i;
    for (i = nb - 1; i >= 0; i--) {
        w->acc = (w->acc << 1) | ((v >> i) & 1u);
        if (++w->fill == 8) {
            if (w->n == w->cap) w->p = (uint8_t *)realloc(w->p, w->cap = w->cap ? 2 * w->cap : 4096);
            w->p[w->n++] = (uint8_t)w->acc;
            w->fill = 0;
            w->acc = 0;
        }
    }
}

static unsigned value_ctx(int mode, const int32_t *ref, uint32_t i, uint32_t a, uint32_t b)
{
    if (mode == CTX_NONE) return 0;
    if (mode == CTX_CLASS) return class_of_sum[a + b];
    return ref ? mag_class(mag(ref[i])) : 6u;
}

static void rans_encode_gop(int mode, const gop_arrays *g, uint32_t V, rans_gop *out)
{
    static uint32_t count[ML_MAX_LEVELS + 1][3][RANS_CTX][RANS_SYMS];
    uint32_t k, i, bnd, ax, c;
    size_t total = 0, cap;
    uint8_t *buf, *ptr;
    uint32_t x[2] = { RANS_L, RANS_L };
    size_t idx;
    bitw w = { NULL, 0, 0, 0, 0 };
    memset(count, 0, sizeof(count));
    /* pass 1: counts */
    for (k = 0; k < g->count; k++) {
        const int32_t *v = g->val + (size_t)k * V, *ref = time_ref(g, k, V);
        uint32_t a = 0, b = 0;
        for (i = 0; i < V; i++) {
            const uint32_t m = mag(v[i]);
            count[g->band[k]][k % 3][value_ctx(mode, ref, i, a, b)][m < 15 ? m : 15]++;
            b = a;
            a = m > 9 ? 9 : m;
        }
    }
    out->table_bits = 0;
    for (bnd = 0; bnd <= ML_MAX_LEVELS; bnd++)
        for (ax = 0; ax < 3; ax++)
            for (c = 0; c < RANS_CTX; c++) {
                rans_table *t = &out->t[bnd][ax][c];
                uint32_t sym;
                rans_build(t, count[bnd][ax][c]);
                if (!t->used) continue;
                out->table_bits += 8;
                for (sym = 0; sym < RANS_SYMS; sym++) if (t->freq[sym]) out->table_bits += 8;
            }
    /* raw bits, forward */
    for (k = 0; k < g->count; k++) {
        const int32_t *v = g->val + (size_t)k * V;
        for (i = 0; i < V; i++) {
            const uint32_t m = mag(v[i]);
            if (m >= 15) {
                uint32_t val = m - 15 + 1;
                int L = 0;
                while ((val >> (L + 1)) != 0) L++;
                bw_put(&w, (1u << L) - 1u, L);   /* L ones */
                bw_put(&w, 0, 1);
                bw_put(&w, val & ((1u << L) - 1u), L);
            }
            if (m) bw_put(&w, v[i] < 0, 1);
        }
    }
    bw_put(&w, 0, 7);   /* flush */
    out->raw = w.p;
    out->nraw = w.n;
    /* rANS, backwards over every value of the GOP, alternating two states */
    for (k = 0; k < g->count; k++) total += V;
    cap = total * 2 + 64;
    buf = (uint8_t *)malloc(cap);
    ptr = buf + cap;
    idx = total;
    for (k = g->count; k-- > 0;) {
        const int32_t *v = g->val + (size_t)k * V, *ref = time_ref(g, k, V);
        /* the contexts need the values before: recompute a, b going forward first */
        static unsigned ctxs[1 << 22];
        uint32_t a = 0, b = 0;
        for (i = 0; i < V; i++) {
            const uint32_t m = mag(v[i]);
            ctxs[i] = value_ctx(mode, ref, i, a, b);
            b = a;
            a = m > 9 ? 9 : m;
        }
        for (i = V; i-- > 0;) {
            const uint32_t m = mag(v[i]), sym = m < 15 ? m : 15;
            const rans_table *t = &out->t[g->band[k]][k % 3][ctxs[i]];
            uint32_t *st = &x[--idx & 1];
            const uint32_t f = t->freq[sym];
            const uint32_t xmax = ((RANS_L >> RANS_BITS) << 8) * f;
            while (*st >= xmax) { *--ptr = (uint8_t)*st; *st >>= 8; }
            *st = ((*st / f) << RANS_BITS) + (*st % f) + t->start[sym];
        }
    }
    for (i = 0; i < 2; i++) {
        uint32_t s2 = x[1 - i];
        ptr -= 4;
        ptr[0] = (uint8_t)s2; ptr[1] = (uint8_t)(s2 >> 8); ptr[2] = (uint8_t)(s2 >> 16); ptr[3] = (uint8_t)(s2 >> 24);
    }
    out->nbytes = (size_t)(buf + cap - ptr);
    out->bytes = (uint8_t *)malloc(out->nbytes + 8);
    memcpy(out->bytes, ptr, out->nbytes);
    memset(out->bytes + out->nbytes, 0, 8);
    free(buf);
}

static void rans_decode_gop(int mode, const gop_arrays *g, uint32_t V, const rans_gop *in, int32_t *dst)
{
    const uint8_t *p = in->bytes, *raw = in->raw, *raw_end = in->raw + in->nraw;
    uint32_t x0, x1, k, i;
    uint64_t acc = 0;
    int fill = 0;
    x0 = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
    x1 = (uint32_t)p[4] | ((uint32_t)p[5] << 8) | ((uint32_t)p[6] << 16) | ((uint32_t)p[7] << 24);
    p += 8;
#define REFILL() do { while (fill <= 56) { acc |= (uint64_t)(raw < raw_end ? *raw++ : 0) << (56 - fill); fill += 8; } } while (0)
    for (k = 0; k < g->count; k++) {
        int32_t *v = dst + (size_t)k * V;
        const int32_t *ref = mode == CTX_TIME ? (k >= 3 && g->band[k - 3] == g->band[k] ? dst + (size_t)(k - 3) * V : NULL) : NULL;
        const rans_table *tb = in->t[g->band[k]][k % 3];
        uint32_t a = 0, b = 0;
        for (i = 0; i < V; i++) {
            const unsigned c = mode == CTX_NONE ? 0u : mode == CTX_CLASS ? class_of_sum[a + b] : (ref ? mag_class(mag(ref[i])) : 6u);
            const rans_table *t = &tb[c];
            uint32_t *st = (i + (k * V)) & 1 ? &x1 : &x0;
            const uint32_t slot = *st & (RANS_M - 1);
            const uint32_t sym = t->lut[slot];
            uint32_t m = sym;
            *st = t->freq[sym] * (*st >> RANS_BITS) + slot - t->start[sym];
            while (*st < RANS_L) *st = (*st << 8) | *p++;
            if (sym) {
                REFILL();
                if (sym == 15) {
                    int L = 0;
                    while ((acc >> 63) & 1) { acc <<= 1; fill--; L++; if (fill < 8) REFILL(); }
                    acc <<= 1; fill--;
                    REFILL();
                    m = 15 - 1 + ((1u << L) | (L ? (uint32_t)(acc >> (64 - L)) : 0u));
                    if (L) { acc <<= L; fill -= L; }
                    REFILL();
                }
                v[i] = (acc >> 63) ? -(int32_t)m : (int32_t)m;
                acc <<= 1; fill--;
            } else {
                v[i] = 0;
            }
            b = a;
            a = m > 9 ? 9 : m;
        }
    }
#undef REFILL
}

/* ------------------------------------------------------------------ driver */

enum { BASE, BLOCK8, BLOCK16, BLOCK32, RUNS, AXIS3, RANS_NOCTX, RANS_CLASS, RANS_TIME, ARANS, SRANS, MACHINE, NVAR };
static const char *var_name[NVAR] = { "base (format)", "block 8", "block 16", "block 32", "runs", "3 streams", "rans-noctx", "rans-class", "rans-time", "arans", "srans", "machine" };

/* 3 streams: the format's coder, each axis in a range-coded stream of its own (the
 * models are per axis already, so only the two extra flushes and the offsets cost);
 * the decoder runs the three in lock step, value i of x, y and z in one iteration,
 * so the three serial chains overlap. Layout: u32 size of the x stream, u32 size of
 * the y stream, then the three streams. */
static void encode_axis3(const gop_arrays *g, uint32_t V, ml_buffer *out, var_model *vm)
{
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_buffer part[3];
    ml_range_encoder e[3];
    uint32_t k, a;
    uint8_t hdr[8];
    for (a = 0; a < 3; a++) { ml_buffer_init(&part[a], &al); ml_renc_init(&e[a], &part[a]); }
    for (k = 0; k < g->count; k++)
        ml_coef_encode(&e[k % 3], &vm->coef[g->band[k]][k % 3], g->val + (size_t)k * V, 1, V);
    for (a = 0; a < 3; a++) ml_renc_flush(&e[a]);
    ml_put_u32(hdr, (uint32_t)part[0].size);
    ml_put_u32(hdr + 4, (uint32_t)part[1].size);
    ml_buffer_append(out, hdr, 8);
    for (a = 0; a < 3; a++) { ml_buffer_append(out, part[a].data, part[a].size); ml_buffer_free(&part[a]); }
}

static inline int32_t axis_value(ml_range_decoder *r, ml_coef_model *m, uint32_t *a, uint32_t *b, unsigned *sctx)
{
    const unsigned cls = class_of_sum[*a + *b];
    uint32_t am;
    int neg;
    *b = *a;
    if (!ml_rdec_bit(r, &m->zero[cls])) { *a = 0; *sctx = 0; return 0; }
    neg = ml_rdec_bit(r, &m->sign[*sctx]);
    am = 1;
    if (ml_rdec_bit(r, &m->gt1[cls])) {
        ml_prob *pp = m->prefix[class_group[cls]];
        int L = 0;
        while (L < 29 && ml_rdec_bit(r, &pp[L])) L++;
        am = ((1u << L) | ml_rdec_bypass(r, L)) + 1;
    }
    *a = am > 9 ? 9 : am;
    *sctx = neg ? 2u : 1u;
    return neg ? -(int32_t)am : (int32_t)am;
}

static void decode_axis3(const gop_arrays *g, uint32_t V, const ml_buffer *in, int32_t *dst, var_model *vm)
{
    const uint32_t s0 = ml_get_u32(in->data), s1 = ml_get_u32(in->data + 4);
    ml_range_decoder r0, r1, r2;
    uint32_t k, i;
    ml_rdec_init(&r0, in->data + 8, s0);
    ml_rdec_init(&r1, in->data + 8 + s0, s1);
    ml_rdec_init(&r2, in->data + 8 + s0 + s1, in->size - 8 - s0 - s1);
    for (k = 0; k + 2 < g->count; k += 3) {
        const uint32_t band = g->band[k];
        ml_coef_model *m0 = &vm->coef[band][0], *m1 = &vm->coef[band][1], *m2 = &vm->coef[band][2];
        int32_t *v0 = dst + (size_t)k * V, *v1 = v0 + V, *v2 = v1 + V;
        const int n0 = ml_rdec_bit(&r0, &m0->all_zero), n1 = ml_rdec_bit(&r1, &m1->all_zero);
        const int n2 = ml_rdec_bit(&r2, &m2->all_zero);
        uint32_t a0 = 0, b0 = 0, a1 = 0, b1 = 0, a2 = 0, b2 = 0;
        unsigned c0 = 0, c1 = 0, c2 = 0;
        if (!n0) memset(v0, 0, V * sizeof(int32_t));
        if (!n1) memset(v1, 0, V * sizeof(int32_t));
        if (!n2) memset(v2, 0, V * sizeof(int32_t));
        if (n0 && n1 && n2) {
            for (i = 0; i < V; i++) {
                v0[i] = axis_value(&r0, m0, &a0, &b0, &c0);
                v1[i] = axis_value(&r1, m1, &a1, &b1, &c1);
                v2[i] = axis_value(&r2, m2, &a2, &b2, &c2);
            }
        } else {
            for (i = 0; i < V; i++) {
                if (n0) v0[i] = axis_value(&r0, m0, &a0, &b0, &c0);
                if (n1) v1[i] = axis_value(&r1, m1, &a1, &b1, &c1);
                if (n2) v2[i] = axis_value(&r2, m2, &a2, &b2, &c2);
            }
        }
    }
}

/* arans: adaptive multi-symbol rANS, the three axes of a frame in lock step (arans.h) */
static void encode_arans(const gop_arrays *g, uint32_t V, ml_buffer *out)
{
    static ar_model m;
    ar_ops o = { NULL, 0, 0 };
    uint8_t *bytes;
    size_t size;
    uint32_t k;
    ar_model_init(&m);
    for (k = 0; k + 2 < g->count; k += 3) {
        const int32_t *const v[3] = { g->val + (size_t)k * V, g->val + (size_t)(k + 1) * V, g->val + (size_t)(k + 2) * V };
        ar_encode_frame(&o, &m, g->band[k], v, V);
    }
    bytes = ar_finish(&o, &size);
    ml_buffer_append(out, bytes, size + 8);
    out->size -= 8;
    free(bytes);
    free(o.op);
}

static void decode_arans(const gop_arrays *g, uint32_t V, const ml_buffer *in, int32_t *dst)
{
    static ar_model m;
    ar_dec d;
    uint32_t k;
    ar_model_init(&m);
    ar_dec_init(&d, in->data);
    for (k = 0; k + 2 < g->count; k += 3) {
        int32_t *const v[3] = { dst + (size_t)k * V, dst + (size_t)(k + 1) * V, dst + (size_t)(k + 2) * V };
        ar_decode_frame(&d, &m, g->band[k], v, V);
    }
}

static void encode_gop(int var, const gop_arrays *g, uint32_t V, ml_buffer *out)
{
    static var_model vm;
    ml_range_encoder e;
    uint32_t k;
    var_model_init(&vm);
    if (var == ARANS) { encode_arans(g, V, out); return; }
    if (var == AXIS3) { encode_axis3(g, V, out, &vm); return; }
    ml_renc_init(&e, out);
    for (k = 0; k < g->count; k++) {
        const int32_t *v = g->val + (size_t)k * V;
        const uint32_t band = g->band[k], ax = k % 3;
        switch (var) {
        case BASE: case MACHINE: ml_coef_encode(&e, &vm.coef[band][ax], v, 1, V); break;
        case BLOCK8: enc_block(&e, &vm, band, ax, v, V, 8); break;
        case BLOCK16: enc_block(&e, &vm, band, ax, v, V, 16); break;
        case BLOCK32: enc_block(&e, &vm, band, ax, v, V, 32); break;
        default: enc_runs(&e, &vm, band, ax, v, V); break;
        }
    }
    ml_renc_flush(&e);
}

static void decode_gop(int var, const gop_arrays *g, uint32_t V, const ml_buffer *in, int32_t *dst)
{
    static var_model vm;
    ml_range_decoder r;
    uint32_t k;
    var_model_init(&vm);
    if (var == ARANS) { decode_arans(g, V, in, dst); return; }
    if (var == AXIS3) { decode_axis3(g, V, in, dst, &vm); return; }
    ml_rdec_init(&r, in->data, in->size);
    for (k = 0; k < g->count; k++) {
        int32_t *v = dst + (size_t)k * V;
        const uint32_t band = g->band[k], ax = k % 3;
        switch (var) {
        case BASE: ml_coef_decode(&r, &vm.coef[band][ax], v, 1, V); break;
        case MACHINE: coef_decode_machine(&r, &vm.coef[band][ax], v, 1, V); break;
        case BLOCK8: dec_block(&r, &vm, band, ax, v, V, 8); break;
        case BLOCK16: dec_block(&r, &vm, band, ax, v, V, 16); break;
        case BLOCK32: dec_block(&r, &vm, band, ax, v, V, 32); break;
        default: dec_runs(&r, &vm, band, ax, v, V); break;
        }
    }
}

int main(int argc, char **argv)
{
    const char *in = NULL;
    int repeat = 9, i, var;
    const char *only = NULL;   /* --only NAME: the base and that variant */
    FILE *f;
    unsigned char *data;
    size_t size = 0, cap = 1 << 20, pos;
    ml_stream_info info;
    gop_arrays *gops = NULL;
    uint32_t ngop = 0, gcap = 0, V = 0, G = 0, seg_gop = 0, K = 0, k;
    size_t gop_payload_coef = 0, values = 0;
    int32_t *dst;
    ml_allocator al = ml_allocator_resolve(NULL);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else if (argv[i][0] != '-' && !in) in = argv[i];
        else { fprintf(stderr, "usage: zero_runs IN.mlf [--repeat R]\n"); return 2; }
    }
    if (!in || !(f = fopen(in, "rb"))) { fprintf(stderr, "zero_runs: cannot open input\n"); return 1; }
    data = (unsigned char *)malloc(cap);
    for (;;) {
        size_t n;
        if (size == cap) data = (unsigned char *)realloc(data, cap *= 2);
        n = fread(data + size, 1, cap - size, f);
        if (!n) break;
        size += n;
    }
    fclose(f);
    /* walk the chunks */
    memset(&info, 0, sizeof(info));
    for (pos = 8; pos + 12 <= size;) {
        const uint32_t len = ml_get_u32(data + pos);
        const unsigned char *type = data + pos + 4, *p = data + pos + 8;
        if (!memcmp(type, "HEAD", 4)) {
            if (ml_header_parse(p, len, &info) != ML_OK) { fprintf(stderr, "zero_runs: bad header\n"); return 1; }
            V = info.vertex_count; G = 1u << info.levels; K = info.segment_gops;
        } else if (!memcmp(type, "GOPD", 4)) {
            ml_gop_header h;
            ml_gop_layout lay;
            ml_coef_model model[ML_MAX_LEVELS + 1][3];
            ml_range_decoder r;
            uint32_t off, b, a, j, c, seg_len = 0, n = 0;
            gop_arrays *g;
            if (ml_gop_parse_header(p, len, info.levels, &h, &off) != ML_OK) { fprintf(stderr, "zero_runs: bad GOP\n"); return 1; }
            if (h.flags & ML_GOP_LAST_OF_SEGMENT) seg_len = seg_gop * G + h.frame_count;
            ml_gop_layout_of(info.levels, seg_gop, seg_len, &lay);
            seg_gop = (h.flags & ML_GOP_LAST_OF_SEGMENT) || (K && seg_gop + 1 == K) ? 0 : seg_gop + 1;
            if (ngop == gcap) gops = (gop_arrays *)realloc(gops, sizeof(*gops) * (gcap = gcap ? 2 * gcap : 16));
            g = &gops[ngop++];
            for (j = 0; j <= info.levels; j++) n += 3 * (j == 0 ? 1 : lay.high_count[band_at(info.levels, j)]);
            g->count = n;
            g->band = (uint32_t *)malloc(sizeof(uint32_t) * n);
            g->val = (int32_t *)malloc(sizeof(int32_t) * (size_t)n * V);
            for (b = 0; b <= info.levels; b++)
                for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
            ml_rdec_init(&r, p + off, len - off);
            for (j = 0, k = 0; j <= info.levels; j++) {
                b = band_at(info.levels, j);
                for (c = 0; c < (j == 0 ? 1 : lay.high_count[b]); c++)
                    for (a = 0; a < 3; a++, k++) {
                        g->band[k] = b;
                        if (!ml_coef_decode(&r, &model[b][a], g->val + (size_t)k * V, 1, V)) {
                            fprintf(stderr, "zero_runs: bad coefficients\n");
                            return 1;
                        }
                    }
            }
            gop_payload_coef += len - off;
            values += (size_t)n * V;
        }
        pos += 12 + (size_t)len;
    }
    if (!ngop) { fprintf(stderr, "zero_runs: no GOP\n"); return 1; }
    {
        size_t maxn = 0;
        for (k = 0; k < ngop; k++) if (gops[k].count > maxn) maxn = gops[k].count;
        dst = (int32_t *)malloc(sizeof(int32_t) * maxn * V);
    }
    printf("input %s: %u vertices, %u GOPs, %zu values, %zu bytes (%zu of coefficient data), %.4f bpvf\n", in, V,
           ngop, values, size, gop_payload_coef, 8.0 * (double)size / ((double)V * info.frame_count));
    {
        double base_bytes = 0, base_time = 0;
        for (var = 0; var < NVAR; var++) {
            ml_buffer *enc = (ml_buffer *)malloc(sizeof(ml_buffer) * ngop);
            size_t bytes = 0;
            double *t = (double *)malloc(sizeof(double) * (size_t)repeat), med;
            int ok = 1;
            const int rans = var >= RANS_NOCTX && var <= RANS_TIME, mode = var - RANS_NOCTX;
            if (only && var != BASE && strcmp(only, var_name[var])) { free(enc); free(t); continue; }
            rans_gop *rg = rans ? (rans_gop *)calloc(ngop, sizeof(rans_gop)) : NULL;
            double table_bits = 0;
            size_t rawb = 0;
            sr_tables *st = var == SRANS ? (sr_tables *)calloc(ngop, sizeof(sr_tables)) : NULL;
            uint8_t **sb = var == SRANS ? (uint8_t **)calloc(ngop, sizeof(uint8_t *)) : NULL;
            uint32_t *pool = var == SRANS ? (uint32_t *)malloc(sizeof(uint32_t) * SR_M * AR_BANDS * 3 * SR_NCTX) : NULL;
            for (k = 0; k < ngop; k++) {
                ml_buffer_init(&enc[k], &al);
                if (var == SRANS) {
                    size_t sz;
                    sb[k] = sr_encode_gop(&gops[k], V, &st[k], &sz);
                    bytes += sz;
                    table_bits += st[k].table_bits;
                } else if (rans) {
                    rans_encode_gop(mode, &gops[k], V, &rg[k]);
                    bytes += rg[k].nbytes + rg[k].nraw;
                    rawb += rg[k].nraw;
                    table_bits += rg[k].table_bits;
                } else {
                    encode_gop(var, &gops[k], V, &enc[k]);
                    bytes += enc[k].size;
                }
            }
            bytes += (size_t)(table_bits / 8 + 0.5);
            for (i = 0; i < repeat; i++) {
                double t0 = now();
                for (k = 0; k < ngop; k++) {
                    if (var == SRANS) sr_decode_gop(&gops[k], V, &st[k], sb[k], dst, pool);
                    else if (rans) rans_decode_gop(mode, &gops[k], V, &rg[k], dst);
                    else decode_gop(var, &gops[k], V, &enc[k], dst);
                    if (i == 0 && memcmp(dst, gops[k].val, sizeof(int32_t) * gops[k].count * V)) ok = 0;
                }
                t[i] = now() - t0;
            }
            if (rans) {
                for (k = 0; k < ngop; k++) { free(rg[k].bytes); free(rg[k].raw); }
                free(rg);
            }
            qsort(t, (size_t)repeat, sizeof(double), cmp_double);
            med = t[repeat / 2];
            if (var == BASE) { base_bytes = (double)bytes; base_time = med; }
            printf("%-14s %9zu bytes (%+.2f%%; stream %+.2f%%, %.4f bpvf)  decode %7.1f M values/s (%.2fx)%s\n",
                   var_name[var], bytes, 100.0 * ((double)bytes / base_bytes - 1.0),
                   100.0 * ((double)bytes - base_bytes) / (double)size,
                   8.0 * ((double)size + (double)bytes - base_bytes) / ((double)V * info.frame_count),
                   (double)values / med / 1e6, base_time / med, ok ? "" : "  DECODE MISMATCH");
            if (var == BASE && bytes != gop_payload_coef) printf("  (base re-coding differs from the stream's bytes)\n");
            if (var == SRANS) {
                double tb[9];
                int r2;
                for (r2 = 0; r2 < 9; r2++) {
                    sr_dec_tables dt;
                    double t0 = now();
                    for (k = 0; k < ngop; k++) sr_build(&dt, &st[k], pool);
                    tb[r2] = now() - t0;
                }
                qsort(tb, 9, sizeof(double), cmp_double);
                printf("  of which tables and flags %.0f bytes (estimate); building the tables %.2f ms of the decode's %.2f\n",
                       table_bits / 8, 1e3 * tb[4], 1e3 * med);
                for (k = 0; k < ngop; k++) free(sb[k]);
                free(sb); free(st); free(pool);
            }
            if (rans) printf("  of which tables %.0f bytes (estimate), raw sign and escape bits %zu bytes\n", table_bits / 8, rawb);
            for (k = 0; k < ngop; k++) ml_buffer_free(&enc[k]);
            free(enc);
            free(t);
        }
    }
    for (k = 0; k < ngop; k++) { free(gops[k].band); free(gops[k].val); }
    free(gops); free(dst); free(data);
    return 0;
}
