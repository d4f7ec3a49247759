#include "rd_curve.h"

#include <math.h>
#include <string.h>
#include "quantizer.h"
#include "coef_coder.h"
#include "memory.h"

uint32_t ml_rd_ladder(uint32_t step[ML_RD_STEPS])
{
    uint32_t n = 0, k;
    for (k = 0; n < ML_RD_STEPS; k++) {
        uint32_t s = (uint32_t)floor(pow(2.0, k / 4.0) + 0.5);
        if (s > (1u << 19)) break;
        if (n == 0 || s != step[n - 1]) step[n++] = s;
    }
    return n;
}

/* In-place radix sort of 32-bit values (LSD, 8 bits a pass) with a scratch array. */
static void radix_sort(uint32_t *a, uint32_t *tmp, size_t n)
{
    int pass, passes = 1;
    uint32_t top = 0;
    size_t i0;
    for (i0 = 0; i0 < n; i0++) top |= a[i0];
    while (passes < 4 && (top >> (8 * passes)) != 0) passes++;
    /* an even number of passes leaves the result in a */
    if (passes & 1) passes++;
    for (pass = 0; pass < passes; pass++) {
        size_t cnt[257] = { 0 }, i;
        const int sh = pass * 8;
        uint32_t *src = (pass & 1) ? tmp : a, *dst = (pass & 1) ? a : tmp;
        for (i = 0; i < n; i++) cnt[((src[i] >> sh) & 255) + 1]++;
        for (i = 0; i < 256; i++) cnt[i + 1] += cnt[i];
        for (i = 0; i < n; i++) dst[cnt[(src[i] >> sh) & 255]++] = src[i];
    }
}

void ml_magnitudes_build(ml_magnitudes *m, uint32_t *mag, size_t n, uint32_t *value, uint32_t *count)
{
    size_t i;
    uint32_t u = 0, top = 0;
    double sq = 0.0;
    for (i = 0; i < n; i++) if (mag[i] > top) top = mag[i];
    if ((size_t)top < n) {
        /* small magnitudes (most high bands): count them in `count` itself, then
         * compact (the run of value w lands at u <= w, after count[w] was read) */
        uint32_t w;
        for (w = 0; w <= top; w++) count[w] = 0;
        for (i = 0; i < n; i++) count[mag[i]]++;
        for (w = 0; w <= top; w++) {
            const uint32_t c = count[w];
            if (!c) continue;
            value[u] = w;
            count[u] = c;
            sq += (double)w * (double)w * c;
            u++;
        }
        m->value = value;
        m->count = count;
        m->unique = u;
        m->total = n;
        m->sum_sq = sq;
        return;
    }
    /* value doubles as the radix scratch before it receives the distinct values */
    radix_sort(mag, value, n);
    for (i = 0; i < n; i++) {
        if (u == 0 || value[u - 1] != mag[i]) { value[u] = mag[i]; count[u] = 0; u++; }
        count[u - 1]++;
    }
    /* summed by runs, in the order distortion() adds them: it then equals the
     * distortion of a step that zeroes every value, to the bit */
    for (i = 0; i < u; i++) sq += (double)value[i] * (double)value[i] * count[i];
    m->value = value;
    m->count = count;
    m->unique = u;
    m->total = n;
    m->sum_sq = sq;
}

/* Squared error of quantizing the multiset with (step, rounding) and reconstructing
 * at q * step + offset. */
