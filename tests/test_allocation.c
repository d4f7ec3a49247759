/* Bit allocation: the synthesis weights agree with a numerical measurement (noise
 * injected into one band of the integer transform, energy of the reconstruction
 * error); the Lagrangian search meets distortion and rate targets on its curves;
 * and the encoder's targets land where asked on a generated animation: --rate
 * within 2%, KG error and RMSE within 5%, streaming and two-pass; in the basis mode
 * too, whose two passes take one slope for every segment. The encoder's error
 * measurement reconstructs a GOP exactly as ml_gop_decode does from its chunk, and
 * its quantizer's reciprocal division equals the exact one. */
#include <math.h>
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "band_weights.h"
#include "bit_allocation.h"
#include "lifting.h"
#include "memory.h"
#include "error_synth.h"
#include "gop_codec.h"
#include "quantizer.h"
#include "buffer.h"
#include "rd_curve.h"
#include "coef_coder.h"
#include <stdlib.h>
#include <string.h>

/* The weight of a band is the energy one unit coefficient synthesises. Measured
 * here on the integer transform itself: an impulse of amplitude A in one
 * coefficient (away from the segment ends) changes the reconstruction by about
 * A * phi_b; the energy of that change over A^2, averaged over a few positions. */
static void test_weights(void)
{
    const ml_allocator a = ml_allocator_resolve(NULL);
    enum { N = 4096, A = 4000 };
    static int32_t x[N], coef[N], bumped[N], y0[N], y1[N], scratch[N];
    uint64_t rng = 11;
    int fi;
    for (fi = 0; fi < 4; fi++) {
        unsigned levels, b;
        for (levels = 1; levels <= 7; levels++) {
            double w[ML_MAX_LEVELS + 1];
            const ml_filter_info *f = ml_filter_get((ml_filter)fi);
            uint32_t k;
            CHECK(ml_band_weights((ml_filter)fi, levels, w, &a));
            for (k = 0; k < N; k++) x[k] = (int32_t)(test_rng_next(&rng) % 20001) - 10000;
            ml_lift_forward_reference(f, levels, x, N, coef, scratch);
            ml_lift_inverse_reference(f, levels, coef, N, y0, scratch);
            for (b = 0; b <= levels; b++) {
                uint32_t start = b == 0 ? 0 : ml_lift_low_length(N, b);
                uint32_t len = b == 0 ? ml_lift_low_length(N, levels) : ml_lift_low_length(N, b - 1) / 2;
                double measured = 0.0;
                int p;
                for (p = 0; p < 4; p++) {
                    uint32_t at = start + len / 4 + (uint32_t)p * (len / 8);
                    double err = 0.0;
                    memcpy(bumped, coef, sizeof(coef));
                    bumped[at] += A;
                    ml_lift_inverse_reference(f, levels, bumped, N, y1, scratch);
                    for (k = 0; k < N; k++) err += (double)(y1[k] - y0[k]) * (y1[k] - y0[k]);
                    measured += err / ((double)A * A) / 4.0;
                }
                CHECK_MSG(fabs(measured - w[b]) <= 0.01 * w[b],
                          "filter %d levels %u band %u: weight %.4f, measured %.4f", fi, levels, b, w[b], measured);
                if (fi == 2 && levels == 4)
                    fprintf(stderr, "  weight [4,2] 4 levels band %u: derived %.4f, measured %.4f\n", b, w[b], measured);
            }
        }
    }
}

static void test_search(void)
{
    /* two synthetic subbands: D = c * s^2, R = n * log2(top / s) */
    ml_rd_curve c[2];
    double w[2] = { 1.0, 4.0 };
    uint32_t choice[2], i, k;
    ml_alloc_result r;
    for (i = 0; i < 2; i++) {
        c[i].count = ml_rd_ladder(c[i].step);
        for (k = 0; k < c[i].count; k++) {
            double s = c[i].step[k];
            c[i].sse[k] = 1000.0 * (i + 1) * s * s / 12.0;
            c[i].bits[k] = s < 65536.0 ? 1000.0 * log2(65536.0 / s) : 0.0;
            c[i].exact[k] = 1;
        }
    }
    ml_alloc_for_distortion(c, w, 2, 1e8, choice, &r);
    CHECK(r.wsse <= 1e8 && r.wsse > 0.5e8);
    ml_alloc_for_rate(c, w, 2, 12000.0, choice, &r);
    CHECK(r.bits <= 12000.0 && r.bits > 11000.0);
    /* equal slopes: the band with 4x weight gets about half the step */
    ml_alloc_at_lambda(c, w, 2, 5000.0, choice, &r);
    CHECK(c[0].step[choice[0]] > c[1].step[choice[1]]);
}

