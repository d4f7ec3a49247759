/* pred_probe: what a frame-major layout would buy the spatial prediction (a prototype
 * for an interface change of ml_gop_decode; the format is not changed).
 *
 *   pred_probe IN.mlf [--repeat R]
 *
 * Today ml_gop_decode reconstructs one coefficient frame at a time (its three axes in
 * one pass over the vertices; the chain from one vertex to the next is serial). All
 * the coefficient frames of a GOP share the mesh, so the prediction can run over
 * every array of the GOP at once: with the residuals laid out vertex-major
 * (T[v][lane], lane = frame * 3 + axis, 3 * frames of the GOP lanes, which the range
 * decoder can write directly with a stride), each vertex is one loop over the lanes
 * that compilers vectorise, in 32-bit arithmetic (exact while every value is below
 * 2^14 in magnitude, which is checked per vertex: past it, that vertex and the rest
 * of the GOP go through the 64-bit path). It needs a scratch buffer of 4 * lanes * V
 * bytes, which ml_gop_decode cannot allocate today.
 *
 * Takes the prediction residuals of every GOP of IN.mlf and the stream's adjacency,
 * and times, in this process (thread CPU time, medians of R runs, default 9):
 *   frame   the library's algorithm (a copy of undo_prediction3: frame by frame),
 *   lanes   the vertex-major one, including the transposes in and out,
 * checks both give the same values, and prints ns per value and the speed-up. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "meshlift.h"
#include "bytes.h"
#include "coef_coder.h"
#include "connectivity.h"
#include "gop_codec.h"
#include "header.h"
#include "memory.h"
#include "mesh_adjacency.h"
#include "range_coder.h"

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

typedef struct gop { uint32_t frames; int32_t *res; } gop;   /* res: frames * 3V, frame-major [f][v][3] */

static const uint64_t slot_masks[5][4] = {
    { 0, 0, 0, 0 },
    { ~(uint64_t)0, 0, 0, 0 },
    { ~(uint64_t)0, ~(uint64_t)0, 0, 0 },
    { ~(uint64_t)0, ~(uint64_t)0, ~(uint64_t)0, 0 },
    { ~(uint64_t)0, ~(uint64_t)0, ~(uint64_t)0, ~(uint64_t)0 },
};

/* A copy of gop_codec.c's undo_prediction3 (limit check left out: no value here
 * passes it). */
static void frame_pass(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain)
{
    const uint32_t *start = adj->start, *nb = adj->earlier;
    const uint64_t round = 32768u + ((uint64_t)1 << 62);
    const int64_t big = (int64_t)1 << 46;
    int64_t q0 = 0, q1 = 0, q2 = 0;
    uint32_t v, s = start[0];
    for (v = 0; v < V; v++) {
        const uint32_t e = start[v + 1], n = e - s;
        int32_t *xv = x + 3 * (size_t)v;
        const uint32_t prev = n - 1 < 5 && nb[e - 1] + 1 == v;
        const uint32_t others = n - prev;
        if (n - 1 < 5 && others <= 4) {
            const uint64_t R = ml_predict_reciprocal[n];
            const uint64_t pm = prev ? ~(uint64_t)0 : 0;
            const uint32_t *l = nb + s;
            const int32_t *n0 = x + 3 * (size_t)l[0], *n1 = x + 3 * (size_t)l[1];
            const int32_t *n2 = x + 3 * (size_t)l[2], *n3 = x + 3 * (size_t)l[3];
            const uint64_t *mk = slot_masks[others];
            const uint64_t m0 = mk[0], m1 = mk[1], m2 = mk[2], m3 = mk[3];
#define OTHERS(a) (((uint64_t)(int64_t)n0[a] & m0) + ((uint64_t)(int64_t)n1[a] & m1) + \
                   ((uint64_t)(int64_t)n2[a] & m2) + ((uint64_t)(int64_t)n3[a] & m3))
            const uint64_t s0 = OTHERS(0), s1 = OTHERS(1), s2 = OTHERS(2);
#undef OTHERS
            q0 = xv[0] + ((int64_t)((((s0 + ((uint64_t)q0 & pm)) * R) + round) >> 16) - big);
            q1 = xv[1] + ((int64_t)((((s1 + ((uint64_t)q1 & pm)) * R) + round) >> 16) - big);
            q2 = xv[2] + ((int64_t)((((s2 + ((uint64_t)q2 & pm)) * R) + round) >> 16) - big);
        } else {
            q0 = (int64_t)xv[0] + ml_predict(adj, x + 0, 3, v, chain);
            q1 = (int64_t)xv[1] + ml_predict(adj, x + 1, 3, v, chain);
            q2 = (int64_t)xv[2] + ml_predict(adj, x + 2, 3, v, chain);
        }
        xv[0] = (int32_t)q0;
        xv[1] = (int32_t)q1;
        xv[2] = (int32_t)q2;
        s = e;
    }
}

#define MAXL 768   /* lanes: 3 * 256 frames */

/* Vertex-major: T[v * L + lane]; lanes 0..2 are the low band (chain rule). In place:
 * row v holds residuals until it is reconstructed. */
