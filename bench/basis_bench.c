/* basis_bench: cost of the basis mode's transform modules (lib/src/basis_pca.h,
 * basis_transform.h) on a real sequence.
 *
 *   basis_bench IN [--topology OBJ] [--vertices V] [--segments 128,256] [--k 8,16,32,64]
 *
 * 1. Analysis at V vertices (the sequence tiled with offset copies, frames
 *    ping-pong, as bench/basis_probe --timing): mean, covariance (all vertices and
 *    every 2nd / 4th / 8th), eigen-decomposition (all 3S pairs), closed-loop
 *    coefficients of 32 vectors; seconds.
 * 2. Subsampled covariance quality on the sequence itself (not tiled; its first
 *    min(F, 256) frames): the energy the top k vectors leave, from the full
 *    covariance, for bases from every m-th vertex, relative to the full basis.
 * 3. Reconstruction throughput, S = 128 of the sequence itself, each path (the
 *    output is checked against the reference), M vertex-frames/s and as a fraction
 *    of a memcpy of the output in the same process (medians). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "seq_reader.h"
#include "grid.h"
#include "basis_pca.h"
#include "basis_transform.h"
#include "quantizer.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) { fprintf(stderr, "out of memory\n"); exit(1); }
    return p;
}

static uint32_t V0, F0;
static int32_t *grid0;   /* F0 x V0 x 3 */

/* Vt vertices, S frames: copy c of vertex v, frame ping-pong with phase 7c, offset 37c. */
static int32_t *tiled(uint32_t Vt, uint32_t S)
{
    int32_t *f = xmalloc((size_t)Vt * S * 3 * sizeof(int32_t));
    const uint32_t period = F0 > 1 ? 2 * F0 - 2 : 1;
    uint32_t t, u, a;
    for (t = 0; t < S; t++)
        for (u = 0; u < Vt; u++) {
            const uint32_t v = u % V0, c = u / V0, ph = (t + 7 * c) % period, src = ph < F0 ? ph : period - ph;
            for (a = 0; a < 3; a++) f[((size_t)t * Vt + u) * 3 + a] = grid0[((size_t)src * V0 + v) * 3 + a] + 37 * (int32_t)c;
        }
    return f;
}

