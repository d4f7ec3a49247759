/* pca_peer: the PCA coders of the comparison in Payan & Antonini 2005, rebuilt:
 *   pca-am   Alexa & Mueller 2000: mean + k basis vectors + coefficients
 *   pca-kg   Karni & Gotsman 2004: the same, coefficients by closed-loop
 *            second-order linear prediction along time
 * Both on geometry only, as in the paper; the "+conn" rows add the triangle list
 * delta-coded and deflated, for a fair comparison with codecs that carry it.
 *
 * A rate-distortion model (pca_model.h) picks, for a series of KG targets, the
 * cheapest (k, coefficient step, basis offset) on its lower envelope; each pick is
 * then really encoded (the better of zstd -19 and xz -9), decoded, and measured on
 * the decoded output. Encode time = the analysis (mean, Gram matrix, Jacobi,
 * basis), done once per sequence, + that point's quantization and compression;
 * decode time = decompression, parsing and the reconstruction of every frame. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "compress.h"
#include "pca.h"
#include "pca_model.h"
#include "pca_stream.h"
#include "peer_common.h"
#include "tri_code.h"

#define MAX_POINTS 12

int main(int argc, char **argv)
{
    peer_args a;
    peer_seq s;
    pca p;
    double t_analysis;
    size_t n, conn;
    float *dec;
    int lpc;

    if (peer_parse_args(argc, argv, &a, "pca_peer") != 0) return 2;
    peer_load(&a, &s);
    n = (size_t)s.V * 3;
    dec = (float *)malloc(n * s.F * sizeof(float));
    if (!dec) { fprintf(stderr, "pca_peer: out of memory\n"); return 1; }
    conn = tri_compressed_size(s.tri, s.T, COMP_DEFLATE);

    t_analysis = peer_now();
    if (pca_analyse(s.xyz, (uint32_t)n, s.F, &p) != 0) { fprintf(stderr, "pca_peer: analysis failed\n"); return 1; }
    t_analysis = peer_now() - t_analysis;
    fprintf(stderr, "pca_peer: %s: %u components, analysis %.2f s, eigen residual %.2e\n", a.name, p.kmax, t_analysis, p.eig_residual);
    if (p.eig_residual > 1e-6) { fprintf(stderr, "pca_peer: eigen-decomposition inaccurate\n"); return 1; }
    if (p.kmax == 0) { fprintf(stderr, "pca_peer: the animation does not move\n"); return 0; }

    for (lpc = 0; lpc < 2; lpc++) {
        pca_model m;
        pca_point pts[MAX_POINTS];
        int np, i;
        if (pca_model_build(&m, &p, s.xyz, lpc) != 0) { fprintf(stderr, "pca_peer: out of memory\n"); return 1; }
        np = pca_model_select(&m, 4.0, 0.03, a.quick ? 4 : MAX_POINTS, pts);
        for (i = 0; i < np; i++) {
            unsigned char *st;
            size_t st_n;
            peer_row row;
            int r, comp;
            double t0, t_point;
            /* both compressors tried, the smaller kept (and timed alone) */
            if (pca_encode(&p, s.xyz, &pts[i].c, -1, &st, &st_n, &t_point) != 0) { fprintf(stderr, "pca_peer: encode failed\n"); return 1; }
            comp = st[0];
            memset(&row, 0, sizeof row);
            row.enc_s = t_analysis + t_point;
            row.dec_s = 1e30;
            for (r = 0; r < a.repeat; r++) {
                t0 = peer_now();
                if (pca_decode(st, st_n, (uint32_t)n, s.F, dec) != 0) { fprintf(stderr, "pca_peer: decode failed\n"); return 1; }
                t0 = peer_now() - t0;
                if (t0 < row.dec_s) row.dec_s = t0;
            }
            row.err = peer_measure(&s, dec);
            row.copy_s = peer_memcpy_seconds(&s, a.repeat); /* next to the decode it is compared with */
            /* the basis needs every frame before anything is written, and all of it
             * (the whole compressed block) before frame 0 can be shown */
            row.enc_latency = row.dec_latency = s.F;
            row.codec = lpc ? "pca-kg" : "pca-am";
            row.bytes = st_n;
            snprintf(row.params, sizeof row.params, "k=%u bc=%.1f g=%+.1f %s model_kg=%.4f",
                     pts[i].c.k, 0.5 * pts[i].level, 0.5 * pts[i].c.g, comp ? "xz-9" : "zstd-19", pts[i].kg);
            peer_print_row(&a, &s, &row);
            row.codec = lpc ? "pca-kg+conn" : "pca-am+conn";
            row.bytes = st_n + 4 + conn;
            peer_print_row(&a, &s, &row);
            free(st);
        }
        pca_model_free(&m);
    }
    pca_free(&p);
    free(dec);
    peer_free(&s);
    return 0;
}
