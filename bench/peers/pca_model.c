/* The PCA coders' rate-distortion model (see pca_model.h). */
#include "pca_model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NB (PCA_LEVELS + 2 * PCA_G)

/* Bits of n integers at their empirical zeroth-order entropy, or -1 when their range
 * is too wide for the histogram (the caller extrapolates). */
static double entropy_bits(const int64_t *q, size_t n, uint32_t *hist)
{
    int64_t lo = q[0], hi = q[0];
    size_t i, range;
    double bits = 0;
    for (i = 1; i < n; i++) { if (q[i] < lo) lo = q[i]; if (q[i] > hi) hi = q[i]; }
    if (hi - lo >= (1 << 16)) return -1;
    range = (size_t)(hi - lo) + 1;
    memset(hist, 0, range * sizeof(uint32_t));
    for (i = 0; i < n; i++) hist[q[i] - lo]++;
    for (i = 0; i < range; i++)
        if (hist[i]) bits -= hist[i] * log2((double)hist[i] / (double)n);
    return bits;
}

/* Quantizes v (n values) with step s into q; returns the squared error. */
static double quantize(const double *v, size_t n, double s, int64_t *q)
{
    double e = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        q[i] = (int64_t)floor(v[i] / s + 0.5);
        e += (v[i] - (double)q[i] * s) * (v[i] - (double)q[i] * s);
    }
    return e;
}

/* Fills err[L], bits[L] over levels first..first+count-1 for a signal whose step at
 * level L is s0 * 2^(-L/2); f turns a step into integers and returns the error. */
typedef double (*quant_fn)(const void *ctx, double step, int64_t *q);

static void sweep(const void *ctx, quant_fn f, size_t n, double s0, int first, int count,
                  double *err, double *bits, int64_t *q, uint32_t *hist)
{
    int L;
    double last = -1;
    for (L = first; L < first + count; L++) {
        double b;
        err[L - first] = f(ctx, s0 * pow(2.0, -0.5 * L), q);
        b = entropy_bits(q, n, hist);
        /* past the histogram's range the high-rate law holds: half a bit a level */
        if (b < 0) b = last + 0.5 * (double)n;
        bits[L - first] = last = b;
    }
}

typedef struct vec_ctx { const double *v; size_t n; } vec_ctx;
static double quant_vec(const void *ctx, double step, int64_t *q)
{
    const vec_ctx *c = (const vec_ctx *)ctx;
    return quantize(c->v, c->n, step, q);
}

typedef struct mean_ctx { const double *m; size_t n; } mean_ctx;
static double quant_mean(const void *ctx, double step, int64_t *q)
{
    /* as the stream codes it: each value minus the same axis of the previous vertex */
    const mean_ctx *c = (const mean_ctx *)ctx;
    int64_t prev[3] = { 0, 0, 0 };
    double e = 0;
    size_t j;
    for (j = 0; j < c->n; j++) {
        int64_t v = (int64_t)floor(c->m[j] / step + 0.5);
        e += (c->m[j] - (double)v * step) * (c->m[j] - (double)v * step);
        q[j] = v - prev[j % 3];
        prev[j % 3] = v;
    }
    return e;
}

typedef struct lpc_ctx { const double *c; uint32_t F; float w[2]; double *rec; } lpc_ctx;
static double quant_lpc(const void *ctx, double step, int64_t *q)
{
    const lpc_ctx *c = (const lpc_ctx *)ctx;
    double e = 0;
    uint32_t t;
    float s = (float)step;   /* the stream stores the step as float32 */
    for (t = 0; t < c->F; t++) {
        double pred = pca_lpc_predict(c->w, c->rec, t);
        q[t] = (int64_t)floor((c->c[t] - pred) / s + 0.5);
        c->rec[t] = pred + (double)q[t] * s;
        e += (c->c[t] - c->rec[t]) * (c->c[t] - c->rec[t]);
    }
    return e;
}

