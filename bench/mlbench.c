/* mlbench: one meshlift operating point measured inside the process.
 *
 *   mlbench IN [--topology OBJ] [--quality Q | --lossless | --kg-error E | --rate R]
 *              [--mode lifting|basis|mixed|auto] [--allocation rd|rule] [--filter n,m]
 *              [--levels N] [--segment K] [--repeat R] [--csv] [--name LABEL]
 *
 * Loads the whole sequence into memory first (so file I/O is not timed), then
 * encodes into memory and decodes from memory R times each (the fastest run counts),
 * and reports: bytes, bpvf (every byte of the stream), KG error, RMSE and max error
 * over the bounding-box diagonal, encode and decode throughput in vertex-frames per
 * second on one thread, the throughput of memcpy of the decoded size in the same
 * process (the physical reference), peak heap of encoder and decoder (through the
 * allocator hooks), and latency: frames pushed before the first GOP chunk was
 * written, and frames of input represented by the bytes the decoder needed before
 * it returned frame 0.
 *
 * --mode auto measures both modes and reports the one `meshlift encode --mode auto`
 * keeps (cli/mode_choice.h: fewer bits at equal KG error), with the encode time of
 * what the CLI does for it: both encodes and a decode of each to measure it. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "meshlift.h"
#include "metrics.h"
#include "mode_choice.h"
#include "seq_reader.h"

typedef struct counter { size_t cur, peak; } counter;
static void *count_alloc(void *u, size_t n)
{
    counter *c = (counter *)u;
    size_t *p = (size_t *)malloc(n + 16);
    if (!p) return NULL;
    p[0] = n; c->cur += n;
    if (c->cur > c->peak) c->peak = c->cur;
    return (char *)p + 16;
}
static void count_free(void *u, void *ptr)
{
    counter *c = (counter *)u;
    size_t *p;
    if (!ptr) return;
    p = (size_t *)((char *)ptr - 16);
    c->cur -= p[0];
    free(p);
}

typedef struct sink {
    unsigned char *data; size_t size, cap;
    int first_gop_seen; uint32_t frames_at_first_gop;
    const uint32_t *frames_pushed;
} sink;

static int sink_write(void *user, const void *data, size_t size)
{
    sink *s = (sink *)user;
    if (s->size + size > s->cap) {
        size_t cap = s->cap ? s->cap * 2 : 1 << 20;
        unsigned char *p;
        while (cap < s->size + size) cap *= 2;
        if (!(p = (unsigned char *)realloc(s->data, cap))) return 1;
        s->data = p; s->cap = cap;
    }
    /* a chunk header is written as its own 8-byte piece: spot the first GOPD or BSEG */
    if (!s->first_gop_seen && size == 8 &&
        (memcmp((const char *)data + 4, "GOPD", 4) == 0 || memcmp((const char *)data + 4, "BSEG", 4) == 0)) {
        s->first_gop_seen = 1;
        s->frames_at_first_gop = *s->frames_pushed;
    }
    memcpy(s->data + s->size, data, size);
    s->size += size;
    return 0;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int parse_filter(const char *s, ml_filter *f)
{
    if (!strcmp(s, "2,0")) *f = ML_FILTER_2_0;
    else if (!strcmp(s, "2,2")) *f = ML_FILTER_2_2;
    else if (!strcmp(s, "4,2")) *f = ML_FILTER_4_2;
    else if (!strcmp(s, "6,2")) *f = ML_FILTER_6_2;
    else return 0;
    return 1;
}

static const char *filter_name(ml_filter f)
{
    static const char *n[] = { "2,0", "2,2", "4,2", "6,2" };
    return n[f];
}

/* One operating point, measured: the stream (in out), its error, the fastest of
 * `repeat` encodes and decodes, and memcpy of the decoded size in between. */
typedef struct point {
    sink out;
    metrics_result mr;
    double enc_s, dec_s, copy_s;
    counter enc_mem, dec_mem;
    uint32_t latency_dec;
} point;

