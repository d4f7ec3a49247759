/* alloc_models: how well the bit allocation's rate and distortion models match the
 * real coder, per subband, on a real sequence.
 *
 *   alloc_models IN [--topology OBJ] [--filter n,m] [--levels N]
 *
 * Transforms the whole sequence as one segment (whole-signal reference lifting on
 * the grid integers), and for every band and a ladder of steps compares, summed
 * over GOPs and axes:
 *   - the real coded size: the subband's arrays coded with the coefficient coder as
 *     the GOP coder does (fresh models per GOP, differences along the vertex index
 *     for the low band),
 *   - the allocation's estimate: zero-order entropy of the quantized symbols plus
 *     sign bits (rd_curve.c),
 *   - the generalized Gaussian model of the paper: the shape and scale fitted to the
 *     subband by the moment ratio E|x|^2 / E(x^2), rate as the entropy of the model's
 *     quantizer bins and distortion integrated over them,
 * and the real distortion against the estimate (exact by construction) and the
 * model's. Prints one table per band. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "meshlift.h"
#include "seq_reader.h"
#include "lifting.h"
#include "grid.h"
#include "quantizer.h"
#include "coef_coder.h"
#include "range_coder.h"
#include "rd_curve.h"
#include "memory.h"

/* ---- generalized Gaussian model: p(x) ~ exp(-(|x|/a)^b) ---- */

static double ggd_ratio(double b) { return exp(2.0 * lgamma(2.0 / b) - lgamma(1.0 / b) - lgamma(3.0 / b)); }

/* Fits the shape b by bisection on (E|x|)^2 / E x^2 (increasing in b), and the scale. */
static void ggd_fit(double mean_abs, double mean_sq, double *shape, double *scale)
{
    double target = mean_sq > 0 ? mean_abs * mean_abs / mean_sq : 0.5, lo = 0.05, hi = 4.0;
    int i;
    for (i = 0; i < 60; i++) {
        double mid = 0.5 * (lo + hi);
        if (ggd_ratio(mid) < target) lo = mid; else hi = mid;
    }
    *shape = 0.5 * (lo + hi);
    *scale = sqrt(mean_sq * exp(lgamma(1.0 / *shape) - lgamma(3.0 / *shape)));
}

/* Model bits per sample (entropy of the dead-zone bins plus sign) and squared error
 * per sample. Integrated in u = (|x|/a)^b, where the mass of |x| is a Gamma(1/b)
 * density: heavy-tailed fits (b ~ 0.1-0.5) have a tiny scale a and mass out to
 * a * 40^(1/b), which a grid in x would miss. */
static void ggd_rd(double b, double a, double step, double rounding, double offset, double *bits, double *sse)
{
    const double k = 1.0 / b, umax = 3.0 * k + 60.0;
    const int n = 40000;
    const double du = umax / n, lg = lgamma(k);
    double h = 0.0, d = 0.0, pbin = 0.0, total = 0.0;
    long cur = 0;
    int i;
    for (i = 0; i < n; i++) {
        double u = (i + 0.5) * du, x = a * pow(u, k);
        double p = exp(-u + (k - 1.0) * log(u) - lg) * du;   /* mass of |x| in this slice */
        double qd = floor((x + rounding) / step);
        long q = qd > 1e15 ? (long)1e15 : (long)qd;
        double r = q ? q * step + offset : 0.0;
        if (q != cur) {
            if (pbin > 0) h -= pbin * log2(cur ? pbin / 2.0 : pbin);
            pbin = 0.0;
            cur = q;
        }
        pbin += p;
        total += p;
        d += p * (x - r) * (x - r);
    }
    if (pbin > 0) h -= pbin * log2(cur ? pbin / 2.0 : pbin);
    (void)total;
    *bits = h;
    *sse = d;
}

static int parse_filter(const char *s, ml_filter *f)
{
    static const char *names[] = { "2,0", "2,2", "4,2", "6,2" };
    int i;
    for (i = 0; i < 4; i++) if (!strcmp(s, names[i])) { *f = (ml_filter)i; return 1; }
    return 0;
}