static int cmp_d(const void *x, const void *y)
{
    const double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

/* Builds a basis of k vectors at 12 bits from the segment. */
static void make_basis(const ml_allocator *al, const int32_t *fr, uint32_t V, uint32_t S, uint32_t k, ml_basis *b)
{
    const uint32_t n = 3 * S;
    int32_t *mean = xmalloc(n * sizeof(int32_t)), *beta = xmalloc((size_t)k * n * sizeof(int32_t));
    double *C = xmalloc((size_t)n * n * sizeof(double)), *vec = xmalloc((size_t)k * n * sizeof(double)), *val = xmalloc(k * sizeof(double));
    uint8_t *bits = xmalloc(k), *exps = xmalloc(k);
    uint32_t j;
    ml_basis_mean(fr, V, S, mean);
    ml_basis_covariance(al, fr, V, S, mean, 1, C);
    if (ml_basis_eigen(al, C, n, k, vec, val) != ML_OK) { fprintf(stderr, "eigen failed\n"); exit(1); }
    for (j = 0; j < k; j++) { bits[j] = 12; exps[j] = (uint8_t)ml_basis_quantize_vector(vec + (size_t)j * n, n, 12, beta + (size_t)j * n); }
    if (ml_basis_init(b, al, S, k, mean, beta, bits, exps) != ML_OK) { fprintf(stderr, "basis init failed\n"); exit(1); }
    free(mean); free(beta); free(C); free(vec); free(val); free(bits); free(exps);
}

int main(int argc, char **argv)
{
    const char *in = NULL, *topo = NULL;
    uint32_t Vt = 100000, Slist[4] = { 128, 256 }, ns = 2, klist[8] = { 8, 16, 32, 64 }, nk = 4, i, t;
    ml_allocator al = ml_allocator_resolve(NULL);
    seq_reader *rd;
    char err[512];
    float *seq;
    uint32_t cap = 64;
    for (i = 1; i < (uint32_t)argc; i++) {
        if (!strcmp(argv[i], "--topology") && i + 1 < (uint32_t)argc) topo = argv[++i];
        else if (!strcmp(argv[i], "--vertices") && i + 1 < (uint32_t)argc) Vt = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--segments") && i + 1 < (uint32_t)argc) {
            char *p = argv[++i];
            for (ns = 0; *p && ns < 4;) { Slist[ns++] = (uint32_t)strtoul(p, &p, 10); if (*p == ',') p++; else break; }
        } else if (!strcmp(argv[i], "--k") && i + 1 < (uint32_t)argc) {
            char *p = argv[++i];
            for (nk = 0; *p && nk < 8;) { klist[nk++] = (uint32_t)strtoul(p, &p, 10); if (*p == ',') p++; else break; }
        } else if (!in) in = argv[i];
    }
    if (!in) { fprintf(stderr, "usage: basis_bench IN [--topology OBJ] [--vertices V] [--segments S,..] [--k K,..]\n"); return 2; }
    if (seq_reader_open(in, topo, 0, &rd, err, sizeof err) != 0) { fprintf(stderr, "%s\n", err); return 1; }
    V0 = seq_reader_vertex_count(rd);
    seq = xmalloc((size_t)cap * V0 * 3 * sizeof(float));
    for (F0 = 0;;) {
        int got;
        if (F0 == cap) { cap *= 2; seq = realloc(seq, (size_t)cap * V0 * 3 * sizeof(float)); if (!seq) return 1; }
        got = seq_reader_next(rd, seq + (size_t)F0 * V0 * 3, err, sizeof err);
        if (got < 0) { fprintf(stderr, "%s\n", err); return 1; }
        if (!got) break;
        F0++;
    }
    seq_reader_close(rd);
    {
        ml_grid g;
        float mn[3], mx[3];
        ml_bounds_of(seq, V0, mn, mx);
        ml_grid_from_bounds(&g, 16, mn, mx);
        grid0 = xmalloc((size_t)F0 * V0 * 3 * sizeof(int32_t));
        for (t = 0; t < F0; t++)
            if (!ml_grid_quantize(&g, seq + (size_t)t * V0 * 3, V0, grid0 + (size_t)t * V0 * 3)) { fprintf(stderr, "grid\n"); return 1; }
    }
    printf("%s: %u vertices, %u frames\n\n", in, V0, F0);

    /* 1. analysis at Vt */
    printf("## Analysis, V = %u (tiled), seconds\n\n| S | n | mean | covariance | cov. every 2nd | every 4th | every 8th | eigen (QL, all n) | coefficients k = 32 closed loop |\n|---|---|---|---|---|---|---|---|---|\n", Vt);
    for (i = 0; i < ns; i++) {
        const uint32_t S = Slist[i], n = 3 * S;
        int32_t *fr = tiled(Vt, S), *mean = xmalloc(n * sizeof(int32_t)), *beta = xmalloc((size_t)32 * n * sizeof(int32_t)), *q;
        double *C = xmalloc((size_t)n * n * sizeof(double)), *vec = xmalloc((size_t)n * n * sizeof(double)), *val = xmalloc(n * sizeof(double));
        double tm, tc[4], te, tq;
        uint8_t bits[32], exps[32];
        ml_basis_quant qz[32];
        ml_basis b;
        uint32_t m, j;
        tm = now(); ml_basis_mean(fr, Vt, S, mean); tm = now() - tm;
        for (m = 0; m < 4; m++) {
            tc[m] = now();
            ml_basis_covariance(&al, fr, Vt, S, mean, 1u << m, C);
            tc[m] = now() - tc[m];
        }
        ml_basis_covariance(&al, fr, Vt, S, mean, 1, C);
        te = now();
        if (ml_basis_eigen(&al, C, n, n, vec, val) != ML_OK) { fprintf(stderr, "eigen failed\n"); return 1; }
        te = now() - te;
        for (j = 0; j < 32; j++) {
            bits[j] = 12; exps[j] = (uint8_t)ml_basis_quantize_vector(vec + (size_t)j * n, n, 12, beta + (size_t)j * n);
            qz[j].step = 4; qz[j].rounding = (4 * 6) >> 4; qz[j].offset = ml_dequant_offset(4, 2);
        }
        ml_basis_init(&b, &al, S, 32, mean, beta, bits, exps);
        q = xmalloc((size_t)32 * Vt * sizeof(int32_t));
        tq = now(); ml_basis_coefficients(&al, &b, fr, Vt, 32, qz, q); tq = now() - tq;
        printf("| %u | %u | %.3f | %.2f | %.2f | %.2f | %.2f | %.3f | %.2f |\n", S, n, tm, tc[0], tc[1], tc[2], tc[3], te, tq);
        fflush(stdout);
        ml_basis_free(&b, &al);
        free(fr); free(mean); free(beta); free(C); free(vec); free(val); free(q);
    }

    /* 2. subsample quality on the sequence itself */
    {
        const uint32_t S = F0 < 256 ? F0 : 256, n = 3 * S, ks[3] = { 16, 32, 64 };
        int32_t *mean = xmalloc(n * sizeof(int32_t));
        double *Cf = xmalloc((size_t)n * n * sizeof(double)), *C = xmalloc((size_t)n * n * sizeof(double));
        double *vec = xmalloc((size_t)64 * n * sizeof(double)), *val = xmalloc(64 * sizeof(double)), *y = xmalloc(n * sizeof(double));
        double trace = 0, full[3] = { 0, 0, 0 };
        uint32_t m, j, l, c;
        ml_basis_mean(grid0, V0, S, mean);   /* frames 0..S-1 of the sequence, frame-major */
        ml_basis_covariance(&al, grid0, V0, S, mean, 1, Cf);
        for (l = 0; l < n; l++) trace += Cf[(size_t)l * n + l];
        printf("\n## Subsampled covariance, the sequence itself (V = %u, S = %u): energy left by the top k vectors, relative to the full covariance's basis\n\n| vertices used | k = 16 | k = 32 | k = 64 |\n|---|---|---|---|\n", V0, S);
        for (m = 1; m <= 16; m *= 2) {
            double left[3];
            const uint32_t kk = 64 < n ? 64 : n;
            memcpy(C, Cf, (size_t)n * n * sizeof(double));
            if (m > 1) ml_basis_covariance(&al, grid0, V0, S, mean, m, C);
            if (ml_basis_eigen(&al, C, n, kk, vec, val) != ML_OK) return 1;
            for (c = 0; c < 3; c++) {
                double cap_e = 0;
                for (j = 0; j < ks[c] && j < kk; j++) {
                    const double *u = vec + (size_t)j * n;
                    double e = 0;
                    for (l = 0; l < n; l++) {
                        const double *row = Cf + (size_t)l * n;
                        double s = 0;
                        uint32_t r;
                        for (r = 0; r < n; r++) s += row[r] * u[r];
                        y[l] = s;
                    }
                    for (l = 0; l < n; l++) e += u[l] * y[l];
                    cap_e += e;
                }
                left[c] = trace - cap_e;
                if (m == 1) full[c] = left[c];
            }
            printf("| every %u%s | %.4f | %.4f | %.4f |\n", m, m == 1 ? " (all)" : "", left[0] / full[0], left[1] / full[1], left[2] / full[2]);
        }
        printf("\n(energy left by the full basis, fraction of the total: k=16 %.2e, k=32 %.2e, k=64 %.2e)\n", full[0] / trace, full[1] / trace, full[2] / trace);
        free(mean); free(Cf); free(C); free(vec); free(val); free(y);
    }

    /* 3. reconstruction throughput */
    {
        const uint32_t S = F0 < 128 ? F0 : 128, V = V0, kmax = 3 * S;
        const size_t out_n = (size_t)S * V * 3;
        int32_t *out = xmalloc(out_n * sizeof(int32_t)), *ref = xmalloc(out_n * sizeof(int32_t)), *cpy = xmalloc(out_n * sizeof(int32_t));
        double tmc[9], mc;
        uint32_t c, r;
        for (r = 0; r < 9; r++) {
            tmc[r] = now();
            memcpy(cpy, grid0, out_n * sizeof(int32_t) < (size_t)F0 * V0 * 3 * sizeof(int32_t) ? out_n * sizeof(int32_t) : (size_t)F0 * V0 * 3 * sizeof(int32_t));
            tmc[r] = now() - tmc[r];
        }
        qsort(tmc, 9, sizeof(double), cmp_d);
        mc = (double)S * V / tmc[4] / 1e6;
        printf("\n## Reconstruction, V = %u, S = %u, all frames of the segment (int32 grid out), M vertex-frames/s (fraction of memcpy of the output: %.0f M vertex-frames/s), medians of 7\n\n", V, S, mc);
        printf("| k | path chosen (bound, log2) | reference (scalar) | 64-bit blocks | double blocks | 32-bit blocks |\n|---|---|---|---|---|---|\n");
        for (c = 0; c < nk; c++) {
            const uint32_t k = klist[c] < kmax ? klist[c] : kmax;
            ml_basis b;
            ml_basis_quant qz[64];
            ml_basis_plan p;
            int32_t *q = xmalloc((size_t)k * V * sizeof(int32_t));
            double tp[4];
            int path, chosen;
            uint32_t j, v;
            make_basis(&al, grid0, V, S, k, &b);
            for (j = 0; j < k && j < 64; j++) { qz[j].step = 4; qz[j].rounding = 1; qz[j].offset = ml_dequant_offset(4, 2); }
            ml_basis_coefficients(&al, &b, grid0, V, k, qz, q);
            for (j = 0; j < k; j++)
                for (v = 0; v < V; v++) q[(size_t)j * V + v] = ml_dequantize(q[(size_t)j * V + v], 4, qz[j].offset);
            ml_basis_plan_init_all_paths(&p, &al, &b, q, V, V);
            chosen = p.path;
            for (path = -1; path <= 2; path++) {
                double ts[7];
                for (r = 0; r < 7; r++) {
                    ts[r] = now();
                    if (path < 0) ml_basis_reconstruct_reference(&b, q, V, V, 0, S, ref);
                    else { p.path = path; ml_basis_reconstruct(&p, 0, S, out); }
                    ts[r] = now() - ts[r];
                }
                qsort(ts, 7, sizeof(double), cmp_d);
                tp[path + 1] = (double)S * V / ts[3] / 1e6;
                if (path >= 0 && path <= chosen && memcmp(out, ref, out_n * sizeof(int32_t)) != 0) { fprintf(stderr, "path %d differs\n", path); return 1; }
            }
            printf("| %u | %s (%.1f) | %.1f (%.4f) | %.1f (%.4f) | %.1f (%.4f)%s | %.1f (%.4f)%s |\n", k,
                   chosen == 2 ? "32-bit" : chosen == 1 ? "double" : "64-bit", log2((double)p.bound),
                   tp[0], tp[0] / mc, tp[1], tp[1] / mc, tp[2], tp[2] / mc, chosen < 1 ? " (not exact here)" : "",
                   tp[3], tp[3] / mc, chosen < 2 ? " (not exact here)" : "");
            fflush(stdout);
            ml_basis_plan_free(&p, &al);
            ml_basis_free(&b, &al);
            free(q);
        }
        free(out); free(ref); free(cpy);
    }
    free(seq); free(grid0);
    return 0;
}