static int decode_all(const sink *out, uint32_t V, uint32_t F, float *dec, counter *mem, uint32_t *latency,
                      int piece)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0, used;
    uint32_t n = 0;
    ml_decoder_config_default(&dc);
    if (mem) { dc.allocator.alloc = count_alloc; dc.allocator.free = count_free; dc.allocator.user = mem; }
    if (ml_decoder_create(&dc, &d) != ML_OK) return 0;
    while (pos < out->size) {
        /* in 4 KiB pieces, as a network player would */
        size_t want = piece && out->size - pos > 4096 ? 4096 : out->size - pos;
        ml_status s = ml_decoder_push(d, out->data + pos, want, &used);
        if (s != ML_OK) { fprintf(stderr, "mlbench: decode: %s\n", ml_status_string(s)); ml_decoder_destroy(d); return 0; }
        pos += used;
        while (n < F && ml_decoder_pull_frame(d, dec + (size_t)n * V * 3, NULL) == ML_OK) {
            if (n == 0 && latency) *latency = (uint32_t)((double)pos / (double)out->size * F + 0.999);
            n++;
        }
    }
    if (ml_decoder_finish(d) != ML_OK || n != F) {
        fprintf(stderr, "mlbench: decode incomplete (%u of %u)\n", n, F);
        ml_decoder_destroy(d);
        return 0;
    }
    ml_decoder_destroy(d);
    return 1;
}

static int measure(ml_encoder_config ec, const float *seq, uint32_t V, uint32_t F, const uint32_t *tri,
                   uint32_t ntri, int repeat, float *dec, point *pt)
{
    uint32_t frames_pushed = 0, t;
    metrics m;
    int i;
    memset(pt, 0, sizeof *pt);
    pt->enc_s = pt->dec_s = pt->copy_s = 1e30;
    pt->out.frames_pushed = &frames_pushed;
    for (i = 0; i < repeat; i++) {
        ml_encoder *e;
        double t0;
        pt->out.size = 0; pt->out.first_gop_seen = 0; frames_pushed = 0;
        ec.write = sink_write; ec.write_user = &pt->out;
        ec.allocator.alloc = count_alloc; ec.allocator.free = count_free; ec.allocator.user = &pt->enc_mem;
        ec.frame_count = F;
        t0 = now();
        if (ml_encoder_create(&ec, V, tri, ntri, &e) != ML_OK) { fprintf(stderr, "mlbench: encoder create failed\n"); return 0; }
        for (t = 0; t < F; t++) {
            ml_status s = ml_encoder_push_frame(e, seq + (size_t)t * V * 3);
            frames_pushed = t + 1;
            if (s != ML_OK) { fprintf(stderr, "mlbench: encode: %s\n", ml_status_string(s)); return 0; }
        }
        if (ml_encoder_finish(e) != ML_OK) { fprintf(stderr, "mlbench: finish failed\n"); return 0; }
        ml_encoder_destroy(e);
        t0 = now() - t0;
        if (t0 < pt->enc_s) pt->enc_s = t0;
    }
    pt->out.frames_pushed = NULL;
    for (i = 0; i < repeat; i++) {
        double t0 = now();
        if (!decode_all(&pt->out, V, F, dec, &pt->dec_mem, i == 0 ? &pt->latency_dec : NULL, 1)) return 0;
        t0 = now() - t0;
        if (t0 < pt->dec_s) pt->dec_s = t0;
    }
    for (i = 0; i < repeat; i++) {
        double t0 = now();
        for (t = 0; t < F; t++) memcpy(dec + (size_t)t * V * 3, seq + (size_t)t * V * 3, (size_t)V * 3 * sizeof(float));
        t0 = now() - t0;
        if (t0 < pt->copy_s) pt->copy_s = t0;
    }
    /* the memcpy overwrote dec: decode once more for the error */
    if (!decode_all(&pt->out, V, F, dec, NULL, NULL, 0)) return 0;
    metrics_init(&m, V);
    for (t = 0; t < F; t++) metrics_add_frame(&m, seq + (size_t)t * V * 3, dec + (size_t)t * V * 3);
    metrics_get(&m, &pt->mr);
    return 1;
}