static double distortion(const ml_magnitudes *m, uint32_t step, uint32_t rounding, uint32_t offset)
{
    /* the quantizer's floor((v + rounding) / step), by a reciprocal and one
     * correction either way (exact: v + rounding < 2^33, well inside a double) */
    const double inv = 1.0 / (double)step;
    uint32_t i;
    uint64_t edge = 0;   /* values below it are in the bin of r */
    double d = 0.0, r = 0.0;
    /* a step that zeroes every value (the coarse end of most high bands) */
    if (m->unique == 0 || (uint64_t)m->value[m->unique - 1] + rounding < step) return m->sum_sq;
    /* step 1 without rounding or offset reconstructs every value: every term is 0 */
    if (step == 1 && rounding == 0 && offset == 0) return 0.0;
    /* the values ascend: the bin (and its reconstruction) is found again only when
     * a value passes its upper edge, not for every value */
    if ((double)m->total * 4.0 * (double)step * (double)step < 9007199254740992.0) {
        /* every error is below 2 steps, so every term e^2 * count and every partial
         * sum is an integer below 2^53: exact in a double, and the same summed in
         * 64-bit integers (no floating-point latency chain) */
        uint64_t acc = 0;
        int64_t ri = 0;
        for (i = 0; i < m->unique; i++) {
            int64_t ei;
            if (m->value[i] >= edge) {
                const uint64_t num = (uint64_t)m->value[i] + rounding;
                uint64_t q = (uint64_t)(int64_t)((double)(int64_t)num * inv);
                q -= q * step > num;
                q += (q + 1) * step <= num;
                ri = q ? (int64_t)(q * step + offset) : 0;
                edge = (q + 1) * step - rounding;
            }
            ei = (int64_t)m->value[i] - ri;
            acc += (uint64_t)(ei * ei) * m->count[i];
        }
        return (double)acc;
    }
    for (i = 0; i < m->unique; i++) {
        double e;
        if (m->value[i] >= edge) {
            const uint64_t num = (uint64_t)m->value[i] + rounding;
            uint64_t q = (uint64_t)((double)num * inv);
            if (q * step > num) q--;
            else if ((q + 1) * step <= num) q++;
            r = q ? (double)q * step + offset : 0.0;
            edge = (q + 1) * step - rounding;   /* the smallest value of bin q + 1 */
        }
        e = (double)m->value[i] - r;
        d += e * e * m->count[i];
    }
    return d;
}

static uint32_t high_rounding(uint32_t s) { return s == 1 ? 0 : (uint32_t)(((uint64_t)s * ML_HIGH_ROUNDING_16) >> 4); }

/* The coder's cost of one array at this step: quantize, predict from the earlier
 * neighbours as the GOP coder does, price the residuals with the coder's models.
 * Large arrays are priced on a sample: blocks of ML_RD_BLOCK vertices, one block in
 * `every` (the whole array is quantized, so each prediction sees all its
 * neighbours), and the cost is scaled by the share sampled. */
#define ML_RD_BLOCK 128u
#define ML_RD_SAMPLE_FROM 1024u   /* vertices; below, every vertex is priced */

static uint32_t sample_every(uint32_t len)
{
    uint32_t every = len / ML_RD_SAMPLE_FROM + 1;
    return every > 8 ? 8 : every;
}

/* ml_predict(adj, x, 1, v, chain); one to four earlier neighbours without a loop
 * (ml_predict4). */
static inline int32_t predict_one(const ml_adjacency *adj, const int32_t *x, uint32_t v, int chain)
{
    const uint32_t s = adj->start[v], n = adj->start[v + 1] - s;
    if (n - 1u < 4u) return ml_predict4(adj->earlier + s, n, x, 1);
    return ml_predict(adj, x, 1, v, chain);
}

/* The sampled simulation on the compact layout (ml_rd_sample): the needed values
 * quantized contiguously, the priced ones predicted from compact positions. The same
 * quantized values, residuals and sum as the gathering path of array_cost. */
#define CQ_BLOCK 16u
static int32_t quantize_block(const int32_t *restrict xc, int32_t *restrict qc, double rd, double inv)
{
    int32_t acc = 0;
    uint32_t j;
    for (j = 0; j < CQ_BLOCK; j++) {
        const int32_t c = xc[j];
        const int32_t q = (int32_t)((fabs((double)c) + rd) * inv);
        qc[j] = c < 0 ? -q : q;
        acc |= q;
    }
    return acc;
}