int pca_model_build(pca_model *m, const pca *p, const float *xyz, int lpc)
{
    uint32_t i, t, F = p->F, k = p->kmax, V = p->n / 3;
    size_t n = p->n, big = n > F ? n : F;
    int64_t *q = (int64_t *)malloc(big * sizeof(int64_t));
    uint32_t *hist = (uint32_t *)malloc(((size_t)1 << 16) * sizeof(uint32_t));
    double *v = (double *)malloc(n * sizeof(double)), *rec = (double *)malloc(F * sizeof(double));
    double cmax = 0;

    memset(m, 0, sizeof *m);
    m->p = p; m->lpc = lpc;
    m->eu = (double *)malloc(((size_t)k * NB + 1) * sizeof(double));
    m->hu = (double *)malloc(((size_t)k * NB + 1) * sizeof(double));
    m->ep = (double *)malloc(((size_t)k * PCA_LEVELS + 1) * sizeof(double));
    m->hp = (double *)malloc(((size_t)k * PCA_LEVELS + 1) * sizeof(double));
    if (!q || !hist || !v || !rec || !m->eu || !m->hu || !m->ep || !m->hp) {
        free(q); free(hist); free(v); free(rec); pca_model_free(m); return -1;
    }
    for (t = 0; t < F; t++) if (k && fabs(p->coef[t]) > cmax) cmax = fabs(p->coef[t]);
    m->d0 = cmax > 0 ? 2 * cmax : 1.0;

    for (t = 0; t < F; t++) { /* KG denominator: deviation from each frame's mean */
        const float *x = xyz + (size_t)t * n;
        double mu[3] = { 0, 0, 0 };
        uint32_t j;
        int c;
        for (j = 0; j < V; j++) for (c = 0; c < 3; c++) mu[c] += x[3 * j + c];
        for (c = 0; c < 3; c++) mu[c] /= V;
        for (j = 0; j < V; j++) for (c = 0; c < 3; c++) m->deviation += (x[3 * j + c] - mu[c]) * (x[3 * j + c] - mu[c]);
    }
    {
        mean_ctx mc = { p->mean, n };
        sweep(&mc, quant_mean, n, m->d0 / sqrt((double)F), 0, PCA_LEVELS, m->em, m->hm, q, hist);
    }
    for (i = 0; i < k; i++) {
        vec_ctx vc;
        size_t j;
        for (j = 0; j < n; j++) v[j] = p->basis[(size_t)i * n + j];
        vc.v = v; vc.n = n;
        /* basis level Lb = L - g covers -PCA_G .. PCA_LEVELS - 1 + PCA_G */
        sweep(&vc, quant_vec, n, m->d0 / sqrt(p->lambda[i]), -PCA_G, NB, m->eu + (size_t)i * NB, m->hu + (size_t)i * NB, q, hist);
        if (lpc) {
            lpc_ctx lc;
            lc.c = p->coef + (size_t)i * F; lc.F = F; lc.rec = rec;
            pca_lpc_fit(lc.c, F, lc.w);
            sweep(&lc, quant_lpc, F, m->d0, 0, PCA_LEVELS, m->ep + (size_t)i * PCA_LEVELS, m->hp + (size_t)i * PCA_LEVELS, q, hist);
        } else {
            vec_ctx cc = { p->coef + (size_t)i * F, F };
            sweep(&cc, quant_vec, F, m->d0, 0, PCA_LEVELS, m->ep + (size_t)i * PCA_LEVELS, m->hp + (size_t)i * PCA_LEVELS, q, hist);
        }
    }
    free(q); free(hist); free(v); free(rec);
    return 0;
}

void pca_model_free(pca_model *m)
{
    free(m->eu); free(m->hu); free(m->ep); free(m->hp);
    m->eu = m->hu = m->ep = m->hp = NULL;
}

static int by_bytes(const void *a, const void *b)
{
    double x = ((const pca_point *)a)->bytes, y = ((const pca_point *)b)->bytes;
    return x < y ? -1 : x > y;
}

int pca_model_select(const pca_model *m, double kg_hi, double kg_lo, int max, pca_point *out)
{
    const pca *p = m->p;
    size_t cap = (size_t)p->kmax * PCA_LEVELS * (2 * PCA_G + 1), np = 0, i;
    pca_point *all = (pca_point *)malloc((cap + 1) * sizeof(pca_point));
    double tail;
    int L, g, got = 0, s;
    uint32_t k;
    if (!all) return 0;

    for (L = 0; L < PCA_LEVELS; L++)
        for (g = -PCA_G; g <= PCA_G; g++) {
            int lb = L - g + PCA_G;     /* index into the basis tables */
            double bits = m->hm[L], e = p->F * m->em[L];
            tail = p->total;
            for (k = 1; k <= p->kmax; k++) {
                pca_point *pt = &all[np++];
                bits += m->hu[(size_t)(k - 1) * NB + lb] + m->hp[(size_t)(k - 1) * PCA_LEVELS + L];
                e += p->lambda[k - 1] * m->eu[(size_t)(k - 1) * NB + lb] + m->ep[(size_t)(k - 1) * PCA_LEVELS + L];
                tail -= p->lambda[k - 1];
                pt->c.k = k; pt->c.step = m->d0 * pow(2.0, -0.5 * L); pt->c.g = g; pt->c.lpc = m->lpc;
                pt->level = L;
                /* header: sizes, steps, predictor weights, compressor framing */
                pt->bytes = bits / 8 + 26 + 4.0 * k + (m->lpc ? 8.0 * k : 0) + 40;
                pt->kg = 100 * sqrt((e + (tail > 0 ? tail : 0)) / m->deviation);
            }
        }
    qsort(all, np, sizeof *all, by_bytes);
    /* the lower envelope: each point must beat the error of every cheaper one */
    {
        size_t w = 0;
        double best = 1e300;
        for (i = 0; i < np; i++)
            if (all[i].kg < best) { best = all[i].kg; all[w++] = all[i]; }
        np = w;
    }
    for (s = 0; s < max && np; s++) {
        double target = kg_hi * pow(kg_lo / kg_hi, max > 1 ? (double)s / (max - 1) : 0);
        for (i = 0; i < np; i++)
            if (all[i].kg <= target) {
                if (!got || out[got - 1].bytes != all[i].bytes) out[got++] = all[i];
                break;
            }
    }
    free(all);
    return got;
}
