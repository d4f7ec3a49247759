#include "band_weights.h"

#include <string.h>
#include "lifting.h"
#include "memory.h"

/* One level of linear synthesis (the lifting steps without rounding) on a periodic
 * signal: low[0..n), high[0..n) -> x[0..2n). Periodic extension keeps the impulse
 * response free of boundary effects when n is large compared with its support. */
static void synth_level(const ml_filter_info *f, const double *low, const double *high,
                        unsigned n, double *x)
{
    unsigned k;
    int i;
    for (k = 0; k < n; k++) {
        double u = f->has_update ? (high[(k + n - 1) % n] + high[k]) / 4.0 : 0.0;
        x[2 * k] = low[k] - u;
    }
    for (k = 0; k < n; k++) {
        double p = 0.0;
        for (i = 0; i < f->predict_pairs; i++)
            p += f->predict_coef[i] * (x[2 * ((k + n - (unsigned)i) % n)] + x[2 * ((k + 1 + (unsigned)i) % n)]);
        x[2 * k + 1] = high[k] + p / (double)(1 << f->predict_shift);
    }
}

#define WEIGHT_LEN 4096   /* frames of the periodic test signal: a multiple of 2^8 */

int ml_band_weights(ml_filter filter, unsigned levels, double w[ML_MAX_LEVELS + 1],
                    const ml_allocator *a)
{
    const unsigned total = WEIGHT_LEN;
    const ml_filter_info *f = ml_filter_get(filter);
    double *mem = (double *)ml_alloc_zeroed(a, 4 * (size_t)WEIGHT_LEN, sizeof(double));
    double *bufa = mem, *bufb = mem + WEIGHT_LEN, *zero = mem + 2 * WEIGHT_LEN, *high = mem + 3 * WEIGHT_LEN;
    unsigned b, j, t;
    if (!mem || !f) { ml_free(a, mem); return 0; }
    for (b = 0; b <= levels; b++) {
        /* band b's impulse: in the low band of level N (b = 0) or the high band of
         * level b, at the middle of the signal */
        unsigned top = b == 0 ? levels : b;
        unsigned n = total >> top;
        double *cur = bufa, *next = bufb, e = 0.0;
        memset(bufa, 0, WEIGHT_LEN * sizeof(double));
        if (b == 0) {
            cur[n / 2] = 1.0;
            for (j = levels; j >= 1; j--) {
                synth_level(f, cur, zero, total >> j, next);
                { double *s = cur; cur = next; next = s; }
            }
        } else {
            memset(high, 0, WEIGHT_LEN * sizeof(double));
            high[n / 2] = 1.0;
            synth_level(f, zero, high, n, cur);      /* level b: zero low band */
            for (j = b - 1; j >= 1; j--) {
                synth_level(f, cur, zero, total >> j, next);
                { double *s = cur; cur = next; next = s; }
            }
        }
        for (t = 0; t < total; t++) e += cur[t] * cur[t];
        w[b] = e;
    }
    ml_free(a, mem);
    return 1;
}

/* Linear synthesis (no rounding) of a finite segment of n samples with the whole-
 * sample symmetric extension of the format: coef in the reference layout
 * [low_N | high_N | ... | high_1], x receives n samples. scratch holds n values. */
static void synth_segment(const ml_filter_info *f, unsigned levels, const double *coef, uint32_t n,
                          double *x, double *scratch)
{
    unsigned j;
    uint32_t k;
    int i;
    memcpy(x, coef, ml_lift_low_length(n, levels) * sizeof(double));
    for (j = levels; j >= 1; j--) {
        uint32_t m = ml_lift_low_length(n, j - 1), low_len = m - m / 2;
        const double *high = coef + low_len;
        for (k = 0; k < low_len; k++) {
            double u = 0.0;
            if (f->has_update && m > 1) {
                uint32_t l = ml_reflect(2 * (int64_t)k - 1, m), r = ml_reflect(2 * (int64_t)k + 1, m);
                u = (high[(l - 1) / 2] + high[(r - 1) / 2]) / 4.0;
            }
            scratch[k] = x[k] - u;
        }
        for (k = 0; k < low_len; k++) x[2 * k] = scratch[k];
        for (k = 0; k < m / 2; k++) {
            int64_t t = 2 * (int64_t)k + 1;
            double p = 0.0;
            for (i = 0; i < f->predict_pairs; i++)
                p += f->predict_coef[i] * (scratch[ml_reflect(t - 1 - 2 * i, m) / 2] + scratch[ml_reflect(t + 1 + 2 * i, m) / 2]);
            x[t] = high[k] + p / (double)(1 << f->predict_shift);
        }
    }
}

int ml_band_weights_gop_frames(ml_filter filter, unsigned levels, uint32_t g, uint32_t seg_len,
                               double per_frame[ML_MAX_LEVELS + 1][1u << (ML_MAX_LEVELS - 1)],
                               double *scratch)
{
    const ml_filter_info *f = ml_filter_get(filter);
    const uint32_t G = 1u << levels, margin = 8;
    const uint32_t gops = seg_len ? (seg_len + G - 1) / G : 0;
    uint32_t first, n, b;
    double *coef = scratch, *x = scratch + (17u << levels), *tmp = scratch + 2 * (17u << levels);
    if (!f || levels == 0 || (g >= margin && (!seg_len || g + margin < gops))) return 0;
    /* A window of whole GOPs around this one: from the segment start (or 8 GOPs
     * before), to the segment end (or 8 GOPs after). An artificial window edge is
     * 8 GOPs away, beyond the reach of any basis function. */
    first = g >= margin ? g - margin : 0;
    n = (seg_len ? (g + margin + 1 < gops ? (g + margin + 1) * G : seg_len) : (g + margin + 1) * G) - first * G;
    for (b = 0; b <= levels; b++) {
        uint32_t k, t;
        uint32_t offset = b == 0 ? 0 : ml_lift_low_length(n, b);
        uint32_t len = b == 0 ? ml_lift_low_length(n, levels) : ml_lift_low_length(n, b - 1) / 2;
        uint32_t per = b == 0 ? 1 : G >> b, lo = (g - first) * per;
        for (k = 0; k < per; k++) {
            double e = 0.0;
            if (lo + k >= len) { per_frame[b][k] = 0.0; continue; }
            memset(coef, 0, n * sizeof(double));
            coef[offset + lo + k] = 1.0;
            synth_segment(f, levels, coef, n, x, tmp);
            for (t = 0; t < n; t++) e += x[t] * x[t];
            per_frame[b][k] = e;
        }
    }
    return 1;
}


void ml_band_weights_gop(ml_filter filter, unsigned levels, uint32_t g, uint32_t seg_len,
                         const double *interior, double w[ML_MAX_LEVELS + 1], double *scratch)
{
    double per_frame[ML_MAX_LEVELS + 1][1u << (ML_MAX_LEVELS - 1)];
    uint32_t b, k;
    if (!ml_band_weights_gop_frames(filter, levels, g, seg_len, per_frame, scratch)) {
        for (b = 0; b <= levels; b++) w[b] = interior[b];
        return;
    }
    for (b = 0; b <= levels; b++) {
        uint32_t per = b == 0 ? 1 : (1u << levels) >> b, count = 0;
        double sum = 0.0;
        for (k = 0; k < per; k++) if (per_frame[b][k] > 0.0) { sum += per_frame[b][k]; count++; }
        w[b] = count ? sum / count : interior[b];
    }
}