static double array_cost_compact(const ml_rd_source *src, ml_coef_model *model, const int32_t *xc, uint32_t step,
                                 uint32_t rounding, int chain, const int32_t *prevc)
{
    const ml_rd_sample *sm = src->sample;
    const uint32_t nn = sm->n_needed, np = sm->n_priced;
    const uint32_t *self = sm->self, *start = sm->start, *nb = sm->nb;
    const double inv = 1.0 / (double)step, rd = (double)rounding;
    int32_t *qc = src->scratch, *res = src->scratch2;
    uint32_t i, p;
    int32_t any = 0;
    /* blocks of a fixed length, so the loop vectorises (|(double)c| is the double of
     * |c| exactly, for every int32) */
    for (i = 0; i + CQ_BLOCK <= nn; i += CQ_BLOCK) any |= quantize_block(xc + i, qc + i, rd, inv);
    for (; i < nn; i++) {
        const int32_t c = xc[i];
        const int32_t q = (int32_t)((fabs((double)c) + rd) * inv);
        qc[i] = c < 0 ? -q : q;
        any |= q;
    }
    if (!any && !prevc)
        return ml_coef_cost(model, src->cost_table, res, 1, 0, 1, 0) * ((double)src->len / (double)np);
    if (prevc)
        for (i = 0; i < nn; i++) qc[i] = (int32_t)((int64_t)qc[i] - ml_lf_temporal(prevc[i], step));
    for (p = 0; p < np; p++) {
        const uint32_t s0 = start[p], n = start[p + 1] - s0;
        int32_t pred;
        if (n - 1u < 4u) {
            pred = ml_predict4(nb + s0, n, qc, 1);
        } else if (n == 0) {
            pred = chain && sm->chain[p] != UINT32_MAX ? qc[sm->chain[p]] : 0;
        } else {
            int64_t sum = 0;
            uint32_t k;
            for (k = s0; k < s0 + n; k++) sum += qc[nb[k]];
            pred = (int32_t)ml_floor16(sum * (int64_t)ml_reciprocal16(n) + 32768);
        }
        res[p] = qc[self[p]] - pred;
    }
    return ml_coef_cost(model, src->cost_table, res, 1, np, 1, 0) * ((double)src->len / (double)np);
}

static double array_cost(const ml_rd_source *src, ml_coef_model *model, uint32_t arr, uint32_t step,
                         uint32_t rounding, int chain, const int32_t *prev)
{
    const int32_t *x = src->arrays[arr];
    const uint32_t every = src->exact ? 1 : sample_every(src->len), span = ML_RD_BLOCK * every;
    /* an estimate: a reciprocal instead of the coder's exact division (a value
     * landing in the neighbouring bin now and then does not change the cost) */
    const double inv = 1.0 / (double)step;
    uint32_t v, n = 0;
    int32_t any = 0;
    if (every > 1 && src->sample && src->compact)
        return array_cost_compact(src, model, src->compact[arr], step, rounding, chain, prev ? src->compact_prev : NULL);
#define QUANTIZE(v) do { \
        const int32_t c = x[(size_t)(v) * src->stride]; \
        const int32_t q = (int32_t)(((double)(c < 0 ? -(int64_t)c : c) + rounding) * inv); \
        src->scratch[v] = c < 0 ? -q : q; \
        any |= q; \
    } while (0)
    if (every > 1 && src->needed) {
        uint32_t i;
        for (i = 0; i < src->n_needed; i++) QUANTIZE(src->needed[i]);
    } else {
        for (v = 0; v < src->len; v++) QUANTIZE(v);
    }
#undef QUANTIZE
    if (!any && !prev) {
        /* every value the priced residuals read is zero, so are the residuals: the
         * coder's cost of that many zeros is its "all zero" flag (what the loops
         * below would find, without the predictions; common in the sparse frames
         * of high bands at coarse steps) */
        if (every == 1) return ml_coef_cost(model, src->cost_table, src->scratch2, 1, 0, 1, 0);
        for (v = 0; v < src->len; v += span) n += src->len - v > ML_RD_BLOCK ? ML_RD_BLOCK : src->len - v;
        return ml_coef_cost(model, src->cost_table, src->scratch2, 1, 0, 1, 0) * ((double)src->len / (double)n);
    }
    if (prev) {
        /* the temporal prediction's differences (the values the sample reads) */
        if (every > 1 && src->needed) {
            uint32_t i;
            for (i = 0; i < src->n_needed; i++) {
                const uint32_t u = src->needed[i];
                src->scratch[u] = (int32_t)((int64_t)src->scratch[u] - ml_lf_temporal(prev[(size_t)u * src->stride], step));
            }
        } else {
            for (v = 0; v < src->len; v++)
                src->scratch[v] = (int32_t)((int64_t)src->scratch[v] - ml_lf_temporal(prev[(size_t)v * src->stride], step));
        }
    }
    if (every == 1) {
        for (v = 0; v < src->len; v++) src->scratch2[v] = src->scratch[v] - predict_one(src->adj, src->scratch, v, chain);
        return ml_coef_cost(model, src->cost_table, src->scratch2, 1, src->len, 1, 0);
    }
    /* block by block: a `v % span` test per vertex was most of this function's time */
    for (v = 0; v < src->len; v += span) {
        const uint32_t end = src->len - v > ML_RD_BLOCK ? v + ML_RD_BLOCK : src->len;
        uint32_t u;
        for (u = v; u < end; u++) src->scratch2[n++] = src->scratch[u] - predict_one(src->adj, src->scratch, u, chain);
    }
    return ml_coef_cost(model, src->cost_table, src->scratch2, 1, n, 1, 0) * ((double)src->len / (double)n);
}

