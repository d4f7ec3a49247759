#include "predict_plan.h"

#include <string.h>

/* ML_PLAN_PLAIN (a build flag) keeps to the plain-C loop, as a target without
 * SSE2 would: for testing that path. */
#if defined(__SSE2__) && !defined(ML_PLAN_PLAIN)
#define ML_PLAN_SSE2 1
#include <emmintrin.h>
#endif

/* The per-kind constants. For kind 2n + p (n earlier neighbours, p = 1 when v - 1
 * is one of them, others = n - p listed in the slots): R(n); the mask that takes
 * the register copy of v - 1; and u = 4 - others, the slots that read vertex 0 and
 * are taken back as u times its value. Kind 0 (no earlier neighbour) predicts 0,
 * or with the chain v - 1's value: as one neighbour, v - 1. */
typedef struct plan_kinds { uint32_t R[12]; int32_t pm[12]; uint32_t u[12]; } plan_kinds;

static void kinds_init(plan_kinds *k, int chain)
{
    uint32_t i;
    for (i = 0; i < 12; i++) {
        const uint32_t n = i / 2, p = i % 2;
        k->R[i] = n ? ml_predict_reciprocal[n] : 0;
        k->pm[i] = p ? -1 : 0;
        k->u[i] = 4 - (n - p < 4 ? n - p : 4);
    }
    if (chain) {
        k->R[0] = ml_predict_reciprocal[1];
        k->pm[0] = -1;
    }
}

/* p->y: 4 values per vertex, 16-byte aligned where the allocator gives int32
 * alignment (a vector then never straddles a cache line; the loads and stores do
 * not require it). */
static int alloc_scratch(ml_predict_plan *p, const ml_allocator *a)
{
    p->y_block = ml_alloc_array(a, 4 * (size_t)p->vertex_count + 4, sizeof(int32_t));
    if (!p->y_block) return 0;
    p->y = (int32_t *)p->y_block;
    if (((uintptr_t)p->y_block & 3) == 0) p->y = (int32_t *)(void *)((char *)p->y_block + ((16 - ((uintptr_t)p->y_block & 15)) & 15));
    return 1;
}

int ml_predict_plan_build(ml_predict_plan *p, const ml_adjacency *adj, const ml_allocator *a)
{
    const uint32_t V = adj->vertex_count;
    uint32_t v;
    memset(p, 0, sizeof(*p));
    p->vertex_count = V;
    p->slot = (uint32_t *)ml_alloc_zeroed(a, 4 * (size_t)V + 4, sizeof(uint32_t));
    p->kind = (uint8_t *)ml_alloc_array(a, (size_t)V + 1, 1);
    if (!p->slot || !p->kind || !alloc_scratch(p, a)) {
        ml_predict_plan_free(p, a);
        return 0;
    }
    for (v = 0; v < V; v++) {
        const uint32_t s = adj->start[v], n = adj->start[v + 1] - s;
        const uint32_t prev = n > 0 && adj->earlier[s + n - 1] + 1 == v;
        uint32_t k;
        if (n > 5 || n - prev > 4) {
            p->kind[v] = ML_PLAN_GENERAL;
            continue;
        }
        p->kind[v] = (uint8_t)(2 * n + prev);
        for (k = 0; k < n - prev; k++) p->slot[4 * (size_t)v + k] = adj->earlier[s + k];
    }
    return 1;
}

void ml_predict_plan_free(ml_predict_plan *p, const ml_allocator *a)
{
    ml_free(a, p->slot);
    ml_free(a, p->kind);
    ml_free(a, p->y_block);
    p->slot = NULL;
    p->kind = NULL;
    p->y = NULL;
    p->y_block = NULL;
}

int ml_predict_plan_share(ml_predict_plan *p, const ml_predict_plan *layout, const ml_allocator *a)
{
    memset(p, 0, sizeof(*p));
    p->vertex_count = layout->vertex_count;
    p->slot = layout->slot;
    p->kind = layout->kind;
    return alloc_scratch(p, a);
}

void ml_predict_plan_free_scratch(ml_predict_plan *p, const ml_allocator *a)
{
    ml_free(a, p->y_block);
    p->y = NULL;
    p->y_block = NULL;
}

int ml_predict_plan_applies(const uint32_t lim[3])
{
    return lim[0] < ML_PLAN_LIMIT && lim[1] < ML_PLAN_LIMIT && lim[2] < ML_PLAN_LIMIT;
}

/* |q| > lim, as one unsigned comparison */
static int beyond(int64_t q, uint32_t lim) { return (uint64_t)q + lim > 2 * (uint64_t)lim; }

