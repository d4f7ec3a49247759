#include "bit_allocation.h"

#include <math.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

void ml_alloc_at_lambda(const ml_rd_curve *curves, const double *weights, uint32_t n,
                        double lambda, uint32_t *choice, ml_alloc_result *r)
{
    uint32_t i, k;
    r->lambda = lambda;
    r->bits = 0.0;
    r->wsse = 0.0;
    for (i = 0; i < n; i++) {
        const ml_rd_curve *c = &curves[i];
        uint32_t best = 0;
        double best_j = 0.0;
        for (k = 0; k < c->count; k++) {
            double j = weights[i] * c->sse[k] + lambda * c->bits[k];
            if (k == 0 || j < best_j) { best_j = j; best = k; }
        }
        choice[i] = best;
        r->bits += c->bits[best];
        r->wsse += weights[i] * c->sse[best];
    }
}

#define GRID_CHUNK 1024u   /* lambdas a pass holds (on the stack) */

static void grid_chunk(const ml_rd_curve *curves, const double *weights, uint32_t n, const double *lambdas,
                       uint32_t L, double *bits, double *wsse)
{
    double best_j[GRID_CHUNK], tot_bits[GRID_CHUNK], tot_wsse[GRID_CHUNK];
    double best[GRID_CHUNK];   /* candidate indices (exact in a double) */
    uint32_t keep[ML_RD_STEPS], nkeep, i_k;
    uint32_t i, k, l;
    for (l = 0; l < L; l++) { tot_bits[l] = 0.0; tot_wsse[l] = 0.0; }
    for (i = 0; i < n; i++) {
        const ml_rd_curve *c = &curves[i];
        const double w = weights[i];
        /* the first candidate, then each later one where it is strictly better: the
         * first minimum, as ml_alloc_at_lambda picks it */
        {
            const double s = w * c->sse[0], b = c->bits[0];
            for (l = 0; l < L; l++) { best_j[l] = s + lambdas[l] * b; best[l] = 0; }
        }
        /* a candidate with an earlier one at most as large in both distortion and
         * rate is never strictly better at any lambda >= 0 (the products and sums
         * round monotonically, so this holds in floating point too): skipped, with
         * the same choices (the coarse end of most high bands, where every value
         * is zero, is one candidate repeated) */
        nkeep = 0;
        for (k = 1; k < c->count; k++) {
            uint32_t j;
            int dominated = c->sse[0] <= c->sse[k] && c->bits[0] <= c->bits[k];
            for (j = 0; j < nkeep && !dominated; j++)
                dominated = c->sse[keep[j]] <= c->sse[k] && c->bits[keep[j]] <= c->bits[k];
            if (!dominated) keep[nkeep++] = k;
        }
        for (i_k = 0; i_k < nkeep; i_k++) {
            const double s = w * c->sse[keep[i_k]], b = c->bits[keep[i_k]];
            k = keep[i_k];
            l = 0;
#if defined(__SSE2__)
            {
                /* two lambdas at a time: the same products, sums and comparisons */
                const __m128d vs = _mm_set1_pd(s), vb = _mm_set1_pd(b), vk = _mm_set1_pd((double)k);
                for (; l + 2 <= L; l += 2) {
                    const __m128d j = _mm_add_pd(vs, _mm_mul_pd(_mm_loadu_pd(lambdas + l), vb));
                    const __m128d cur = _mm_loadu_pd(best_j + l), m = _mm_cmplt_pd(j, cur);
                    _mm_storeu_pd(best_j + l, _mm_or_pd(_mm_and_pd(m, j), _mm_andnot_pd(m, cur)));
                    _mm_storeu_pd(best + l, _mm_or_pd(_mm_and_pd(m, vk), _mm_andnot_pd(m, _mm_loadu_pd(best + l))));
                }
            }
#endif
            for (; l < L; l++) {
                const double j = s + lambdas[l] * b;
                const int better = j < best_j[l];
                best_j[l] = better ? j : best_j[l];
                best[l] = better ? (double)k : best[l];
            }
        }
        /* totals summed over the subbands in order, as ml_alloc_at_lambda sums them */
        for (l = 0; l < L; l++) {
            tot_bits[l] += c->bits[(uint32_t)best[l]];
            tot_wsse[l] += w * c->sse[(uint32_t)best[l]];
        }
    }
    for (l = 0; l < L; l++) {
        if (bits) bits[l] += tot_bits[l];
        wsse[l] += tot_wsse[l];
    }
}