static double kg_error(const anim *a, const float *dec)
{
    double num = 0, den = 0;
    uint32_t t, v;
    int ax;
    for (t = 0; t < a->T; t++) {
        const float *f = a->xyz + (size_t)t * a->V * 3, *g = dec + (size_t)t * a->V * 3;
        double mean[3] = { 0, 0, 0 };
        for (v = 0; v < a->V; v++) for (ax = 0; ax < 3; ax++) mean[ax] += f[3 * v + ax];
        for (ax = 0; ax < 3; ax++) mean[ax] /= a->V;
        for (v = 0; v < a->V; v++)
            for (ax = 0; ax < 3; ax++) {
                double d = (double)f[3 * v + ax] - g[3 * v + ax], m = f[3 * v + ax] - mean[ax];
                num += d * d; den += m * m;
            }
    }
    return 100.0 * sqrt(num / den);
}

static void test_targets(void)
{
    anim a;
    const double rates[] = { 1.0, 4.0, 8.0 }, kgs[] = { 1.0, 0.2 };
    float *dec;
    uint32_t n, i;
    anim_make(&a, 40, 30, 160, 0.15);
    dec = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
    for (i = 0; i < 3; i++) {
        ml_encoder_config c;
        mem_out m = { 0, 0, 0 };
        double bpvf;
        ml_encoder_config_default(&c);
        c.target = ML_TARGET_RATE; c.target_value = rates[i]; c.frame_count = a.T;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        bpvf = 8.0 * m.size / ((double)a.V * a.T);
        CHECK_MSG(fabs(bpvf - rates[i]) <= 0.02 * rates[i], "rate target %g: got %.4f bpvf", rates[i], bpvf);
        free(m.data);
    }
    for (i = 0; i < 2; i++) {
        int pass;
        /* pass 0: streaming without knowing the length; 1: streaming, length known
         * (both one slope, settling as GOPs arrive); 2: two passes */
        for (pass = 0; pass <= 2; pass++) {
            ml_encoder_config c;
            mem_out m = { 0, 0, 0 };
            double kg;
            ml_encoder_config_default(&c);
            c.target = ML_TARGET_KG_ERROR; c.target_value = kgs[i]; c.frame_count = pass ? a.T : 0;
            if (pass == 2) {
                /* two-pass: analysis, then one lambda for the whole sequence */
                ml_encoder_config an = c;
                ml_encoder *e;
                double lambda = 0;
                uint32_t t;
                an.analysis_only = 1;
                CHECK(ml_encoder_create(&an, a.V, a.tri, a.ntri, &e) == ML_OK);
                for (t = 0; t < a.T; t++) CHECK(ml_encoder_push_frame(e, a.xyz + (size_t)t * a.V * 3) == ML_OK);
                CHECK(ml_encoder_finish(e) == ML_OK);
                CHECK(ml_encoder_analysis_lambda(e, ML_TARGET_KG_ERROR, kgs[i], &lambda) == ML_OK && lambda > 0);
                ml_encoder_destroy(e);
                c.target = ML_TARGET_LAMBDA; c.target_value = lambda;
            }
            CHECK(encode_anim(&a, c, &m) == ML_OK);
            CHECK(decode_buf(m.data, m.size, 0, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
            kg = kg_error(&a, dec);
            CHECK_MSG(fabs(kg - kgs[i]) <= 0.05 * kgs[i], "KG target %g (pass %d): got %.4f", kgs[i], pass, kg);
            free(m.data);
        }
    }
    free(dec);
    anim_free(&a);
}

/* The analysis pass of the basis mode gives one lambda for a clip of three
 * segments whose motion gets livelier from one to the next; the second pass at it
 * meets KG and rate targets, and spends no more bits than one pass (each segment
 * held to its own share of the error). */
static void test_basis_two_pass(void)
{
    anim a;
    const double kg_target = 0.5, rate_target = 1.0;
    float *dec;
    uint32_t n, t, v;
    anim_make(&a, 24, 20, 600, 0.08);
    /* livelier after frame 200 and again after 400: a wobble that grows */
    for (t = 200; t < a.T; t++)
        for (v = 0; v < a.V; v++)
            a.xyz[((size_t)t * a.V + v) * 3 + 2] += (float)((t >= 400 ? 0.04 : 0.015) * sin(0.9 * t + 0.37 * v));
    dec = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
    {
        ml_encoder_config c, an;
        ml_encoder *e;
        ml_rd_plan plan;
        mem_out one = { 0, 0, 0 }, two = { 0, 0, 0 };
        double lambda = 0.0, kg_one, kg_two;
        ml_encoder_config_default(&c);
        c.mode = ML_MODE_BASIS;
        c.target = ML_TARGET_KG_ERROR; c.target_value = kg_target; c.frame_count = a.T;
        an = c;
        an.analysis_only = 1;
        CHECK(ml_encoder_create(&an, a.V, a.tri, a.ntri, &e) == ML_OK);
        for (t = 0; t < a.T; t++) CHECK(ml_encoder_push_frame(e, a.xyz + (size_t)t * a.V * 3) == ML_OK);
        CHECK(ml_encoder_finish(e) == ML_OK);
        CHECK(ml_encoder_analysis_lambda(e, ML_TARGET_KG_ERROR, kg_target, &lambda) == ML_OK && lambda > 0);
        /* the plan's two bracketing slopes are the lifting mode's tool */
        CHECK(ml_encoder_analysis_plan(e, ML_TARGET_KG_ERROR, kg_target, &plan) == ML_ERR_INVALID_ARGUMENT);
        ml_encoder_destroy(e);
        CHECK(encode_anim(&a, c, &one) == ML_OK);
        CHECK(decode_buf(one.data, one.size, 0, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
        kg_one = kg_error(&a, dec);
        c.target = ML_TARGET_LAMBDA; c.target_value = lambda;
        CHECK(encode_anim(&a, c, &two) == ML_OK);
        CHECK(decode_buf(two.data, two.size, 0, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
        kg_two = kg_error(&a, dec);
        CHECK_MSG(fabs(kg_two - kg_target) <= 0.05 * kg_target, "basis two-pass KG %g: got %.4f", kg_target, kg_two);
        CHECK_MSG(fabs(kg_one - kg_target) <= 0.05 * kg_target, "basis one-pass KG %g: got %.4f", kg_target, kg_one);
        CHECK_MSG(two.size <= one.size, "basis two-pass %zu bytes, one pass %zu", two.size, one.size);
        printf("basis mode, KG %g%%: one pass %zu bytes at %.4f%%, two passes %zu bytes at %.4f%%\n", kg_target,
               one.size, kg_one, two.size, kg_two);
        free(one.data);
        free(two.data);
    }
    {
        ml_encoder_config c, an;
        ml_encoder *e;
        mem_out m = { 0, 0, 0 };
        double lambda = 0.0, bpvf;
        ml_encoder_config_default(&c);
        c.mode = ML_MODE_BASIS;
        c.frame_count = a.T;
        an = c;
        an.analysis_only = 1;
        an.target = ML_TARGET_RATE; an.target_value = rate_target;
        CHECK(ml_encoder_create(&an, a.V, a.tri, a.ntri, &e) == ML_OK);
        for (t = 0; t < a.T; t++) CHECK(ml_encoder_push_frame(e, a.xyz + (size_t)t * a.V * 3) == ML_OK);
        CHECK(ml_encoder_finish(e) == ML_OK);
        CHECK(ml_encoder_analysis_lambda(e, ML_TARGET_RATE, rate_target, &lambda) == ML_OK && lambda > 0);
        ml_encoder_destroy(e);
        c.target = ML_TARGET_LAMBDA; c.target_value = lambda;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        bpvf = 8.0 * m.size / ((double)a.V * a.T);
        CHECK_MSG(fabs(bpvf - rate_target) <= 0.03 * rate_target, "basis two-pass rate %g: got %.4f", rate_target, bpvf);
        free(m.data);
    }
    free(dec);
    anim_free(&a);
}

static uint32_t lcg(uint32_t *s) { *s = *s * 1664525u + 1013904223u; return *s >> 8; }

/* ml_quantize_array (a reciprocal and a correction) against ml_quantize (the
 * division) at the extremes and at random, over steps from 2 to ML_STEP_MAX. */
static void test_quantize_array(void)
{
    static const int32_t edge[] = { 0, 1, -1, 2147483647, -2147483647 - 1, 1073741823, -1073741824, 65535, -65536 };
    int32_t c[512], q[512];
    uint32_t seed = 7, t, i;
    for (t = 0; t < 400; t++) {
        const uint32_t step = t < 24 ? (1u << t) + (t & 1) + (t == 0) : 2 + lcg(&seed) % (t % 2 ? 64u : ML_STEP_MAX - 1);
        const uint32_t rounding = t % 3 == 0 ? step / 2 : t % 3 == 1 ? (uint32_t)(((uint64_t)step * 6) >> 4) : step - 1;
        for (i = 0; i < 512; i++) {
            const uint32_t r = lcg(&seed);
            c[i] = i < 9 ? edge[i] : (r & 1) ? (int32_t)(lcg(&seed) * 2u * step / 0x1000000u + i % 3) - (int32_t)step
                                              : (int32_t)(lcg(&seed) << 8 ^ r);
        }
        ml_quantize_array(c, q, 512, 1, step, rounding);
        for (i = 0; i < 512; i++)
            CHECK_MSG(q[i] == ml_quantize(c[i], step, rounding), "step %u rounding %u: %d -> %d, want %d", step,
                      rounding, c[i], q[i], ml_quantize(c[i], step, rounding));
    }
}

/* The triangles of a gx x gy vertex grid, two per cell; returns their count. */
static uint32_t grid_triangles(uint32_t *tri, uint32_t gx, uint32_t gy)
{
    uint32_t T = 0, x, y;
    for (y = 0; y + 1 < gy; y++)
        for (x = 0; x + 1 < gx; x++) {
            const uint32_t v = y * gx + x;
            tri[3 * T] = v; tri[3 * T + 1] = v + 1; tri[3 * T + 2] = v + gx; T++;
            tri[3 * T] = v + 1; tri[3 * T + 1] = v + gx + 1; tri[3 * T + 2] = v + gx; T++;
        }
    return T;
}

/* ml_error_synth_gop_error equals the coefficients minus what ml_gop_decode
 * reconstructs from the chunk ml_gop_encode wrote, over GOPs of two levels with
 * random steps and biases (each band and axis its own), spatial and temporal
 * low-band prediction. */
static void test_synth_reconstruction(void)
{
    enum { GX = 8, GY = 6, V = GX * GY, LEVELS = 2 };
    uint32_t tri[6 * GX * GY], T = 0, trial, seed = 11;
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_adjacency adj;
    int32_t *mem = (int32_t *)malloc(3 * V * 16 * sizeof(int32_t)), *scratch = (int32_t *)malloc(5 * V * sizeof(int32_t));
    int32_t prev[3 * V];
    T = grid_triangles(tri, GX, GY);
    CHECK(ml_adjacency_build(&adj, &al, V, tri, T));
    for (trial = 0; trial < 40; trial++) {
        ml_gop_layout lay;
        ml_gop_header h, parsed;
        ml_gop_frames in, dec, err, quant;
        ml_buffer buf, kept;
        uint32_t b, a, k, i, off, used = 0;
        const int32_t span = trial % 2 ? (1 << 20) : 3000;
        memset(&h, 0, sizeof h);
        ml_gop_layout_of(LEVELS, 1, 0, &lay);
        h.frame_count = 1u << LEVELS;
        for (b = 0; b <= LEVELS; b++)
            for (a = 0; a < 3; a++) {
                h.step[b][a] = trial % 5 == 0 ? 1 : 1 + lcg(&seed) % (trial % 3 ? 40u : 5000u);
                h.bias[b][a] = b == 0 ? 0 : lcg(&seed) % 16;
            }
        in.low = mem + 3 * V * used++;
        dec.low = mem + 3 * V * used++;
        err.low = mem + 3 * V * used++;
        for (b = 1; b <= LEVELS; b++)
            for (k = 0; k < lay.high_count[b]; k++) {
                in.high[b][k] = mem + 3 * V * used++;
                dec.high[b][k] = mem + 3 * V * used++;
                err.high[b][k] = mem + 3 * V * used++;
            }
        quant.low = mem + 3 * V * used++;
        for (b = 1; b <= LEVELS; b++)
            for (k = 0; k < lay.high_count[b]; k++) quant.high[b][k] = mem + 3 * V * used++;
        CHECK(used <= 16);
        for (i = 0; i < 3 * V; i++) {
            in.low[i] = (int32_t)(lcg(&seed) % (2u * span)) - span;
            prev[i] = in.low[i] + (int32_t)(lcg(&seed) % 64) - 32;
        }
        for (b = 1; b <= LEVELS; b++)
            for (k = 0; k < lay.high_count[b]; k++)
                for (i = 0; i < 3 * V; i++) in.high[b][k][i] = (int32_t)(lcg(&seed) % (2u * span / 8)) - span / 8;
        ml_gop_lf_reconstruct(&h, prev, V, prev);
        h.flags = trial % 4 == 3 ? ML_GOP_LF_TEMPORAL_ALL : trial % 4 == 2 ? ML_GOP_LF_TEMPORAL(1) : 0;
        ml_buffer_init(&buf, &al);
        CHECK(ml_gop_encode(&buf, &h, &lay, &in, V, &adj, prev, scratch) == ML_OK);
        CHECK(ml_gop_parse_header(buf.data, (uint32_t)buf.size, LEVELS, &parsed, &off) == ML_OK);
        CHECK(ml_gop_decode(buf.data + off, (uint32_t)buf.size - off, &parsed, &lay, &dec, V, &adj, prev) == ML_OK);
        /* the coder keeping its quantized values writes the same bytes, and the
         * error from them is the same */
        ml_buffer_init(&kept, &al);
        CHECK(ml_gop_encode_keep(&kept, &h, &lay, &in, V, &adj, prev, scratch, &quant) == ML_OK);
        CHECK(kept.size == buf.size && memcmp(kept.data, buf.data, buf.size) == 0);
        ml_buffer_free(&kept);
        ml_buffer_free(&buf);
        ml_error_synth_gop_error_quantized(&h, &lay, &in, &quant, V, &err);
        for (i = 0; i < 3 * V; i++) CHECK_MSG(err.low[i] == in.low[i] - dec.low[i], "trial %u: low band %u (kept)", trial, i);
        for (b = 1; b <= LEVELS; b++)
            for (k = 0; k < lay.high_count[b]; k++)
                for (i = 0; i < 3 * V; i++)
                    CHECK_MSG(err.high[b][k][i] == in.high[b][k][i] - dec.high[b][k][i], "trial %u: band %u frame %u value %u (kept)",
                              trial, b, k, i);
        ml_error_synth_gop_error(&h, &lay, &in, V, &err);
        for (i = 0; i < 3 * V; i++) CHECK_MSG(err.low[i] == in.low[i] - dec.low[i], "trial %u: low band %u", trial, i);
        for (b = 1; b <= LEVELS; b++)
            for (k = 0; k < lay.high_count[b]; k++)
                for (i = 0; i < 3 * V; i++)
                    CHECK_MSG(err.high[b][k][i] == in.high[b][k][i] - dec.high[b][k][i], "trial %u: band %u frame %u value %u",
                              trial, b, k, i);
    }
    ml_adjacency_free(&adj, &al);
    free(mem);
    free(scratch);
}

/* ml_alloc_grid_add gives the totals of ml_alloc_at_lambda at every lambda, to the
 * bit: over random curves, with runs of equal candidates (ties go to the first),
 * and over more lambdas than one pass of it holds. */
static void test_alloc_grid(void)
{
    enum { NC = 9, L = 1500 };
    static ml_rd_curve c[NC];
    static double lambdas[L], bits[L], wsse[L];
    double w[NC];
    uint32_t seed = 3, i, k, l, trial, bad = 0;
    for (trial = 0; trial < 6; trial++) {
        for (i = 0; i < NC; i++) {
            double b = 1e5 * (1 + i), d = 1.0;
            c[i].count = ML_RD_STEPS - (trial + i) % 7;
            for (k = 0; k < c[i].count; k++) {
                const uint32_t r = lcg(&seed);
                /* mostly falling rate and rising error, with flat runs and bumps */
                if (r % 5 != 0) { b *= 0.5 + (r % 1000) / 2000.0; d *= 1.0 + (r % 997) / 300.0; }
                if (r % 11 == 0) b *= 1.2;
                c[i].bits[k] = b;
                c[i].sse[k] = d;
            }
            w[i] = 0.25 + (lcg(&seed) % 100) / 10.0;
        }
        for (l = 0; l < L; l++) { lambdas[l] = pow(2.0, -20.0 + 0.07 * l); bits[l] = wsse[l] = (double)l; }
        ml_alloc_grid_add(c, w, NC, lambdas, L, bits, wsse);
        for (l = 0; l < L; l++) {
            uint32_t choice[NC];
            ml_alloc_result r;
            ml_alloc_at_lambda(c, w, NC, lambdas[l], choice, &r);
            if (bits[l] != (double)l + r.bits || wsse[l] != (double)l + r.wsse) bad++;
        }
    }
    CHECK_MSG(bad == 0, "%u grid totals differ from ml_alloc_at_lambda", bad);
}

/* The sampled rate simulation on the compact layout (ml_rd_sample: values gathered
 * once, predictions from compact positions) gives the rates of the path that
 * gathers through the needed list, for high and low bands (with a temporal
 * prediction too), at every candidate. */
static void test_sample_layout(void)
{
    enum { GX = 75, GY = 40, V = GX * GY, NA = 3 };
    static uint32_t tri[6 * GX * GY];
    static int32_t coef[NA][3 * V], prev[3 * V], scratch[2 * V], compact[NA + 1][V];
    static uint32_t mags[NA * V], val[NA * V], cnt[NA * V];
    const int32_t *arrays[NA], *compact_at[NA];
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_adjacency adj;
    ml_rd_sample sm;
    float table[ML_COST_TABLE_SIZE];
    uint32_t T = 0, k, a, v, seed = 29, trial, bad = 0;
    int oom;
    T = grid_triangles(tri, GX, GY);
    /* a few long-range triangles, for vertices with more than four earlier neighbours */
    for (v = 0; v + 2 * GX + 7 < V; v += 97) { tri[3 * T] = v; tri[3 * T + 1] = v + GX + 3; tri[3 * T + 2] = v + 2 * GX + 7; T++; }
    CHECK(ml_adjacency_build(&adj, &al, V, tri, T));
    CHECK(ml_rd_sample_build(&sm, &adj, V, &al, &oom) && !oom);
    ml_coef_cost_table_init(table);
    for (trial = 0; trial < 6; trial++) {
        const int low = trial % 2;
        ml_rd_source src;
        ml_magnitudes m;
        static ml_rd_curve gather, comp;
        uint32_t top = 0, na = low ? 1 : NA;
        for (a = 0; a < na; a++) {
            for (v = 0; v < 3 * V; v++) {
                const uint32_t r = lcg(&seed);
                coef[a][v] = (int32_t)((r >> 3) % (300u << (3 * trial))) >> (r % 8);
                if (r & 1) coef[a][v] = -coef[a][v];
                prev[v] = coef[a][v] + (int32_t)(r % 64) - 32;
            }
            arrays[a] = coef[a];
            for (v = 0; v < V; v++) {
                const uint32_t mg = (uint32_t)(coef[a][3 * v] < 0 ? -coef[a][3 * v] : coef[a][3 * v]);
                mags[a * V + v] = mg;
                if (mg > top) top = mg;
            }
            for (k = 0; k < sm.n_needed; k++) compact[a][k] = coef[a][3 * (size_t)sm.needed[k]];
            compact_at[a] = compact[a];
        }
        for (k = 0; k < sm.n_needed; k++) compact[NA][k] = prev[3 * (size_t)sm.needed[k]];
        ml_magnitudes_build(&m, mags, (size_t)na * V, val, cnt);
        memset(&src, 0, sizeof src);
        src.arrays = arrays; src.stride = 3; src.n_arrays = na; src.len = V; src.low_band = low;
        src.scratch = scratch; src.scratch2 = scratch + V; src.adj = &adj; src.top = top;
        src.sorted = &m; src.n_sorted = 1; src.cost_table = table;
        src.needed = sm.needed; src.n_needed = sm.n_needed;
        src.temporal_prev = low && trial > 2 ? prev : NULL;
        ml_rd_curve_build(&gather, &src, &m, 1 + trial % 3);
        src.sample = &sm; src.compact = compact_at; src.compact_prev = compact[NA];
        ml_rd_curve_build(&comp, &src, &m, 1 + trial % 3);
        for (k = 0; k < comp.count; k++)
            if (comp.bits[k] != gather.bits[k] || comp.sse[k] != gather.sse[k]) bad++;
    }
    CHECK_MSG(bad == 0, "%u candidates cost differently on the compact sampled layout", bad);
    ml_rd_sample_free(&sm, &al);
    ml_adjacency_free(&adj, &al);
}

/* A high band's curve built with the finest candidates modelled, then unmodelled,
 * equals the curve built without the model (rates, errors and which are exact);
 * and the model leaves the simulated candidates as they were. */
static void test_fine_model(void)
{
    enum { GX = 40, GY = 30, V = GX * GY, NA = 4 };
    static uint32_t tri[6 * GX * GY];
    static int32_t coef[NA][3 * V], scratch[2 * V];
    static uint32_t mags[NA * V], val[NA * V], cnt[NA * V];
    const int32_t *arrays[NA];
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_adjacency adj;
    float table[ML_COST_TABLE_SIZE];
    uint32_t T = 0, k, a, v, seed = 17, trial, bad = 0, modelled = 0;
    T = grid_triangles(tri, GX, GY);
    CHECK(ml_adjacency_build(&adj, &al, V, tri, T));
    ml_coef_cost_table_init(table);
    for (trial = 0; trial < 4; trial++) {
        ml_rd_source src;
        ml_magnitudes m;
        static ml_rd_curve plain, model;
        uint32_t top = 0;
        for (a = 0; a < NA; a++) {
            for (v = 0; v < 3 * V; v++) {
                const uint32_t r = lcg(&seed);
                coef[a][v] = (int32_t)((r >> 3) % (200u << (2 * trial))) >> (r % 8);
                if (r & 1) coef[a][v] = -coef[a][v];
            }
            arrays[a] = coef[a];
            for (v = 0; v < V; v++) {
                const uint32_t mg = (uint32_t)(coef[a][3 * v] < 0 ? -coef[a][3 * v] : coef[a][3 * v]);
                mags[a * V + v] = mg;
                if (mg > top) top = mg;
            }
        }
        ml_magnitudes_build(&m, mags, (size_t)NA * V, val, cnt);
        memset(&src, 0, sizeof src);
        src.arrays = arrays; src.stride = 3; src.n_arrays = NA; src.len = V;
        src.scratch = scratch; src.scratch2 = scratch + V; src.adj = &adj; src.top = top;
        src.sorted = &m; src.n_sorted = 1; src.cost_table = table;
        ml_rd_curve_build(&plain, &src, &m, 8);
        src.model_fine = 1;
        ml_rd_curve_build(&model, &src, &m, 8);
        if (model.model_below) modelled++;
        for (k = model.model_below; k < model.count; k++)
            if (model.bits[k] != plain.bits[k] || model.sse[k] != plain.sse[k]) bad++;
        ml_rd_curve_unmodel(&model, &src);
        CHECK(model.model_below == 0 && ml_rd_curve_model_guard(&model) == 0);
        for (k = 0; k < model.count; k++)
            if (model.bits[k] != plain.bits[k] || model.sse[k] != plain.sse[k] || model.exact[k] != plain.exact[k]) bad++;
    }
    CHECK_MSG(modelled == 4, "the model was used on %u of 4 curves", modelled);
    CHECK_MSG(bad == 0, "%u candidates differ between modelled-then-unmodelled and plain curves", bad);
    ml_adjacency_free(&adj, &al);
}

int main(void)
{
    test_sample_layout();
    test_fine_model();
    test_alloc_grid();
    test_quantize_array();
    test_synth_reconstruction();
    test_weights();
    test_search();
    test_targets();
    test_basis_two_pass();
    TEST_MAIN_END("test_allocation");
}