/* The prediction of a vertex of `kind` on one axis, from the sum of its four slots'
 * values, vertex 0's value w (the u unused slots read it) and v - 1's value:
 * floor((S R + 2^15) / 2^16), S the sum of its earlier neighbours. Exact in 64 bits
 * for values below 2^30 in magnitude. */
static int64_t plan_pred(const plan_kinds *kd, uint32_t kind, int64_t slots, int64_t w, int64_t prev)
{
    const int64_t S = slots - (int64_t)kd->u[kind] * w + (prev & (int64_t)kd->pm[kind]);
    return ml_floor16(S * (int64_t)kd->R[kind] + 32768);
}

/* Vertex v with ML_PLAN_GENERAL: ml_predict over its whole list, on y. */
static int general_vertex(const ml_adjacency *adj, int32_t *y, const int32_t *x, uint32_t v, const uint32_t lim[3])
{
    const uint32_t s = adj->start[v], e = adj->start[v + 1];
    const int64_t R = ml_reciprocal16(e - s);
    uint32_t a, k;
    int bad = 0;
    for (a = 0; a < 3; a++) {
        int64_t sum = 0, q;
        int out;
        for (k = s; k < e; k++) sum += y[4 * (size_t)adj->earlier[k] + a];
        q = (int64_t)x[3 * (size_t)v + a] + ml_floor16(sum * R + 32768);
        out = beyond(q, lim[a]);
        bad |= out;
        y[4 * (size_t)v + a] = out ? 0 : (int32_t)q;   /* a failed frame: any value in range */
    }
    y[4 * (size_t)v + 3] = 0;
    return bad;
}

/* Vertex 0 has no earlier neighbour (the lists hold u < v): q = e. */
static int first_vertex(int32_t *y, const int32_t *x, const uint32_t lim[3])
{
    uint32_t a;
    int bad = 0;
    for (a = 0; a < 3; a++) {
        bad |= beyond(x[a], lim[a]);
        y[a] = x[a];
    }
    y[3] = 0;
    return bad;
}

#if !defined(ML_PLAN_SSE2)
/* The plain loop: per axis, the four slots summed, vertex 0's copies taken back,
 * v - 1 from a register; |values| < 2^28 (the limits), so 64-bit sums are exact
 * and the product's floor is ml_floor16's. */
static int undo_plain(const ml_predict_plan *p, const ml_adjacency *adj, int32_t *x, const plan_kinds *kd,
                      const uint32_t lim[3])
{
    const uint32_t V = p->vertex_count;
    int32_t *y = p->y;
    int64_t q[3], w[3];
    uint32_t v, a;
    if (first_vertex(y, x, lim)) return 1;
    for (a = 0; a < 3; a++) q[a] = w[a] = y[a];
    for (v = 1; v < V; v++) {
        const uint32_t kind = p->kind[v];
        const uint32_t *o = p->slot + 4 * (size_t)v;
        int32_t *yv = y + 4 * (size_t)v;
        if (kind == ML_PLAN_GENERAL) {
            if (general_vertex(adj, y, x, v, lim)) return 1;
            for (a = 0; a < 3; a++) q[a] = yv[a];
            continue;
        }
        for (a = 0; a < 3; a++) {
            const int64_t slots = (int64_t)y[4 * o[0] + a] + y[4 * o[1] + a] + y[4 * o[2] + a] + y[4 * o[3] + a];
            q[a] = (int64_t)x[3 * (size_t)v + a] + plan_pred(kd, kind, slots, w[a], q[a]);
            if (beyond(q[a], lim[a])) return 1;   /* so every stored value is within its limit */
            yv[a] = (int32_t)q[a];
        }
        yv[3] = 0;
    }
    return 0;
}
#else
/* The per-kind constants as vectors: u copies of vertex 0's values w, the mask of
 * v - 1, R(n) in the low half of each 64-bit lane, and 2^15 R (up to 2^31: it wraps
 * in the lane, as the sums it is taken from do). */
typedef struct plan_vec { __m128i uw[5], pm[12], R[12], corr[12]; } plan_vec;

static void vec_init(plan_vec *pv, const plan_kinds *kd, __m128i w)
{
    uint32_t i;
    pv->uw[0] = _mm_setzero_si128();
    for (i = 1; i < 5; i++) pv->uw[i] = _mm_add_epi32(pv->uw[i - 1], w);
    for (i = 0; i < 12; i++) {
        pv->pm[i] = _mm_set1_epi32(kd->pm[i]);
        pv->R[i] = _mm_set_epi32(0, (int32_t)kd->R[i], 0, (int32_t)kd->R[i]);
        pv->corr[i] = _mm_slli_epi32(_mm_set1_epi32((int32_t)kd->R[i]), 15);
    }
}

