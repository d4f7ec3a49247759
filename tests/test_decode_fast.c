/* The decoder's fast paths against their definitions.
 *  - GOP coefficients: ml_gop_decode reconstructs the spatial prediction of the three
 *    axes in one pass (fixed-slot path for vertices with few earlier neighbours, the
 *    general ml_predict for the rest) and dequantizes afterwards. On random meshes
 *    (isolated vertices, fans of high valence, repeated and degenerate triangles) and
 *    random values up to 2^27 with steps 1..1000 and every bias, encoding with
 *    ml_gop_encode (whose residuals come from ml_predict, the definition) and
 *    decoding must give sign(q) (|q| step + offset) of the quantized values exactly;
 *    a value beyond the dequantization limit must fail the GOP.
 *  - Float conversion: ml_grid_dequantize and ml_grid_dequantize_gathered (blocks of
 *    16 points, in AVX-512F where the processor has it) against
 *    (float)(origin + q * step) per value, every count 0..70. */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "gop_codec.h"
#include "grid.h"
#include "quantizer.h"
#include "rd_curve.h"

#define MAXV 300

static uint32_t rnd(uint64_t *rng, uint32_t n) { return (uint32_t)(test_rng_next(rng) % n); }

static void test_gop(void)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    uint64_t rng = 4242;
    int trial;
    for (trial = 0; trial < 300; trial++) {
        const uint32_t V = 1 + rnd(&rng, MAXV), levels = rnd(&rng, 3);
        uint32_t T = rnd(&rng, 3 * V + 1), t, i, b, ax, k, nhigh = 0;
        uint32_t *tri = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (T + 1));
        int32_t *coef[1 + 8], *dec[1 + 8], *scratch = (int32_t *)malloc(sizeof(int32_t) * 4 * V);
        ml_adjacency adj;
        ml_gop_header h;
        ml_gop_layout lay;
        ml_gop_frames in, out;
        ml_buffer buf;
        uint32_t off;
        int big = trial % 7 == 6;   /* one value at the limit, or one past it */
        int expect_fail = 0;
        ml_status st;
        /* mostly local triangles (like a traversal order), some long-range, some fans */
        for (t = 0; t < T; t++) {
            uint32_t v0 = rnd(&rng, V);
            for (i = 0; i < 3; i++) {
                uint32_t d = rnd(&rng, 8);
                tri[3 * t + i] = trial % 5 == 0 ? (i == 0 ? 0 : rnd(&rng, V))   /* fans around vertex 0 */
                               : (rnd(&rng, 10) == 0 ? rnd(&rng, V) : (v0 + d < V ? v0 + d : v0));
            }
        }
        CHECK(ml_adjacency_build(&adj, &a, V, tri, T));
        memset(&h, 0, sizeof(h));
        memset(&lay, 0, sizeof(lay));
        lay.levels = levels;
        for (b = 1; b <= levels; b++) { lay.high_first[b] = 0; lay.high_count[b] = 1u << (levels - b); }
        for (b = 0; b <= levels; b++)
            for (ax = 0; ax < 3; ax++) {
                h.step[b][ax] = rnd(&rng, 4) == 0 ? 1 : 1 + rnd(&rng, 1000);
                h.bias[b][ax] = rnd(&rng, 16);
            }
        h.frame_count = 1u << levels;
        /* coefficient frames: low, then the high ones in any order */
        for (k = 0; k < 1 + 8; k++) { coef[k] = NULL; dec[k] = NULL; }
        for (b = 0; b <= levels; b++) nhigh += b ? lay.high_count[b] : 0;
        for (k = 0; k <= nhigh; k++) {
            uint32_t scale = 1u << rnd(&rng, 28);
            coef[k] = (int32_t *)malloc(sizeof(int32_t) * 3 * V);
            dec[k] = (int32_t *)malloc(sizeof(int32_t) * 3 * V);
            for (i = 0; i < 3 * V; i++)
                coef[k][i] = rnd(&rng, 3) == 0 ? 0 : (int32_t)rnd(&rng, 2 * scale) - (int32_t)scale;
        }
        if (big) {
            /* the last frame is the one of band N (the low band without levels) */
            const uint32_t bb = levels, vi = rnd(&rng, V), axi = rnd(&rng, 3);
            uint32_t step, lim;
            if (h.step[bb][axi] < 8) h.step[bb][axi] = 8 + rnd(&rng, 100);
            step = h.step[bb][axi];
            lim = ml_dequant_limit(step, ml_dequant_offset(step, h.bias[bb][axi]));
            expect_fail = trial % 2;
            coef[nhigh][3 * vi + axi] = (int32_t)((lim + (uint32_t)expect_fail) * step) * (rnd(&rng, 2) ? 1 : -1);
        }
        in.low = coef[0]; out.low = dec[0];
        for (b = 1, k = 1; b <= levels; b++)
            for (i = 0; i < lay.high_count[b]; i++, k++) { in.high[b][i] = coef[k]; out.high[b][i] = dec[k]; }
        ml_buffer_init(&buf, &a);
        CHECK(ml_gop_encode(&buf, &h, &lay, &in, V, &adj, NULL, scratch) == ML_OK);
        CHECK(ml_gop_parse_header(buf.data, (uint32_t)buf.size, levels, &h, &off) == ML_OK);
        st = ml_gop_decode(buf.data + off, (uint32_t)buf.size - off, &h, &lay, &out, V, &adj, NULL);
        if (expect_fail) {
            CHECK_MSG(st == ML_ERR_CORRUPT, "trial %d: a value past the limit decoded (status %d)", trial, (int)st);
        } else {
            int ok = st == ML_OK;
            CHECK_MSG(st == ML_OK, "trial %d: status %d", trial, (int)st);
            for (b = 0, k = 0; b <= levels && ok; b++) {
                uint32_t cnt = b ? lay.high_count[b] : 1, j;
                for (j = 0; j < cnt; j++, k++) {
                    /* the high frames were given in band order 1..N; k counts the same way */
                    for (i = 0; i < 3 * V; i++) {
                        const uint32_t step = h.step[b][i % 3];
                        const uint32_t round = b == 0 ? step / 2 : (uint32_t)(((uint64_t)step * ML_HIGH_ROUNDING_16) >> 4);
                        const int32_t q = ml_quantize(coef[k][i], step, round);
                        const int32_t want = ml_dequantize(q, step, ml_dequant_offset(step, h.bias[b][i % 3]));
                        if (dec[k][i] != want) ok = 0;
                    }
                }
            }
            CHECK_MSG(ok, "trial %d: V %u T %u levels %u: decoded values differ", trial, V, T, levels);
        }
        ml_buffer_free(&buf);
        for (k = 0; k <= nhigh; k++) { free(coef[k]); free(dec[k]); }
        ml_adjacency_free(&adj, &a);
        free(tri);
        free(scratch);
    }
}