uint32_t *ml_rd_sample_needed(const ml_adjacency *adj, uint32_t len, const ml_allocator *a, uint32_t *count)
{
    const uint32_t every = sample_every(len), span = ML_RD_BLOCK * every;
    uint8_t *mark;
    uint32_t *list, v, n = 0;
    *count = 0;
    if (every == 1 || !adj || adj->vertex_count != len) return NULL;
    mark = (uint8_t *)ml_alloc_zeroed(a, len, 1);
    if (!mark) { *count = 1; return NULL; }
    for (v = 0; v < len; v++) {
        uint32_t k;
        if (v % span >= ML_RD_BLOCK) continue;
        mark[v] = 1;
        if (v > 0) mark[v - 1] = 1;
        for (k = adj->start[v]; k < adj->start[v + 1]; k++) mark[adj->earlier[k]] = 1;
    }
    for (v = 0; v < len; v++) n += mark[v];
    list = (uint32_t *)ml_alloc_array(a, n ? n : 1, sizeof(uint32_t));
    if (!list) { ml_free(a, mark); *count = 1; return NULL; }
    n = 0;
    for (v = 0; v < len; v++) if (mark[v]) list[n++] = v;
    ml_free(a, mark);
    *count = n;
    return list;
}

void ml_rd_sample_free(ml_rd_sample *s, const ml_allocator *a)
{
    ml_free(a, s->needed);
    ml_free(a, s->self);
    ml_free(a, s->start);
    ml_free(a, s->nb);
    ml_free(a, s->chain);
    memset(s, 0, sizeof(*s));
}

int ml_rd_sample_build(ml_rd_sample *s, const ml_adjacency *adj, uint32_t len, const ml_allocator *a, int *oom)
{
    const uint32_t every = sample_every(len), span = ML_RD_BLOCK * every;
    uint32_t *pos = NULL, v, p = 0, edges = 0;
    memset(s, 0, sizeof(*s));
    *oom = 0;
    s->needed = ml_rd_sample_needed(adj, len, a, &s->n_needed);
    if (!s->needed) { *oom = s->n_needed != 0; s->n_needed = 0; return 0; }
    for (v = 0; v < len; v += span) {
        const uint32_t end = len - v > ML_RD_BLOCK ? v + ML_RD_BLOCK : len, u0 = v;
        uint32_t u;
        for (u = u0; u < end; u++) { p++; edges += adj->start[u + 1] - adj->start[u]; }
    }
    s->n_priced = p;
    pos = (uint32_t *)ml_alloc_array(a, len, sizeof(uint32_t));
    s->self = (uint32_t *)ml_alloc_array(a, p ? p : 1, sizeof(uint32_t));
    s->chain = (uint32_t *)ml_alloc_array(a, p ? p : 1, sizeof(uint32_t));
    s->start = (uint32_t *)ml_alloc_array(a, (size_t)p + 1, sizeof(uint32_t));
    s->nb = (uint32_t *)ml_alloc_zeroed(a, (size_t)edges + ML_ADJ_PAD, sizeof(uint32_t));
    if (!pos || !s->self || !s->chain || !s->start || !s->nb) {
        ml_free(a, pos);
        ml_rd_sample_free(s, a);
        *oom = 1;
        return 0;
    }
    for (v = 0; v < s->n_needed; v++) pos[s->needed[v]] = v;
    p = 0;
    edges = 0;
    for (v = 0; v < len; v += span) {
        const uint32_t end = len - v > ML_RD_BLOCK ? v + ML_RD_BLOCK : len;
        uint32_t u, k;
        for (u = v; u < end; u++) {
            s->self[p] = pos[u];
            s->chain[p] = u > 0 ? pos[u - 1] : UINT32_MAX;
            s->start[p] = edges;
            for (k = adj->start[u]; k < adj->start[u + 1]; k++) s->nb[edges++] = pos[adj->earlier[k]];
            p++;
        }
    }
    s->start[p] = edges;
    ml_free(a, pos);
    return 1;
}