/* The sum of the values of a vertex's four slots (16-byte loads at base + stride u). */
static __m128i vec_slots(const int32_t *base, size_t stride, const uint32_t *o)
{
    return _mm_add_epi32(_mm_add_epi32(_mm_loadu_si128((const __m128i *)(const void *)(base + stride * o[0])),
                                       _mm_loadu_si128((const __m128i *)(const void *)(base + stride * o[1]))),
                         _mm_add_epi32(_mm_loadu_si128((const __m128i *)(const void *)(base + stride * o[2])),
                                       _mm_loadu_si128((const __m128i *)(const void *)(base + stride * o[3]))));
}

/* ((U R + 2^15) >> 16) per lane, U = S + 2^31 in [0, 2^32): the prediction plus
 * 2^15 R (the caller takes corr[kind] off), the 64-bit products from _mm_mul_epu32
 * on lanes 0 and 2, then 1 and 3. */
static __m128i vec_floor(const plan_vec *pv, __m128i U, uint32_t kind)
{
    const __m128i round = _mm_set_epi32(0, 32768, 0, 32768), lo = _mm_set_epi32(0, -1, 0, -1);
    const __m128i e = _mm_srli_epi64(_mm_add_epi64(_mm_mul_epu32(U, pv->R[kind]), round), 16);
    const __m128i f = _mm_srli_epi64(_mm_add_epi64(_mm_mul_epu32(_mm_srli_epi64(U, 32), pv->R[kind]), round), 16);
    return _mm_or_si128(_mm_and_si128(e, lo), _mm_slli_epi64(f, 32));
}

/* One vector per vertex (x, y, z, unused lane). The sum of the four slots, less u
 * copies of vertex 0, plus v - 1 under its mask, is S with |S| < 5 * 2^28; U = S +
 * 2^31 is then in [0, 2^32) and ((U R + 2^15) >> 16) - 2^15 R = floor((S R + 2^15) /
 * 2^16), the 64-bit products from _mm_mul_epu32 (lanes 0 and 2, then 1 and 3). The
 * residuals are read with a 16-byte load at 3v (lane 3 is the next vertex's first
 * residual, computed with and never stored), so the last vertex goes on its own.
 * The limits are checked on lanes 0..2 into one mask, tested once at the end
 * (after a failure the values are garbage, but wrap without harm: the frame fails). */
static int undo_sse2(const ml_predict_plan *p, const ml_adjacency *adj, int32_t *x, const plan_kinds *kd,
                     const uint32_t lim[3])
{
    const uint32_t V = p->vertex_count;
    int32_t *y = p->y;
    plan_vec pv;
    const __m128i sign = _mm_slli_epi32(_mm_set1_epi32(1), 31), lanes3 = _mm_set_epi32(0, -1, -1, -1);
    const __m128i hi = _mm_set_epi32(0, (int32_t)lim[2], (int32_t)lim[1], (int32_t)lim[0]);
    const __m128i nlo = _mm_sub_epi32(_mm_setzero_si128(), hi);
    __m128i q, badv = _mm_setzero_si128();
    uint32_t v;
    int bad = first_vertex(y, x, lim);
    q = _mm_loadu_si128((const __m128i *)(const void *)y);
    vec_init(&pv, kd, q);
    for (v = 1; v + 1 < V; v++) {
        const uint32_t kind = p->kind[v];
        const uint32_t *o = p->slot + 4 * (size_t)v;
        __m128i s, r;
        if (kind == ML_PLAN_GENERAL) {
            bad |= general_vertex(adj, y, x, v, lim);
            q = _mm_loadu_si128((const __m128i *)(const void *)(y + 4 * (size_t)v));
            continue;
        }
        /* what does not wait for v - 1 first: the chain from one vertex to the
         * next is then the mask, an add, the products and their recombination */
        s = _mm_xor_si128(_mm_sub_epi32(vec_slots(y, 4, o), pv.uw[kd->u[kind]]), sign);
        r = _mm_sub_epi32(_mm_loadu_si128((const __m128i *)(const void *)(x + 3 * (size_t)v)), pv.corr[kind]);
        q = _mm_add_epi32(r, vec_floor(&pv, _mm_add_epi32(s, _mm_and_si128(q, pv.pm[kind])), kind));
        badv = _mm_or_si128(badv, _mm_or_si128(_mm_cmpgt_epi32(q, hi), _mm_cmpgt_epi32(nlo, q)));
        _mm_storeu_si128((__m128i *)(void *)(y + 4 * (size_t)v), q);
    }
    bad |= (_mm_movemask_epi8(_mm_and_si128(badv, lanes3)) != 0);
    if (v < V) {
        /* the last vertex, in the plain form (its 16-byte load would pass x's end) */
        const uint32_t kind = p->kind[v];
        if (kind == ML_PLAN_GENERAL) {
            bad |= general_vertex(adj, y, x, v, lim);
        } else {
            const uint32_t *o = p->slot + 4 * (size_t)v;
            int32_t qv[4], w[4];
            uint32_t a;
            _mm_storeu_si128((__m128i *)(void *)qv, q);
            memcpy(w, y, sizeof w);
            for (a = 0; a < 3; a++) {
                const int64_t slots = (int64_t)y[4 * o[0] + a] + y[4 * o[1] + a] + y[4 * o[2] + a] + y[4 * o[3] + a];
                const int64_t r = (int64_t)x[3 * (size_t)v + a] + plan_pred(kd, kind, slots, w[a], qv[a]);
                bad |= beyond(r, lim[a]);
                y[4 * (size_t)v + a] = (int32_t)r;
            }
        }
    }
    return bad;
}
#endif