static unsigned long exact_gops;
static void lanes_pass(const ml_adjacency *adj, int32_t *T, uint32_t V, uint32_t L)
{
    const uint32_t *start = adj->start, *nb = adj->earlier;
    uint32_t v, s = start[0], l;
    int exact = 0;   /* 1: a value reached 2^14, the rest in 64 bits */
    for (v = 0; v < V; v++) {
        const uint32_t e = start[v + 1], n = e - s;
        int32_t *row = T + (size_t)v * L;
        const uint32_t prev = n - 1 < 5 && nb[e - 1] + 1 == v;
        const uint32_t others = n - prev;
        if (!exact && n - 1 < 5 && others <= 4) {
            /* unused slots point at this row (residuals, masked off) */
            const uint32_t *ls = nb + s;
            const int32_t *r0 = T + (size_t)(others > 0 ? ls[0] : v) * L, *r1 = T + (size_t)(others > 1 ? ls[1] : v) * L;
            const int32_t *r2 = T + (size_t)(others > 2 ? ls[2] : v) * L, *r3 = T + (size_t)(others > 3 ? ls[3] : v) * L;
            const int32_t *rp = T + (size_t)(prev ? v - 1 : v) * L;
            const uint32_t m0 = others > 0 ? ~0u : 0, m1 = others > 1 ? ~0u : 0, m2 = others > 2 ? ~0u : 0;
            const uint32_t m3 = others > 3 ? ~0u : 0, mp = prev ? ~0u : 0;
            const uint32_t R = ml_predict_reciprocal[n];
            uint32_t bad = 0;
            int32_t tmp[MAXL];
            for (l = 0; l < L; l++) {
                const uint32_t S = ((uint32_t)r0[l] & m0) + ((uint32_t)r1[l] & m1) + ((uint32_t)r2[l] & m2) +
                                   ((uint32_t)r3[l] & m3) + ((uint32_t)rp[l] & mp);
                /* floor((S R + 2^15) / 2^16), S R + 2^15 in (-2^31, 2^31) */
                const uint32_t p = ((S * R + 32768u + 0x80000000u) >> 16) - 0x8000u;
                const uint32_t q = (uint32_t)row[l] + p;
                bad |= (q + 0x4000u) | ((uint32_t)row[l] + 0x4000u);
                tmp[l] = (int32_t)((q + 0x4000u) & 0x7FFFu) - 0x4000;
            }
            if ((bad >> 15) == 0) {
                memcpy(row, tmp, L * sizeof(int32_t));
                s = e;
                continue;
            }
            exact = 1;
            exact_gops++;
        }
        /* 64-bit: ml_predict per lane (lanes 0..2 with the chain rule) */
        for (l = 0; l < L; l++) row[l] = (int32_t)((int64_t)row[l] + ml_predict(adj, T + l, L, v, l < 3));
        s = e;
    }
}