int main(int argc, char **argv)
{
    const char *in = NULL, *topo = NULL;
    ml_filter filter = ML_FILTER_4_2;
    unsigned levels = 4;
    seq_reader *r;
    char err[512];
    uint32_t V, F = 0, cap = 64, t, k;
    float *seq;
    int32_t *grid, *coef, *scratch, *sig;
    ml_grid g;
    float mn[3], mx[3];
    const ml_filter_info *fi;
    const ml_allocator alloc = ml_allocator_resolve(NULL);
    static float table[ML_COST_TABLE_SIZE];
    int i;
    ml_coef_cost_table_init(table);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--topology") && i + 1 < argc) topo = argv[++i];
        else if (!strcmp(argv[i], "--filter") && i + 1 < argc) { if (!parse_filter(argv[++i], &filter)) return 2; }
        else if (!strcmp(argv[i], "--levels") && i + 1 < argc) levels = (unsigned)atoi(argv[++i]);
        else if (!in) in = argv[i];
        else { fprintf(stderr, "usage: alloc_models IN [--topology OBJ] [--filter n,m] [--levels N]\n"); return 2; }
    }
    if (!in || levels < 1 || levels > 8) { fprintf(stderr, "usage: alloc_models IN [--topology OBJ] [--filter n,m] [--levels 1..8]\n"); return 2; }
    if (seq_reader_open(in, topo, SEQ_READER_FACES_OPTIONAL, &r, err, sizeof(err)) != 0) { fprintf(stderr, "%s\n", err); return 1; }
    V = seq_reader_vertex_count(r);
    seq = (float *)malloc((size_t)cap * V * 3 * sizeof(float));
    for (;;) {
        int res;
        if (F == cap) { cap *= 2; seq = (float *)realloc(seq, (size_t)cap * V * 3 * sizeof(float)); }
        res = seq_reader_next(r, seq + (size_t)F * V * 3, err, sizeof(err));
        if (res < 0) { fprintf(stderr, "%s\n", err); return 1; }
        if (res == 0) break;
        F++;
    }
    seq_reader_close(r);
    ml_bounds_of(seq, V, mn, mx);
    ml_grid_from_bounds(&g, 16, mn, mx);
    grid = (int32_t *)malloc((size_t)F * V * 3 * sizeof(int32_t));
    coef = (int32_t *)malloc((size_t)F * V * 3 * sizeof(int32_t));
    sig = (int32_t *)malloc(F * sizeof(int32_t) * 2 + 8);
    scratch = (int32_t *)malloc(F * sizeof(int32_t) * 2 + 8);
    for (t = 0; t < F; t++) ml_grid_quantize(&g, seq + (size_t)t * V * 3, V, grid + (size_t)t * V * 3);
    fi = ml_filter_get(filter);
    /* coef[t][c]: coefficient at layout position t of coordinate c */
    for (k = 0; k < V * 3; k++) {
        int32_t *out = scratch + F;
        for (t = 0; t < F; t++) sig[t] = grid[(size_t)t * V * 3 + k];
        ml_lift_forward_reference(fi, levels, sig, F, out, scratch);
        for (t = 0; t < F; t++) coef[(size_t)t * V * 3 + k] = out[t];
    }
    printf("%s: %u vertices, %u frames, filter [%s], %u levels; sums over GOPs of %u frames and axes\n",
           in, V, F, argv[0] ? (filter == 0 ? "2,0" : filter == 1 ? "2,2" : filter == 2 ? "4,2" : "6,2") : "", levels, 1u << levels);
    {
        const uint32_t G = 1u << levels, ngop = (F + G - 1) / G;
        uint32_t ladder[ML_RD_STEPS], nl = ml_rd_ladder(ladder), band;
        uint32_t *mag = (uint32_t *)malloc((size_t)G * V * sizeof(uint32_t)), *val = (uint32_t *)malloc((size_t)G * V * 2 * sizeof(uint32_t)), *cnt = val + (size_t)G * V;
        int32_t *arr = (int32_t *)malloc((size_t)V * sizeof(int32_t));
        for (band = 0; band <= levels; band++) {
            uint32_t li;
            uint32_t len_j = ml_lift_low_length(F, band == 0 ? levels : band);
            uint32_t nd = band == 0 ? len_j : ml_lift_low_length(F, band - 1) / 2;
            uint32_t per = band == 0 ? 1 : G >> band;
            printf("\n%s: %u coefficient frames\n", band == 0 ? "LF" : "HF", nd);
            if (band) printf("  (level %u)\n", band);
            printf("  %8s %12s %12s %12s %8s %8s %12s %12s\n", "step", "real bits", "estimate", "GGD model", "est/real", "GGD/real", "real SSE", "GGD SSE");
            for (li = 0; li < nl; li += 4) {
                const uint32_t s = ladder[li];
                const uint32_t rounding = band == 0 ? s / 2 : (s == 1 ? 0 : (uint32_t)(((uint64_t)s * ML_HIGH_ROUNDING_16) >> 4));
                const uint32_t offset = band == 0 || s == 1 ? 0 : ml_dequant_offset(s, ML_HIGH_BIAS_16);
                double real_bits = 0, est_bits = 0, ggd_bits = 0, real_sse = 0, ggd_sse = 0;
                uint32_t gi, a;
                for (gi = 0; gi < ngop; gi++) {
                    uint32_t first = gi * per, last = first + per > nd ? nd : first + per;
                    if (first >= last) continue;
                    for (a = 0; a < 3; a++) {
                        ml_buffer out;
                        ml_range_encoder e;
                        ml_coef_model model;
                        ml_rd_curve curve;
                        ml_magnitudes m;
                        size_t n = 0;
                        double sa = 0, sq = 0, shape, scale, mb, md;
                        uint32_t kk, v, pos;
                        ml_buffer_init(&out, &alloc);
                        ml_coef_model_init(&model);
                        ml_renc_init(&e, &out);
                        for (kk = first; kk < last; kk++) {
                            pos = band == 0 ? kk : len_j + kk;
                            {
                                int32_t prev = 0;
                                for (v = 0; v < V; v++) {
                                    int32_t c = coef[(size_t)pos * V * 3 + 3 * v + a];
                                    int32_t q = ml_quantize(c, s, rounding);
                                    int32_t rr = ml_dequantize(q, s, offset);
                                    real_sse += (double)(c - rr) * (double)(c - rr);
                                    arr[v] = band == 0 ? q - prev : q;
                                    prev = q;
                                    mag[n++] = (uint32_t)(c < 0 ? -c : c);
                                    sa += fabs((double)c); sq += (double)c * c;
                                }
                            }
                            ml_coef_encode(&e, &model, arr, 1, V);
                        }
                        ml_renc_flush(&e);
                        real_bits += 8.0 * out.size;
                        ml_buffer_free(&out);
                        {
                            /* the allocation's own curve of this subband, exact at every step */
                            const int32_t *arrays[128];
                            int32_t *scr = (int32_t *)malloc(V * sizeof(int32_t));
                            ml_rd_source src;
                            uint32_t kq, top = 0;
                            for (kq = first; kq < last; kq++)
                                arrays[kq - first] = coef + (size_t)(band == 0 ? kq : len_j + kq) * V * 3 + a;
                            for (v = 0; v < n; v++) if (mag[v] > top) top = mag[v];
                            memset(&src, 0, sizeof(src));
                            src.n_sorted = 1;
                            src.arrays = arrays; src.stride = 3; src.n_arrays = last - first; src.len = V;
                            src.low_band = band == 0; src.scratch = scr; src.top = top; src.cost_table = table;
                            ml_magnitudes_build(&m, mag, n, val, cnt);
                            src.sorted = &m;
                            ml_rd_curve_build(&curve, &src, &m, 1);
                            free(scr);
                        }
                        est_bits += curve.bits[li];
                        ggd_fit(sa / n, sq / n, &shape, &scale);
                        if (scale > 0) {
                            ggd_rd(shape, scale, s, rounding, offset, &mb, &md);
                            ggd_bits += mb * n; ggd_sse += md * n;
                        }
                    }
                }
                printf("  %8u %12.0f %12.0f %12.0f %8.3f %8.3f %12.4g %12.4g\n", s, real_bits, est_bits, ggd_bits,
                       real_bits > 0 ? est_bits / real_bits : 0, real_bits > 0 ? ggd_bits / real_bits : 0, real_sse, ggd_sse);
                if (real_bits < 8.0 * 5 * ngop * 3 + 1 && li > 0) break;  /* only flush bytes left */
            }
        }
        free(mag); free(val); free(arr);
    }
    free(seq); free(grid); free(coef); free(sig); free(scratch);
    return 0;
}