static void test_grid(void)
{
    uint64_t rng = 777;
    uint32_t count;
    int32_t q[3 * 70];
    uint32_t perm[70];
    float got[3 * 70], want[3 * 70];
    for (count = 0; count <= 70; count++) {
        ml_grid g;
        uint32_t i, j;
        g.bits = 16;
        g.origin[0] = (float)((double)rnd(&rng, 20000) / 7.0 - 1000.0);
        g.origin[1] = -g.origin[0] * 0.37f;
        g.origin[2] = 1e-3f;
        g.step = (float)((double)(1 + rnd(&rng, 1000)) * 1e-6);
        for (i = 0; i < 3 * count; i++) {
            q[i] = (int32_t)rnd(&rng, 1u << 25) - (1 << 24);
            if (i % 11 == 0) q[i] = (1 << 24) - 1;
            if (i % 13 == 0) q[i] = -(1 << 24) + 1;
        }
        for (i = 0; i < count; i++) perm[i] = i;
        for (i = count; i > 1; i--) { uint32_t r = rnd(&rng, i), t = perm[i - 1]; perm[i - 1] = perm[r]; perm[r] = t; }
        for (i = 0; i < count; i++)
            for (j = 0; j < 3; j++)
                want[3 * i + j] = (float)((double)g.origin[j] + (double)q[3 * i + j] * (double)g.step);
        memset(got, 0xAB, sizeof(got));
        ml_grid_dequantize(&g, q, count, got);
        CHECK_MSG(memcmp(got, want, 3 * count * sizeof(float)) == 0, "ml_grid_dequantize, %u points", count);
        memset(got, 0xAB, sizeof(got));
        ml_grid_dequantize_gathered(&g, q, count, perm, got);
        for (i = 0; i < count; i++)
            CHECK_MSG(memcmp(got + 3 * i, want + 3 * perm[i], 3 * sizeof(float)) == 0,
                      "ml_grid_dequantize_gathered, %u points, point %u", count, i);
    }
}

int main(void)
{
    test_gop();
    test_grid();
    TEST_MAIN_END("test_decode_fast");
}