int ml_predict_plan_undo3(const ml_predict_plan *p, const ml_adjacency *adj, int32_t *x, int chain,
                          const uint32_t lim[3])
{
    const uint32_t V = p->vertex_count;
    plan_kinds kd;
    uint32_t v;
    int bad;
    if (V == 0) return 1;
    kinds_init(&kd, chain);
#if defined(ML_PLAN_SSE2)
    bad = undo_sse2(p, adj, x, &kd, lim);
#else
    bad = undo_plain(p, adj, x, &kd, lim);
#endif
    if (bad) return 0;
    for (v = 0; v < V; v++) {
        x[3 * (size_t)v] = p->y[4 * (size_t)v];
        x[3 * (size_t)v + 1] = p->y[4 * (size_t)v + 1];
        x[3 * (size_t)v + 2] = p->y[4 * (size_t)v + 2];
    }
    return 1;
}

/* The plain loop on one array: the values of the slots' vertices are x[u]; every
 * stored value is within lim < 2^30, so the 64-bit sums are exact. */
int ml_predict_plan_undo1(const ml_predict_plan *p, const ml_adjacency *adj, int32_t *x, int chain, uint32_t lim)
{
    const uint32_t V = p->vertex_count;
    plan_kinds kd;
    int64_t q, w;
    uint32_t v;
    if (V == 0) return 1;
    kinds_init(&kd, chain);
    if (beyond(x[0], lim)) return 0;   /* vertex 0: no earlier neighbour */
    q = w = x[0];
    for (v = 1; v < V; v++) {
        const uint32_t kind = p->kind[v];
        const uint32_t *o = p->slot + 4 * (size_t)v;
        if (kind == ML_PLAN_GENERAL) {
            q = (int64_t)x[v] + ml_predict(adj, x, 1, v, chain);
        } else {
            q = (int64_t)x[v] + plan_pred(&kd, kind, (int64_t)x[o[0]] + x[o[1]] + x[o[2]] + x[o[3]], w, q);
        }
        if (beyond(q, lim)) return 0;
        x[v] = (int32_t)q;
    }
    return 1;
}

/* The prediction of known values q (stride apart) at vertex v > 0 by the plan
 * (ml_predict's for the general kind); 64-bit sums, exact for any int32 values.
 * Vertex 0 has no earlier neighbour nor a previous vertex: predicted 0, which the
 * callers write themselves, outside their loops. */
static inline int64_t plan_pred_at(const ml_predict_plan *p, const ml_adjacency *adj, const plan_kinds *kd,
                                   const int32_t *q, size_t stride, uint32_t v, int chain)
{
    const uint32_t kind = p->kind[v];
    const uint32_t *o = p->slot + 4 * (size_t)v;
    if (kind == ML_PLAN_GENERAL) return ml_predict(adj, q, stride, v, chain);
    return plan_pred(kd, kind,
                     (int64_t)q[stride * o[0]] + q[stride * o[1]] + q[stride * o[2]] + q[stride * o[3]], q[0],
                     q[stride * (v - 1)]);
}

void ml_predict_plan_residuals1(const ml_predict_plan *p, const ml_adjacency *adj, const int32_t *q, int chain,
                                int32_t *res)
{
    const uint32_t V = p->vertex_count;   /* (in a local: the stores to res could alias it) */
    plan_kinds kd;
    uint32_t v;
    if (V == 0) return;
    kinds_init(&kd, chain);
    res[0] = q[0];
    for (v = 1; v < V; v++) res[v] = (int32_t)((int64_t)q[v] - plan_pred_at(p, adj, &kd, q, 1, v, chain));
}