int main(int argc, char **argv)
{
    const char *in = NULL, *topo = NULL, *name = "", *mode = "lifting";
    ml_encoder_config ec;
    seq_reader *r;
    char err[512];
    uint32_t V, F = 0, cap = 64, ntri;
    const uint32_t *tri;
    float *seq, *dec;
    int i, repeat = 3, csv = 0, segment_given = 0;
    point pts[2], *pt;
    const char *codec = "meshlift", *kept = "";
    double enc_s;

    ml_encoder_config_default(&ec);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--topology") && v) { topo = v; i++; }
        else if (!strcmp(a, "--quality") && v) { ec.quality = (float)atof(v); i++; }
        else if (!strcmp(a, "--lossless")) ec.lossless = 1;
        else if (!strcmp(a, "--allocation") && v) { ec.allocation = !strcmp(v, "rule") ? ML_ALLOCATION_RULE : ML_ALLOCATION_RD; i++; }
        else if (!strcmp(a, "--kg-error") && v) { ec.target = ML_TARGET_KG_ERROR; ec.target_value = atof(v); i++; }
        else if (!strcmp(a, "--rate") && v) { ec.target = ML_TARGET_RATE; ec.target_value = atof(v); i++; }
        else if (!strcmp(a, "--mode") && v && (!strcmp(v, "lifting") || !strcmp(v, "basis") || !strcmp(v, "mixed") || !strcmp(v, "auto"))) { mode = v; i++; }
        else if (!strcmp(a, "--filter") && v) { if (!parse_filter(v, &ec.filter)) { fprintf(stderr, "mlbench: bad --filter %s\n", v); return 2; } i++; }
        else if (!strcmp(a, "--levels") && v) { ec.levels = (uint32_t)atoi(v); i++; }
        else if (!strcmp(a, "--segment") && v) { ec.segment_gops = (uint32_t)atoi(v); segment_given = 1; i++; }
        else if (!strcmp(a, "--repeat") && v) { repeat = atoi(v); i++; }
        else if (!strcmp(a, "--name") && v) { name = v; i++; }
        else if (!strcmp(a, "--csv")) csv = 1;
        else if (!strcmp(a, "--reorder-triangles")) ec.reorder = ML_REORDER_TRIANGLES;
        else if (a[0] != '-' && !in) in = a;
        else { fprintf(stderr, "usage: mlbench IN [--topology OBJ] [--quality Q|--lossless|--kg-error E|--rate R] [--mode lifting|basis|mixed|auto] [--filter n,m] [--levels N] [--segment K] [--reorder-triangles] [--repeat R] [--csv] [--name L]\n"); return 2; }
    }
    if (!in) { fprintf(stderr, "mlbench: no input\n"); return 2; }
    if (repeat < 1) repeat = 1;
    if (seq_reader_open(in, topo, 0, &r, err, sizeof(err)) != 0) { fprintf(stderr, "mlbench: %s\n", err); return 1; }
    V = seq_reader_vertex_count(r);
    tri = seq_reader_triangles(r, &ntri);
    seq = (float *)malloc((size_t)cap * V * 3 * sizeof(float));
    for (;;) {
        int k;
        if (F == cap) { cap *= 2; seq = (float *)realloc(seq, (size_t)cap * V * 3 * sizeof(float)); }
        if (!seq) { fprintf(stderr, "mlbench: out of memory\n"); return 1; }
        k = seq_reader_next(r, seq + (size_t)F * V * 3, err, sizeof(err));
        if (k < 0) { fprintf(stderr, "mlbench: %s\n", err); return 1; }
        if (k == 0) break;
        F++;
    }
    dec = (float *)malloc((size_t)F * V * 3 * sizeof(float) + 1);
    if (!dec) { fprintf(stderr, "mlbench: out of memory\n"); return 1; }

    if (!strcmp(mode, "auto")) {
        /* both modes; the CLI's choice, at the cost of both encodes and a decode each */
        mode_candidate cand[2];
        int pick;
        ec.mode = ML_MODE_LIFTING;
        if (!measure(ec, seq, V, F, tri, ntri, repeat, dec, &pts[0])) return 1;
        ec.mode = ML_MODE_BASIS;
        if (!measure(ec, seq, V, F, tri, ntri, repeat, dec, &pts[1])) return 1;
        for (i = 0; i < 2; i++) {
            memset(&cand[i], 0, sizeof cand[i]);
            cand[i].mode_name = i ? "basis" : "lifting";
            cand[i].usable = 1;
            cand[i].bytes = pts[i].out.size;
            cand[i].frames = F;
            cand[i].vertices = V;
            cand[i].kg_error = pts[i].mr.kg_error_percent;
        }
        {
            mode_target t;
            t.kind = ec.target == ML_TARGET_RATE ? MODE_TARGET_RATE : ec.target == ML_TARGET_KG_ERROR ? MODE_TARGET_KG
                                                                                                   : MODE_TARGET_NONE;
            t.value = ec.target_value;
            for (i = 0; i < 2; i++) cand[i].rmse_over_diag = pts[i].mr.rmse_over_diag;
            pick = mode_choose(cand, 2, &t);
        }
        pt = &pts[pick];
        kept = pick ? " kept=basis" : " kept=lifting";
        codec = "meshlift-auto";
        enc_s = pts[0].enc_s + pts[1].enc_s + pts[0].dec_s + pts[1].dec_s;
        ec.mode = pick ? ML_MODE_BASIS : ML_MODE_LIFTING;
    } else {
        ec.mode = !strcmp(mode, "basis") ? ML_MODE_BASIS : !strcmp(mode, "mixed") ? ML_MODE_MIXED : ML_MODE_LIFTING;
        if (ec.mode == ML_MODE_BASIS) codec = "meshlift-basis";
        if (ec.mode == ML_MODE_MIXED) {
            /* the CLI's segments (256 frames) unless given; a target is met as the
             * library meets it, segment by segment (the CLI may search instead) */
            codec = "meshlift-mixed";
            if (!segment_given) ec.segment_gops = (256u >> ec.levels) ? 256u >> ec.levels : 1u;
        }
        if (!measure(ec, seq, V, F, tri, ntri, repeat, dec, &pts[0])) return 1;
        pt = &pts[0];
        enc_s = pt->enc_s;
    }
    {
        double vf = (double)V * F, bpvf = 8.0 * (double)pt->out.size / vf;
        char codec_name[64];
        /* ("-vo": the vertices' order kept, the triangles' not) */
        snprintf(codec_name, sizeof codec_name, "%s%s", codec, ec.reorder == ML_REORDER_TRIANGLES ? "-vo" : "");
        codec = codec_name;
        if (csv)
            printf("%s,%s,filter=%s levels=%u segment=%u mode=%s%s %s,%zu,%.4f,%.5f,%.4e,%.4e,%.4f,%.4f,%.1f,%.1f,%.1f,%zu,%zu,%u,%u\n",
                   name, codec, filter_name(ec.filter), ec.levels, ec.segment_gops, mode, kept,
                   ec.lossless ? "lossless" : "", pt->out.size, bpvf, pt->mr.kg_error_percent, pt->mr.rmse_over_diag,
                   pt->mr.max_error_over_diag, enc_s, pt->dec_s, vf / enc_s / 1e6, vf / pt->dec_s / 1e6,
                   vf / pt->copy_s / 1e6, pt->enc_mem.peak, pt->dec_mem.peak, pt->out.frames_at_first_gop, pt->latency_dec);
        else {
            printf("input %s: %u vertices, %u frames\n", in, V, F);
            printf("settings: mode %s%s, filter [%s], levels %u, segment %u GOPs, %s\n", mode, kept,
                   filter_name(ec.filter), ec.levels, ec.segment_gops, ec.lossless ? "lossless" : "lossy");
            if (!ec.lossless) printf("quality: %g\n", ec.quality);
            printf("bytes: %zu\nbpvf: %.4f\nKG error: %.5f %%\nRMSE/diag: %.4e\nmax/diag: %.4e\n", pt->out.size, bpvf,
                   pt->mr.kg_error_percent, pt->mr.rmse_over_diag, pt->mr.max_error_over_diag);
            printf("encode: %.4f s, %.2f M vertex-frames/s\n", enc_s, vf / enc_s / 1e6);
            printf("decode: %.4f s, %.2f M vertex-frames/s\n", pt->dec_s, vf / pt->dec_s / 1e6);
            printf("memcpy of decoded size: %.2f M vertex-frames/s (decode is %.1fx slower)\n", vf / pt->copy_s / 1e6,
                   pt->dec_s / pt->copy_s);
            printf("peak heap: encoder %zu bytes, decoder %zu bytes\n", pt->enc_mem.peak, pt->dec_mem.peak);
            printf("latency: encoder emitted its first segment chunk after %u frames; decoder returned frame 0 after %u frames of input\n",
                   pt->out.frames_at_first_gop, pt->latency_dec);
        }
    }
    seq_reader_close(r);
    free(seq); free(dec); free(pts[0].out.data);
    if (!strcmp(mode, "auto")) free(pts[1].out.data);
    return 0;
}