int main(int argc, char **argv)
{
    const char *in = NULL;
    int repeat = 9, i;
    FILE *f;
    unsigned char *data;
    size_t size = 0, cap = 1 << 20, pos, values = 0;
    ml_stream_info info;
    uint32_t head_flags = 0, V = 0, G = 0, K = 0, seg_gop = 0, ngop = 0, k;
    gop gops[4096];
    ml_adjacency adj;
    int have_adj = 0;
    ml_allocator al = ml_allocator_resolve(NULL);
    double *tf, *tl, tsum_pass = 0;
    int32_t *work, *T;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
        else if (argv[i][0] != '-' && !in) in = argv[i];
        else { fprintf(stderr, "usage: pred_probe IN.mlf [--repeat R]\n"); return 2; }
    }
    if (repeat < 1) repeat = 1;
    if (!in || !(f = fopen(in, "rb"))) { fprintf(stderr, "pred_probe: cannot open input\n"); return 1; }
    data = (unsigned char *)malloc(cap);
    for (;;) {
        size_t n;
        if (size == cap) data = (unsigned char *)realloc(data, cap *= 2);
        n = fread(data + size, 1, cap - size, f);
        if (!n) break;
        size += n;
    }
    fclose(f);
    memset(&info, 0, sizeof(info));
    for (pos = 8; pos + 12 <= size && ngop < 4096;) {
        const uint32_t len = ml_get_u32(data + pos);
        const unsigned char *type = data + pos + 4, *p = data + pos + 8;
        if (!memcmp(type, "HEAD", 4)) {
            if (ml_header_parse_flags(p, len, &info, &head_flags) != ML_OK) return 1;
            V = info.vertex_count; G = 1u << info.levels; K = info.segment_gops;
        } else if (!memcmp(type, "CONN", 4)) {
            ml_conn_decoded cd;
            uint32_t *tri = (uint32_t *)malloc(sizeof(uint32_t) * 3 * ((size_t)info.triangle_count + 1));
            if (ml_conn_decode_full(p, len, V, info.triangle_count, head_flags, tri, &cd, &al) != ML_OK) return 1;
            if (!ml_adjacency_build(&adj, &al, V, cd.coded_tri ? cd.coded_tri : tri, info.triangle_count)) return 1;
            have_adj = 1;
            ml_conn_decoded_free(&cd, &al);
            free(tri);
        } else if (!memcmp(type, "GOPD", 4)) {
            ml_gop_header h;
            ml_gop_layout lay;
            ml_coef_model model[ML_MAX_LEVELS + 1][3];
            ml_range_decoder r;
            uint32_t off, b, a, j, c, seg_len = 0, nf = 0, fr;
            if (ml_gop_parse_header(p, len, info.levels, &h, &off) != ML_OK) return 1;
            if (h.flags & ML_GOP_LAST_OF_SEGMENT) seg_len = seg_gop * G + h.frame_count;
            ml_gop_layout_of(info.levels, seg_gop, seg_len, &lay);
            seg_gop = (h.flags & ML_GOP_LAST_OF_SEGMENT) || (K && seg_gop + 1 == K) ? 0 : seg_gop + 1;
            for (j = 0; j <= info.levels; j++) nf += j == 0 ? 1 : lay.high_count[band_at(info.levels, j)];
            gops[ngop].frames = nf;
            gops[ngop].res = (int32_t *)malloc(sizeof(int32_t) * 3 * (size_t)nf * V);
            for (b = 0; b <= info.levels; b++)
                for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
            ml_rdec_init(&r, p + off, len - off);
            for (j = 0, fr = 0; j <= info.levels; j++) {
                b = band_at(info.levels, j);
                for (c = 0; c < (j == 0 ? 1 : lay.high_count[b]); c++, fr++)
                    for (a = 0; a < 3; a++)
                        if (!ml_coef_decode(&r, &model[b][a], gops[ngop].res + (size_t)fr * 3 * V + a, 3, V)) return 1;
            }
            values += 3 * (size_t)nf * V;
            ngop++;
        }
        pos += 12 + (size_t)len;
    }
    if (!have_adj || !ngop) { fprintf(stderr, "pred_probe: needs a format 2 stream with GOPs\n"); return 1; }
    {
        uint32_t maxf = 0;
        for (k = 0; k < ngop; k++) if (gops[k].frames > maxf) maxf = gops[k].frames;
        if (3 * maxf > MAXL) { fprintf(stderr, "pred_probe: too many frames per GOP\n"); return 1; }
        work = (int32_t *)malloc(sizeof(int32_t) * 3 * (size_t)maxf * V);
        T = (int32_t *)malloc(sizeof(int32_t) * 3 * (size_t)maxf * V);
    }
    tf = (double *)malloc(sizeof(double) * (size_t)repeat);
    tl = (double *)malloc(sizeof(double) * (size_t)repeat);
    {
        int ok = 1;
        for (i = 0; i < repeat; i++) {
            double t0, tsum_f = 0, tsum_l = 0;
            for (k = 0; k < ngop; k++) {
                const uint32_t nf = gops[k].frames, L = 3 * nf;
                uint32_t fr, v, a;
                /* frame by frame (the copy into work is not timed) */
                memcpy(work, gops[k].res, sizeof(int32_t) * 3 * (size_t)nf * V);
                t0 = now();
                for (fr = 0; fr < nf; fr++) frame_pass(&adj, work + (size_t)fr * 3 * V, V, fr == 0);
                tsum_f += now() - t0;
                /* vertex-major, the transposes in and out timed (the range decoder
                 * would write T directly; the way out is the dequantization's pass) */
                t0 = now();
                for (fr = 0; fr < nf; fr++)
                    for (v = 0; v < V; v++)
                        for (a = 0; a < 3; a++) T[(size_t)v * L + fr * 3 + a] = gops[k].res[((size_t)fr * V + v) * 3 + a];
                { double t1 = now(); lanes_pass(&adj, T, V, L); tsum_pass += now() - t1; }
                for (fr = 0; fr < nf; fr++)
                    for (v = 0; v < V; v++)
                        for (a = 0; a < 3; a++)
                            if (T[(size_t)v * L + fr * 3 + a] != work[((size_t)fr * V + v) * 3 + a]) ok = 0;
                tsum_l += now() - t0;
            }
            tf[i] = tsum_f;
            tl[i] = tsum_l;
        }
        qsort(tf, (size_t)repeat, sizeof(double), cmp_double);
        qsort(tl, (size_t)repeat, sizeof(double), cmp_double);
        printf("input %s: %u vertices, %u GOPs, %zu values\n", in, V, ngop, values);
        printf("frame by frame (library): %.2f ns per value\n", 1e9 * tf[repeat / 2] / (double)values);
        printf("vertex-major lanes:       %.2f ns per value (with both transposes; %.2fx)%s\n",
               1e9 * tl[repeat / 2] / (double)values, tf[repeat / 2] / tl[repeat / 2], ok ? "" : "  MISMATCH");
    }
    printf("lanes pass alone: %.2f ns per value; GOPs that fell back to 64 bits: %lu of %u\n",
           1e9 * tsum_pass / repeat / (double)values, exact_gops / (unsigned long)repeat, ngop);
    for (k = 0; k < ngop; k++) free(gops[k].res);
    ml_adjacency_free(&adj, &al);
    free(work); free(T); free(tf); free(tl); free(data);
    return 0;
}
