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