/* The encoder's side: every q is known, so no value waits for another. Plain: per
 * axis in 64 bits, exact for any |q| < 2^30. */
static void residuals_plain(const ml_predict_plan *p, const ml_adjacency *adj, const int32_t *q, int chain,
                            const plan_kinds *kd, uint32_t from)
{
    const uint32_t V = p->vertex_count;
    int32_t *y = p->y;
    uint32_t v, a;
    if (from == 0 && V > 0) {
        for (a = 0; a < 3; a++) y[a] = q[a];
        y[3] = 0;
        from = 1;
    }
    for (v = from; v < V; v++) {
        for (a = 0; a < 3; a++)
            y[4 * (size_t)v + a] = (int32_t)((int64_t)q[3 * (size_t)v + a] - plan_pred_at(p, adj, kd, q + a, 3, v, chain));
        y[4 * (size_t)v + 3] = 0;
    }
}

#if defined(ML_PLAN_SSE2)
/* As undo_sse2's arithmetic, with v - 1's values loaded rather than carried. Each
 * vertex's own q is checked below 2^28 as it is met (its neighbours were, being
 * earlier); returns 0 when one is not, and the caller takes the plain loop. The
 * 16-byte loads at 3u read one value past vertex u, inside q for every u < V - 1:
 * the last vertex is left to the plain loop. */
static int residuals_sse2(const ml_predict_plan *p, const ml_adjacency *adj, const int32_t *q, int chain,
                          const plan_kinds *kd)
{
    const uint32_t V = p->vertex_count;
    int32_t *y = p->y;
    plan_vec pv;
    const __m128i sign = _mm_slli_epi32(_mm_set1_epi32(1), 31), lanes3 = _mm_set_epi32(0, -1, -1, -1);
    const __m128i big = _mm_set1_epi32((1 << 28) - 1), nbig = _mm_set1_epi32(-((1 << 28) - 1));
    __m128i badv, w;
    uint32_t v;
    if (V < 2) return 0;   /* (the plain loop's) */
    w = _mm_loadu_si128((const __m128i *)(const void *)q);
    badv = _mm_or_si128(_mm_cmpgt_epi32(w, big), _mm_cmpgt_epi32(nbig, w));
    _mm_storeu_si128((__m128i *)(void *)y, w);   /* vertex 0: predicted 0 */
    y[3] = 0;
    vec_init(&pv, kd, w);
    for (v = 1; v + 1 < V; v++) {
        const uint32_t kind = p->kind[v];
        const uint32_t *o = p->slot + 4 * (size_t)v;
        const __m128i qv = _mm_loadu_si128((const __m128i *)(const void *)(q + 3 * (size_t)v));
        __m128i U;
        badv = _mm_or_si128(badv, _mm_or_si128(_mm_cmpgt_epi32(qv, big), _mm_cmpgt_epi32(nbig, qv)));
        if (kind == ML_PLAN_GENERAL) {
            uint32_t a;
            for (a = 0; a < 3; a++)
                y[4 * (size_t)v + a] = (int32_t)((int64_t)q[3 * (size_t)v + a] - ml_predict(adj, q + a, 3, v, chain));
            continue;
        }
        U = _mm_add_epi32(_mm_sub_epi32(vec_slots(q, 3, o), pv.uw[kd->u[kind]]),
                          _mm_and_si128(_mm_loadu_si128((const __m128i *)(const void *)(q + 3 * (size_t)(v - 1))), pv.pm[kind]));
        U = _mm_xor_si128(U, sign);
        /* e = q - (floor - 2^15 R) */
        _mm_storeu_si128((__m128i *)(void *)(y + 4 * (size_t)v),
                         _mm_sub_epi32(_mm_add_epi32(qv, pv.corr[kind]), vec_floor(&pv, U, kind)));
    }
    return _mm_movemask_epi8(_mm_and_si128(badv, lanes3)) == 0;
}
#endif

int ml_predict_plan_residuals3(const ml_predict_plan *p, const ml_adjacency *adj, const int32_t *q, int chain)
{
    plan_kinds kd;
    kinds_init(&kd, chain);
#if defined(ML_PLAN_SSE2)
    if (residuals_sse2(p, adj, q, chain, &kd)) {
        residuals_plain(p, adj, q, chain, &kd, p->vertex_count - 1);   /* the last vertex */
        return 1;
    }
#endif
    residuals_plain(p, adj, q, chain, &kd, 0);
    return 1;
}