void ml_alloc_grid_add(const ml_rd_curve *curves, const double *weights, uint32_t n, const double *lambdas,
                       uint32_t L, double *bits, double *wsse)
{
    uint32_t l0;
    for (l0 = 0; l0 < L; l0 += GRID_CHUNK)
        grid_chunk(curves, weights, n, lambdas + l0, L - l0 < GRID_CHUNK ? L - l0 : GRID_CHUNK,
                   bits ? bits + l0 : NULL, wsse + l0);
}

/* lambda spans squared grid units per bit, from far below one step of 1 to far
 * above the largest step. */
#define LOG_LAMBDA_MIN (-30.0)
#define LOG_LAMBDA_MAX (60.0)
#define BISECTIONS 48

/* Distortion grows and rate falls with lambda. For a distortion target the answer
 * is the largest lambda still meeting it (invariant: lo meets, hi does not); for a
 * rate target the smallest lambda meeting it (invariant: hi meets, lo does not). */
static void bisect(const ml_rd_curve *curves, const double *weights, uint32_t n, double target,
                   int by_rate, uint32_t *choice, ml_alloc_result *r)
{
    double lo = LOG_LAMBDA_MIN, hi = LOG_LAMBDA_MAX;
    int it;
    for (it = 0; it < BISECTIONS; it++) {
        double mid = 0.5 * (lo + hi);
        ml_alloc_result t;
        int meets;
        ml_alloc_at_lambda(curves, weights, n, pow(2.0, mid), choice, &t);
        meets = by_rate ? t.bits <= target : t.wsse <= target;
        if (by_rate) { if (meets) hi = mid; else lo = mid; }
        else { if (meets) lo = mid; else hi = mid; }
    }
    ml_alloc_at_lambda(curves, weights, n, pow(2.0, by_rate ? hi : lo), choice, r);
}

void ml_alloc_for_distortion(const ml_rd_curve *curves, const double *weights, uint32_t n,
                             double target_wsse, uint32_t *choice, ml_alloc_result *r)
{
    bisect(curves, weights, n, target_wsse, 0, choice, r);
}

void ml_alloc_for_rate(const ml_rd_curve *curves, const double *weights, uint32_t n,
                       double target_bits, uint32_t *choice, ml_alloc_result *r)
{
    bisect(curves, weights, n, target_bits, 1, choice, r);
}

static void totals(const ml_rd_curve *curves, const double *weights, uint32_t n, const uint32_t *choice,
                   ml_alloc_result *r)
{
    uint32_t i;
    r->bits = 0.0;
    r->wsse = 0.0;
    for (i = 0; i < n; i++) {
        r->bits += curves[i].bits[choice[i]];
        r->wsse += weights[i] * curves[i].sse[choice[i]];
    }
}

void ml_alloc_fill_rate(const ml_rd_curve *curves, const double *weights, uint32_t n,
                        double target_bits, uint32_t *choice, ml_alloc_result *r)
{
    totals(curves, weights, n, choice, r);
    for (;;) {
        uint32_t i, best = n;
        double best_gain = 0.0;
        for (i = 0; i < n; i++) {
            const ml_rd_curve *c = &curves[i];
            uint32_t k = choice[i];
            double db, dd;
            if (k == 0) continue;
            db = c->bits[k - 1] - c->bits[k];
            dd = weights[i] * (c->sse[k] - c->sse[k - 1]);
            if (r->bits + (db > 0 ? db : 0) > target_bits || dd <= 0.0) continue;
            if (db <= 0.0) { best = i; break; }          /* free improvement */
            if (dd / db > best_gain) { best_gain = dd / db; best = i; }
        }
        if (best == n) break;
        choice[best]--;
        totals(curves, weights, n, choice, r);
    }
}

void ml_alloc_fill_distortion(const ml_rd_curve *curves, const double *weights, uint32_t n,
                              double target_wsse, uint32_t *choice, ml_alloc_result *r)
{
    totals(curves, weights, n, choice, r);
    for (;;) {
        uint32_t i, best = n;
        double best_saving = 0.0;
        for (i = 0; i < n; i++) {
            const ml_rd_curve *c = &curves[i];
            uint32_t k = choice[i];
            double db, dd;
            if (k + 1 >= c->count) continue;
            db = c->bits[k] - c->bits[k + 1];
            dd = weights[i] * (c->sse[k + 1] - c->sse[k]);
            if (db <= 0.0 || r->wsse + (dd > 0 ? dd : 0) > target_wsse) continue;
            if (dd <= 0.0) { best = i; break; }          /* free saving */
            if (db / dd > best_saving) { best_saving = db / dd; best = i; }
        }
        if (best == n) break;
        choice[best]++;
        totals(curves, weights, n, choice, r);
    }
}