static double simulate_rate(const ml_rd_source *src, uint32_t step)
{
    ml_coef_model model;
    uint32_t arr;
    double bits = 0.0;
    ml_coef_model_init(&model);
    if (src->low_band) {
        bits = array_cost(src, &model, 0, step, step / 2, 1, NULL);
        if (src->temporal_prev) {
            double t;
            ml_coef_model_init(&model);
            t = array_cost(src, &model, 0, step, step / 2, 1, src->temporal_prev);
            if (t < bits) bits = t;
        }
        return bits;
    }
    if ((uint64_t)src->top + high_rounding(step) < step) return 0.05 * src->n_arrays; /* all-zero flags */
    for (arr = 0; arr < src->n_arrays; arr++)
        bits += array_cost(src, &model, arr, step, high_rounding(step), 0, NULL);
    return bits;
}

static double candidate_sse(const ml_rd_source *src, uint32_t s)
{
    uint32_t i;
    double d = 0.0;
    for (i = 0; i < src->n_sorted; i++) {
        const ml_magnitudes *m = &src->sorted[i];
        double di = src->low_band ? distortion(m, s, s / 2, 0)
                                  : distortion(m, s, high_rounding(s), s == 1 ? 0 : ml_dequant_offset(s, ML_HIGH_BIAS_16));
        d += src->sorted_scale ? src->sorted_scale[i] * di : di;
    }
    return d;
}

void ml_rd_curve_make_exact(ml_rd_curve *c, const ml_rd_source *src, uint32_t k)
{
    if (k >= c->count || c->exact[k]) return;
    c->bits[k] = simulate_rate(src, c->step[k]);
    c->sse[k] = candidate_sse(src, c->step[k]);
    c->exact[k] = 1;
}

static double log_interp(double a, double b, double t)
{
    const double fa = a > 1e-3 ? a : 1e-3, fb = b > 1e-3 ? b : 1e-3;
    return exp(log(fa) + (log(fb) - log(fa)) * t);
}

/* nz[k] for k < kn: the coefficients of the multisets that quantize to nonzero at
 * step[k] (the zero bin's upper edge step - rounding grows with k: one ascending
 * pass over each multiset). */
static void nonzero_counts(const ml_rd_curve *c, const ml_rd_source *src, uint32_t kn, double *nz)
{
    uint32_t i, j, k;
    for (k = 0; k < kn; k++) nz[k] = 0.0;
    for (i = 0; i < src->n_sorted; i++) {
        const ml_magnitudes *m = &src->sorted[i];
        double zeros = 0.0;
        j = 0;
        for (k = 0; k < kn; k++) {
            const uint64_t edge = (uint64_t)c->step[k] - high_rounding(c->step[k]);
            for (; j < m->unique && m->value[j] < edge; j++) zeros += m->count[j];
            nz[k] += (double)m->total - zeros;
        }
    }
}

void ml_rd_curve_build(ml_rd_curve *c, const ml_rd_source *src, const ml_magnitudes *sorted,
                       uint32_t spacing)
{
    uint32_t k, prev, first = 0;
    (void)sorted;
    c->count = ml_rd_ladder(c->step);
    for (k = 0; k < c->count; k++) c->exact[k] = 0;
    if (spacing < 1) spacing = 1;
    /* the finest candidates of a high band from the model (rd_curve.h); with a
     * spacing that divides the model's bound, so that the candidates simulated from
     * it up are those simulated without the model (ml_rd_curve_unmodel restores
     * the curve exactly) */
    if (spacing > 1 && ML_RD_MODEL_BELOW % spacing == 0 && src->model_fine && !src->low_band &&
        c->count > ML_RD_MODEL_BELOW + spacing)
        first = ML_RD_MODEL_BELOW;
    c->model_below = first;
    c->spacing = spacing;
    prev = first;
    for (k = first; k < c->count; k++) {
        if ((k - first) % spacing != 0 && k + 1 != c->count) continue;
        ml_rd_curve_make_exact(c, src, k);
        /* fill the candidates since the previous simulated one, log-linearly */
        if (k > prev + 1) {
            uint32_t i;
            for (i = prev + 1; i < k; i++) {
                double t = (double)(i - prev) / (double)(k - prev);
                c->bits[i] = log_interp(c->bits[prev], c->bits[k], t);
                c->sse[i] = log_interp(c->sse[prev], c->sse[k], t);
            }
        }
        prev = k;
    }
    if (first) {
        /* the model's increments, each coefficient nonzero at step k needing
         * log2(step[k + 1] / step[k]) bits more than at step k + 1, scaled to what
         * the simulation found over the first simulated interval (which fits it to
         * the band's statistics) */
        const uint32_t k1 = first + spacing;
        double nz[ML_RD_STEPS], inc[ML_RD_STEPS], model = 0.0, scale;
        nonzero_counts(c, src, k1, nz);
        for (k = 0; k < k1; k++) {
            inc[k] = nz[k] * log2((double)c->step[k + 1] / (double)c->step[k]);
            if (k >= first) model += inc[k];
        }
        scale = model > 0.0 ? (c->bits[first] - c->bits[k1]) / model : 1.0;
        if (scale < 0.5) scale = 0.5;
        if (scale > 2.0) scale = 2.0;
        for (k = first; k-- > 0;) c->bits[k] = c->bits[k + 1] + scale * inc[k];
        /* the distortion as without the model: exact every `spacing` candidates,
         * log-linear in between */
        prev = 0;
        for (k = 0; k <= first; k++) {
            if (k % spacing != 0) continue;
            if (k < first) c->sse[k] = candidate_sse(src, c->step[k]);
            if (k > prev + 1) {
                uint32_t i;
                for (i = prev + 1; i < k; i++)
                    c->sse[i] = log_interp(c->sse[prev], c->sse[k], (double)(i - prev) / (double)(k - prev));
            }
            prev = k;
        }
    }
}

void ml_rd_curve_unmodel(ml_rd_curve *c, const ml_rd_source *src)
{
    const uint32_t first = c->model_below;
    uint32_t k, prev = 0;
    if (!first) return;
    for (k = 0; k <= first; k++) {
        if (k % c->spacing != 0) continue;
        if (k < first) ml_rd_curve_make_exact(c, src, k);
        if (k > prev + 1) {
            uint32_t i;
            for (i = prev + 1; i < k; i++) {
                const double t = (double)(i - prev) / (double)(k - prev);
                if (c->exact[i]) continue;
                c->bits[i] = log_interp(c->bits[prev], c->bits[k], t);
                c->sse[i] = log_interp(c->sse[prev], c->sse[k], t);
            }
        }
        prev = k;
    }
    c->model_below = 0;
}

uint32_t ml_rd_best_bias_of(const ml_magnitudes *set, uint32_t count, uint32_t step)
{
    const uint32_t rounding = high_rounding(step);
    const double inv = 1.0 / (double)step;
    double sum = 0.0, n = 0.0, b;
    uint32_t i, j;
    if (step <= 1) return 0;
    /* integers below 2^53 each and summed: the same totals in any order, so over
     * several multisets as over their union */
    for (j = 0; j < count; j++) {
        const ml_magnitudes *m = &set[j];
        for (i = 0; i < m->unique; i++) {
            /* (value + rounding) / step by the reciprocal, corrected either way */
            const uint64_t num = (uint64_t)m->value[i] + rounding;
            uint64_t q = (uint64_t)(int64_t)((double)(int64_t)num * inv);
            q -= q * step > num;
            q += (q + 1) * step <= num;
            if (!q) continue;
            sum += ((double)m->value[i] - (double)q * step) * m->count[i];
            n += m->count[i];
        }
    }
    if (n == 0.0) return ML_HIGH_BIAS_16;
    b = floor(16.0 * sum / (n * step) + 0.5);
    return b < 0.0 ? 0u : (b > 15.0 ? 15u : (uint32_t)b);
}

uint32_t ml_rd_best_bias(const ml_magnitudes *m, uint32_t step)
{
    return ml_rd_best_bias_of(m, 1, step);
}
