/* tool_gains: each coding tool's gain on its own (issue 6), at KG error 0.3%.
 *
 *   tool_gains [--data DIR] [--kg K] [--repeat R] [NAME=FOLDER | NAME=FILE.pc2:TOPOLOGY.obj ...]
 *
 * Default: cow, samba and horse-gallop from DIR (default ../shared/data), K = 0.3,
 * decode timings best of R = 7. Prints markdown tables (bench/results/tool_gains.md).
 *
 * Method. The shipping lifting-mode encoder (public API, quality target) is run at
 * the quality that makes the real KG error of the decoded stream K: a secant search
 * on quality, whose slope is the encoder's lambda (log KG is nearly linear in it).
 * The stream (format version 3) is then parsed with the library's internals: every
 * GOP's quantized coefficients q (the range-coded residuals decoded, the spatial
 * prediction undone, and on the LF axes whose GOPD flag says so the temporal
 * prediction from the previous GOP's dequantized LF of the segment added back).
 * Re-coding q the shipping way (the LF temporal modes chosen again by the
 * encoder's rule, which must give the stream's flags) must give the stream's
 * payloads byte for byte; both are checked. Each variant codes the same q (so the
 * same steps and the same KG) in another way; its bpvf is the shipping stream's
 * bytes with every GOPD payload replaced by the variant's:
 *   coded       the variant's payload range-coded for real (ml_coef_encode or this
 *               file's context coder, which decodes back; the decode is checked);
 *               variants that are in the format are decoded back with the
 *               library's ml_gop_decode and compared with q;
 *   exact size  a static code whose length follows from the counts (Huffman code
 *               lengths, 12-bit static frequencies as rANS uses), tables counted;
 *   deflate     zlib's raw deflate of the residual bytes, one stream per GOP.
 * Keeping the steps is an approximation: a coder that costs more would move the
 * optimal steps. Two configurations check how much, each an encoder with an
 * internal knob searched to the same KG with the allocation re-run: the spatial
 * prediction off (ML_ENCODER_NO_SPATIAL_PREDICTION; its stream is transcoded to
 * the shipping coding, same q, to be decoded and measured) and the LF temporal
 * mode off (ML_ENCODER_NO_LF_TEMPORAL; a valid version 3 stream with no
 * temporal flag, decoded as it is). Their sizes are their own streams'. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <zlib.h>

#include "meshlift.h"
#include "metrics.h"
#include "seq_reader.h"

#include "buffer.h"
#include "bytes.h"
#include "chunk.h"
#include "coef_coder.h"
#include "connectivity.h"
#include "gop_codec.h"
#include "header.h"
#include "memory.h"
#include "mesh_adjacency.h"
#include "quantizer.h"
#include "range_coder.h"

#include "encoder_internal.h"

/* the internal encoder knobs a search can turn on */
enum { KNOB_NONE, KNOB_NO_PREDICTION, KNOB_NO_LF_TEMPORAL };

static void die(const char *what)
{
    fprintf(stderr, "tool_gains: %s\n", what);
    exit(1);
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) die("out of memory");
    return p;
}

/* Thread CPU time: the machine is shared, and time the thread spends descheduled
 * is not decoding. */
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint32_t mag(int32_t v) { return v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v; }

/* ---- the sequence and the shipping encoder ---- */

typedef struct clip {
    const char *name;
    float *seq;
    uint32_t V, F, ntri;
    const uint32_t *tri;
    seq_reader *reader;   /* owns tri */
} clip;

static void load_clip(clip *c, const char *name, const char *in, const char *topo)
{
    char err[512];
    uint32_t cap = 64;
    c->name = name;
    if (seq_reader_open(in, topo, 0, &c->reader, err, sizeof err) != 0) {
        fprintf(stderr, "tool_gains: %s: %s\n", in, err);
        exit(1);
    }
    c->V = seq_reader_vertex_count(c->reader);
    c->tri = seq_reader_triangles(c->reader, &c->ntri);
    c->F = 0;
    c->seq = (float *)xmalloc((size_t)cap * c->V * 3 * sizeof(float));
    for (;;) {
        int k;
        if (c->F == cap) {
            cap *= 2;
            if (!(c->seq = (float *)realloc(c->seq, (size_t)cap * c->V * 3 * sizeof(float)))) die("out of memory");
        }
        k = seq_reader_next(c->reader, c->seq + (size_t)c->F * c->V * 3, err, sizeof err);
        if (k < 0) { fprintf(stderr, "tool_gains: %s: %s\n", in, err); exit(1); }
        if (k == 0) break;
        c->F++;
    }
}

typedef struct sink { uint8_t *data; size_t size, cap; } sink;

static int sink_write(void *user, const void *data, size_t size)
{
    sink *s = (sink *)user;
    if (s->size + size > s->cap) {
        size_t cap = s->cap ? s->cap * 2 : 1 << 20;
        uint8_t *p;
        while (cap < s->size + size) cap *= 2;
        if (!(p = (uint8_t *)realloc(s->data, cap))) return 1;
        s->data = p;
        s->cap = cap;
    }
    memcpy(s->data + s->size, data, size);
    s->size += size;
    return 0;
}

/* The default lifting-mode encoder at a quality, with an internal knob or none. */
static void encode(const clip *c, double quality, int knob, sink *out)
{
    ml_encoder_config ec;
    ml_encoder *e;
    uint32_t t;
    ml_encoder_config_default(&ec);
    ec.quality = (float)quality;
    ec.frame_count = c->F;
    ec.write = sink_write;
    ec.write_user = out;
    out->size = 0;
    if (ml_encoder_create(&ec, c->V, c->tri, c->ntri, &e) != ML_OK) die("encoder create failed");
    if (ml_encoder_internal_disable(e, knob == KNOB_NO_PREDICTION ? ML_ENCODER_NO_SPATIAL_PREDICTION
                                       : knob == KNOB_NO_LF_TEMPORAL ? ML_ENCODER_NO_LF_TEMPORAL : 0u) != ML_OK)
        die("internal switch refused");
    for (t = 0; t < c->F; t++)
        if (ml_encoder_push_frame(e, c->seq + (size_t)t * c->V * 3) != ML_OK) die("encode failed");
    if (ml_encoder_finish(e) != ML_OK) die("encoder finish failed");
    ml_encoder_destroy(e);
}

/* Decodes with the library's decoder and returns the KG error in percent. */
static double stream_kg(const clip *c, const uint8_t *data, size_t size)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0, used;
    uint32_t n = 0;
    float *frame = (float *)xmalloc((size_t)c->V * 3 * sizeof(float));
    metrics m;
    metrics_result mr;
    ml_decoder_config_default(&dc);
    if (ml_decoder_create(&dc, &d) != ML_OK) die("decoder create failed");
    metrics_init(&m, c->V);
    while (pos < size) {
        if (ml_decoder_push(d, data + pos, size - pos, &used) != ML_OK) die("decode failed");
        pos += used;
        while (ml_decoder_pull_frame(d, frame, NULL) == ML_OK) {
            if (n >= c->F) die("decoded too many frames");
            metrics_add_frame(&m, c->seq + (size_t)n * c->V * 3, frame);
            n++;
        }
    }
    if (ml_decoder_finish(d) != ML_OK) die("decode incomplete");
    while (ml_decoder_pull_frame(d, frame, NULL) == ML_OK) {
        if (n >= c->F) die("decoded too many frames");
        metrics_add_frame(&m, c->seq + (size_t)n * c->V * 3, frame);
        n++;
    }
    if (n != c->F) die("decoded frame count differs");
    ml_decoder_destroy(d);
    free(frame);
    metrics_get(&m, &mr);
    return mr.kg_error_percent;
}

/* ---- the stream's coefficients ---- */

#define MAX_ARR (3 * (1 + 2 * ML_MAX_GOP_HIGH))

typedef struct gop {
    const uint8_t *payload;   /* into the stream's bytes */
    uint32_t size, hdr;       /* payload bytes, of which header */
    ml_gop_header h;
    ml_gop_layout lay;
    uint32_t seg_gop;         /* local index in its segment */
    uint32_t narr;            /* arrays in coding order */
    uint8_t band[MAX_ARR], axis[MAX_ARR];
    uint16_t frame[MAX_ARR];
    int32_t *q;               /* narr x V quantized values */
    int32_t *r;               /* narr x V shipping residuals (what the shipping coder codes) */
    uint32_t stream_flags;    /* the stream's ML_GOP_LF_TEMPORAL bits */
    uint32_t ship_flags;      /* the shipping coder's choice for these q (= stream_flags, checked,
                               * except for the knob's streams) */
    int32_t *P;               /* the dequantized low band a decoder holds after this GOP (3V,
                               * xyz interleaved, as ml_gop_decode takes prev_low) */
    int32_t prev;             /* the segment's previous GOP (whose P predicts this LF), or -1 */
    int32_t *prevf[MAX_ARR];  /* residuals of the band's previous frame in the GOP, same axis, or NULL */
    int32_t *parent[MAX_ARR]; /* residuals of HF_{j+1} frame k/2, same axis, or NULL */
} gop;

typedef struct stream {
    const uint8_t *data;
    size_t size;
    ml_stream_info info;
    uint32_t V, levels;
    ml_adjacency adj;         /* the stream's (version 2 prediction) */
    ml_adjacency none;        /* no earlier neighbours: version 1's coding */
    gop *g;
    uint32_t ngop;
    size_t payload_total;     /* bytes of all GOPD payloads */
    const float *table;       /* ml_coef_cost's table (the LF mode choice) */
    int32_t *slots;           /* one GOP's coefficient frames, for ml_gop_decode checks */
} stream;

static const int32_t *prev_low(const stream *st, const gop *g) { return g->prev >= 0 ? st->g[g->prev].P : NULL; }

static uint32_t band_at(uint32_t levels, uint32_t i) { return i == 0 ? 0 : levels + 1 - i; }

/* residual of the prediction over adj (contiguous arrays) */
static void residuals(const ml_adjacency *adj, const int32_t *q, uint32_t V, int chain, int32_t *res)
{
    uint32_t v;
    for (v = 0; v < V; v++) res[v] = q[v] - ml_predict(adj, q, 1, v, chain);
}

static void undo_residuals(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain)
{
    uint32_t v;
    for (v = 0; v < V; v++) x[v] += ml_predict(adj, x, 1, v, chain);
}

/* ---- how a variant codes a GOP ----
 *
 * An LF axis is coded as the residual of a spatial rule applied to either q or, in
 * the temporal mode, d = q - T(P) (T: format version 3's ml_lf_temporal, P the
 * previous GOP's dequantized LF of the segment). A variant lists candidate (rule,
 * temporal) pairs; with more than one, each GOP and axis takes the one whose
 * residuals ml_coef_cost prices lowest with a fresh model (the first on a tie), as
 * the encoder's ml_gop_lf_modes chooses between its two. The shipping coder is
 * { (spatial, no), (spatial, yes) }: the bench's choice must give the stream's
 * flags, and its re-coding the stream's bytes (both checked). */

enum { HF_SPATIAL, HF_RAW };
enum {
    LF_ADJ,        /* mean of earlier neighbours, else the previous vertex (versions 2, 3) */
    LF_INDEX,      /* the previous vertex: differences along the index (version 1, the paper) */
    LF_RAW,        /* no prediction */
    LF_ADJ_NOCHAIN /* mean of earlier neighbours, else 0 */
};

typedef struct lf_cand { int rule, temporal; } lf_cand;

typedef struct variant {
    int hf;
    int ncand;
    lf_cand cand[4];
} variant;

static const variant V_SHIP = { HF_SPATIAL, 2, { { LF_ADJ, 0 }, { LF_ADJ, 1 } } };

static double price(ml_coef_model *m, const float *table, const int32_t *v, uint32_t n)
{
    ml_coef_model_init(m);
    return ml_coef_cost(m, table, v, 1, n, 1, 0);
}

static int all_below(const int32_t *x, uint32_t n, int64_t bound)
{
    uint32_t i;
    for (i = 0; i < n; i++)
        if (x[i] >= bound || x[i] <= -bound) return 0;
    return 1;
}

/* Residuals of LF axis a of g under candidate c into res (x: scratch, V). Returns 0
 * when c does not apply: temporal with no previous GOP, or values outside what the
 * format codes (|d| <= 2^30, residuals < 2^30: the encoder's own limits). */
static int lf_residuals(const stream *st, const gop *g, uint32_t a, const lf_cand *c, int32_t *x, int32_t *res)
{
    const uint32_t V = st->V;
    const int32_t *q = g->q + (size_t)a * V, *P = prev_low(st, g);
    uint32_t v;
    if (c->temporal) {
        const uint32_t step = g->h.step[0][a];
        if (!P) return 0;
        for (v = 0; v < V; v++) {
            const int64_t d = (int64_t)q[v] - ml_lf_temporal(P[3 * (size_t)v + a], step);
            if (d > ML_COEF_MAX || d < -(int64_t)ML_COEF_MAX) return 0;
            x[v] = (int32_t)d;
        }
    } else memcpy(x, q, V * sizeof(int32_t));
    switch (c->rule) {
    case LF_ADJ: residuals(&st->adj, x, V, 1, res); break;
    case LF_INDEX: residuals(&st->none, x, V, 1, res); break;
    case LF_ADJ_NOCHAIN: residuals(&st->adj, x, V, 0, res); break;
    default: memcpy(res, x, V * sizeof(int32_t));
    }
    return !c->temporal || all_below(res, V, ML_COEF_MAX);
}

/* The variant's LF axis a of g: residuals into out, the chosen candidate returned.
 * When no candidate applies (a temporal-only variant in a segment's first GOP), the
 * first candidate's rule without the temporal mode. scratch: 2V. */
static lf_cand choose_lf(const stream *st, const gop *g, uint32_t a, const variant *var, int32_t *scratch, int32_t *out)
{
    int32_t *x = scratch, *res = scratch + st->V;
    ml_coef_model m;
    lf_cand best = { var->cand[0].rule, -1 };
    double best_cost = 0;
    int k;
    for (k = 0; k < var->ncand; k++) {
        double cost;
        if (!lf_residuals(st, g, a, &var->cand[k], x, res)) continue;
        if (var->ncand == 1) {
            memcpy(out, res, st->V * sizeof(int32_t));
            return var->cand[k];
        }
        cost = price(&m, st->table, res, st->V);
        if (best.temporal < 0 || cost < best_cost) {
            best = var->cand[k];
            best_cost = cost;
            memcpy(out, res, st->V * sizeof(int32_t));
        }
    }
    if (best.temporal < 0) {
        best.temporal = 0;
        if (!lf_residuals(st, g, a, &best, x, out)) die("no LF coding applies");
    }
    return best;
}

/* Parses a stream into every GOP's q and its shipping residuals (the shipping
 * coder's: spatial prediction over the stream's adjacency, the LF temporal mode
 * where the shipping choice takes it). knob: the encoder knob the stream was
 * written with. KNOB_NONE: the bench's choice of the LF modes must be the stream's
 * (checked); KNOB_NO_PREDICTION: coded without the spatial prediction, so its
 * residuals are undone over the empty adjacency. */
static void parse_stream(stream *st, const uint8_t *data, size_t size, int knob, const float *table)
{
    ml_allocator al = ml_allocator_resolve(NULL);
    uint32_t head_flags = 0, G = 0, K = 0, seg_gop = 0, cap = 64;
    size_t pos;
    int have_adj = 0;
    memset(st, 0, sizeof(*st));
    st->data = data;
    st->size = size;
    st->table = table;
    st->g = (gop *)xmalloc(cap * sizeof(gop));
    for (pos = ML_SIGNATURE_SIZE; pos + 12 <= size;) {
        const uint32_t len = ml_get_u32(data + pos);
        const uint8_t *type = data + pos + 4, *p = data + pos + 8;
        if (!memcmp(type, "HEAD", 4)) {
            if (ml_header_parse_flags(p, len, &st->info, &head_flags) != ML_OK) die("bad HEAD");
            st->V = st->info.vertex_count;
            st->levels = st->info.levels;
            G = 1u << st->levels;
            K = st->info.segment_gops;
        } else if (!memcmp(type, "CONN", 4)) {
            ml_conn_decoded cd;
            uint32_t *tri = (uint32_t *)xmalloc(sizeof(uint32_t) * 3 * ((size_t)st->info.triangle_count + 1));
            if (ml_conn_decode_full(p, len, st->V, st->info.triangle_count, head_flags, tri, &cd, &al) != ML_OK)
                die("bad CONN");
            if (!ml_adjacency_build(&st->adj, &al, st->V, cd.coded_tri ? cd.coded_tri : tri, st->info.triangle_count))
                die("out of memory");
            ml_conn_decoded_free(&cd, &al);
            free(tri);
            st->none.vertex_count = st->V;
            st->none.start = (uint32_t *)calloc((size_t)st->V + 1, sizeof(uint32_t));
            st->none.earlier = (uint32_t *)calloc(ML_ADJ_PAD, sizeof(uint32_t));
            if (!st->none.start || !st->none.earlier) die("out of memory");
            have_adj = 1;
        } else if (!memcmp(type, "GOPD", 4)) {
            gop *g;
            ml_coef_model model[ML_MAX_LEVELS + 1][3];
            ml_range_decoder r;
            uint32_t off, b, a, j, k, i, seg_len = 0, n = 0;
            const size_t V = st->V;
            if (!have_adj) die("GOPD before CONN");
            if (st->ngop == cap && !(st->g = (gop *)realloc(st->g, (cap *= 2) * sizeof(gop)))) die("out of memory");
            g = &st->g[st->ngop];
            memset(g, 0, sizeof(*g));
            if (ml_gop_parse_header(p, len, st->levels, &g->h, &off) != ML_OK) die("bad GOPD header");
            if (g->h.flags & ML_GOP_LAST_OF_SEGMENT) seg_len = seg_gop * G + g->h.frame_count;
            ml_gop_layout_of(st->levels, seg_gop, seg_len, &g->lay);
            g->seg_gop = seg_gop;
            seg_gop = (g->h.flags & ML_GOP_LAST_OF_SEGMENT) || (K && seg_gop + 1 == K) ? 0 : seg_gop + 1;
            g->payload = p;
            g->size = len;
            g->hdr = off;
            /* the decoder's prev_low: set by a GOP that is not its segment's last,
             * used by the next one (local index > 0) */
            g->prev = g->seg_gop > 0 ? (int32_t)st->ngop - 1 : -1;
            g->stream_flags = g->h.flags & ML_GOP_LF_TEMPORAL_ALL;
            if (g->stream_flags && (g->prev < 0 || st->info.format_version < 3)) die("LF temporal flag where none may be");
            for (j = 0; j <= st->levels; j++) {
                b = band_at(st->levels, j);
                for (k = 0; k < (j == 0 ? 1 : g->lay.high_count[b]); k++)
                    for (a = 0; a < 3; a++) {
                        if (n == MAX_ARR) die("too many arrays in a GOP");
                        g->band[n] = (uint8_t)b;
                        g->frame[n] = (uint16_t)k;
                        g->axis[n] = (uint8_t)a;
                        n++;
                    }
            }
            g->narr = n;
            g->q = (int32_t *)xmalloc(sizeof(int32_t) * n * V);
            g->r = (int32_t *)xmalloc(sizeof(int32_t) * n * V);
            g->P = (int32_t *)xmalloc(sizeof(int32_t) * 3 * V);
            for (b = 0; b <= st->levels; b++)
                for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
            ml_rdec_init(&r, p + off, len - off);
            for (i = 0; i < n; i++) {
                int32_t *x = g->q + (size_t)i * V;
                if (!ml_coef_decode(&r, &model[g->band[i]][g->axis[i]], x, 1, st->V)) die("bad coefficients");
                undo_residuals(knob == KNOB_NO_PREDICTION ? &st->none : &st->adj, x, st->V, g->band[i] == 0);
                if (g->band[i] == 0 && (g->stream_flags & ML_GOP_LF_TEMPORAL(g->axis[i]))) {
                    /* x holds d = q - T(P): add the temporal prediction back */
                    const int32_t *P = st->g[g->prev].P;
                    const uint32_t step = g->h.step[0][g->axis[i]];
                    uint32_t v;
                    for (v = 0; v < st->V; v++) {
                        const int64_t qv = (int64_t)x[v] + ml_lf_temporal(P[3 * (size_t)v + g->axis[i]], step);
                        if (qv > ML_COEF_MAX || qv < -(int64_t)ML_COEF_MAX) die("LF value out of range");
                        x[v] = (int32_t)qv;
                    }
                }
                if (g->band[i] != 0) residuals(&st->adj, x, st->V, 0, g->r + (size_t)i * V);
            }
            if (r.overrun || r.pos != len - off) die("GOPD payload not consumed exactly");
            /* what the decoder keeps for the next GOP: the LF dequantized */
            for (a = 0; a < 3; a++) {
                const uint32_t step = g->h.step[0][a], doff = ml_dequant_offset(step, g->h.bias[0][a]);
                uint32_t v;
                for (v = 0; v < st->V; v++) g->P[3 * (size_t)v + a] = ml_dequantize(g->q[(size_t)a * V + v], step, doff);
            }
            /* the shipping LF coding of these q: the encoder's choice, made again */
            {
                int32_t *scratch = (int32_t *)xmalloc(2 * V * sizeof(int32_t));
                g->ship_flags = 0;
                for (a = 0; a < 3; a++)
                    if (choose_lf(st, g, a, &V_SHIP, scratch, g->r + (size_t)a * V).temporal)
                        g->ship_flags |= ML_GOP_LF_TEMPORAL(a);
                free(scratch);
            }
            if (knob == KNOB_NONE && g->ship_flags != g->stream_flags) die("the bench's LF mode choice differs from the encoder's");
            /* the neighbours in time and scale of each high-band array */
            for (i = 0; i < n; i++) {
                uint32_t i2;
                for (i2 = 0; i2 < n; i2++) {
                    if (g->band[i] == 0 || g->band[i2] != g->band[i] || g->axis[i2] != g->axis[i]) continue;
                    if (g->frame[i2] + 1 == g->frame[i]) g->prevf[i] = g->r + (size_t)i2 * V;
                }
                for (i2 = 0; i2 < n; i2++) {
                    if (g->band[i] == 0 || g->band[i] == st->levels) continue;
                    if (g->band[i2] == g->band[i] + 1 && g->axis[i2] == g->axis[i] && g->frame[i2] == g->frame[i] / 2)
                        g->parent[i] = g->r + (size_t)i2 * V;
                }
            }
            st->payload_total += len;
            st->ngop++;
        }
        pos += 12 + (size_t)len;
    }
    if (!st->ngop) die("no GOPs");
    st->slots = (int32_t *)xmalloc(sizeof(int32_t) * MAX_ARR * (size_t)st->V);
}

static void free_stream(stream *st)
{
    ml_allocator al = ml_allocator_resolve(NULL);
    uint32_t k;
    for (k = 0; k < st->ngop; k++) { free(st->g[k].q); free(st->g[k].r); free(st->g[k].P); }
    free(st->g);
    free(st->slots);
    ml_adjacency_free(&st->adj, &al);
    free(st->none.start);
    free(st->none.earlier);
}

/* ---- variants coded with the format's coder ---- */

/* Points every coefficient frame of g at its own slot of st->slots, in coding
 * order (as the arrays are). */
static void frame_slots(const stream *st, const gop *g, ml_gop_frames *fr)
{
    uint32_t i, f = 0;
    memset(fr, 0, sizeof(*fr));
    for (i = 0; i < g->narr; i += 3, f++) {
        if (g->band[i] == 0) fr->low = st->slots + 3 * (size_t)st->V * f;
        else fr->high[g->band[i]][g->frame[i]] = st->slots + 3 * (size_t)st->V * f;
    }
}

/* Decodes a GOPD payload (header included) for g with the library's
 * ml_gop_parse_header and ml_gop_decode (adj NULL: version 1) and checks that it
 * gives g's q dequantized. */
static void check_decodes(const stream *st, const gop *g, const uint8_t *payload, uint32_t size, const ml_adjacency *adj)
{
    ml_gop_header h;
    ml_gop_frames fr;
    uint32_t off, i, v;
    if (ml_gop_parse_header(payload, size, st->levels, &h, &off) != ML_OK) die("variant GOPD header");
    frame_slots(st, g, &fr);
    if (ml_gop_decode(payload + off, size - off, &h, &g->lay, &fr, st->V, adj, prev_low(st, g)) != ML_OK)
        die("a variant in the format does not decode");
    for (i = 0; i < g->narr; i++) {
        const uint32_t b = g->band[i], a = g->axis[i];
        const uint32_t doff = ml_dequant_offset(g->h.step[b][a], g->h.bias[b][a]);
        const int32_t *x = st->slots + 3 * (size_t)st->V * (i / 3) + a;
        for (v = 0; v < st->V; v++)
            if (x[3 * (size_t)v] != ml_dequantize(g->q[(size_t)i * st->V + v], g->h.step[b][a], doff))
                die("a variant in the format decodes to other values");
    }
}

typedef struct coded {
    size_t bytes;        /* the whole stream with the variant's payloads */
    size_t lf_bytes;     /* the LF arrays alone, range-coded per GOP on their own */
    uint32_t temporal;   /* LF axes coded in the temporal mode */
    uint32_t with_prev;  /* LF axes that have a previous GOP */
} coded;

/* A GOP's payload: its header bytes (the temporal flags set as the variant
 * chose), then the variant's arrays range-coded as the format codes them. lf_out
 * (if not NULL) receives the three LF arrays range-coded alone; scratch: 5V. */
static uint32_t code_payload(const stream *st, const gop *g, const variant *var, int32_t *scratch, ml_buffer *out,
                             ml_buffer *lf_out)
{
    const size_t V = st->V;
    int32_t *lf = scratch + 2 * V;   /* the three LF residual arrays */
    ml_coef_model model[ML_MAX_LEVELS + 1][3];
    ml_range_encoder rc;
    uint32_t b, a, i, flags = 0;
    out->size = 0;
    ml_buffer_append(out, g->payload, g->hdr);
    for (a = 0; a < 3; a++)
        if (choose_lf(st, g, a, var, scratch, lf + a * V).temporal) flags |= ML_GOP_LF_TEMPORAL(a);
    if (g->hdr < 5) die("short GOPD header");
    /* payload byte 4 is the flags byte (u32 gop index first) */
    out->data[4] = (uint8_t)((g->h.flags & ~ML_GOP_LF_TEMPORAL_ALL) | flags);
    for (b = 0; b <= st->levels; b++)
        for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
    ml_renc_init(&rc, out);
    for (i = 0; i < g->narr; i++) {
        const int32_t *x;
        if (g->band[i] == 0) x = lf + (size_t)g->axis[i] * V;
        else x = var->hf == HF_RAW ? g->q + i * V : g->r + i * V;
        ml_coef_encode(&rc, &model[g->band[i]][g->axis[i]], x, 1, st->V);
    }
    ml_renc_flush(&rc);
    if (out->failed) die("out of memory");
    if (lf_out) {
        lf_out->size = 0;
        for (a = 0; a < 3; a++) ml_coef_model_init(&model[0][a]);
        ml_renc_init(&rc, lf_out);
        for (a = 0; a < 3; a++) ml_coef_encode(&rc, &model[0][a], lf + a * V, 1, st->V);
        ml_renc_flush(&rc);
        if (lf_out->failed) die("out of memory");
    }
    return flags;
}

/* Every GOP coded with the variant. verify: the variant is in the format (version
 * 3): each payload is decoded back with ml_gop_decode and checked. */
static coded variant_bytes(const stream *st, const variant *var, int verify, int32_t *scratch, ml_buffer *buf,
                           ml_buffer *lfbuf)
{
    coded c;
    uint32_t k, a;
    c.bytes = st->size - st->payload_total;
    c.lf_bytes = 0;
    c.temporal = c.with_prev = 0;
    for (k = 0; k < st->ngop; k++) {
        const gop *g = &st->g[k];
        const uint32_t flags = code_payload(st, g, var, scratch, buf, lfbuf);
        c.bytes += buf->size;
        c.lf_bytes += lfbuf->size;
        for (a = 0; a < 3; a++) c.temporal += (flags & ML_GOP_LF_TEMPORAL(a)) != 0;
        if (g->prev >= 0) c.with_prev += 3;
        if (verify) check_decodes(st, g, buf->data, (uint32_t)buf->size, &st->adj);
    }
    return c;
}

/* Whether coding st's q with the variant gives the stream's own payloads, byte
 * for byte (the variant is how the stream was coded). */
static int same_payloads(const stream *st, const variant *var, int32_t *scratch, ml_buffer *buf)
{
    uint32_t k;
    for (k = 0; k < st->ngop; k++) {
        code_payload(st, &st->g[k], var, scratch, buf, NULL);
        if (buf->size != st->g[k].size || memcmp(buf->data, st->g[k].payload, buf->size) != 0) return 0;
    }
    return 1;
}

/* The knob's stream (coded with no spatial prediction) re-coded the shipping way,
 * chunk for chunk: the same q, so the library's decoder reconstructs what the knob's
 * encoder meant. */
static void transcode(const stream *st, sink *out, int32_t *tmp)
{
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_buffer buf;
    size_t pos;
    uint32_t k = 0;
    ml_buffer_init(&buf, &al);
    out->size = 0;
    sink_write(out, st->data, ML_SIGNATURE_SIZE);
    for (pos = ML_SIGNATURE_SIZE; pos + 12 <= st->size;) {
        const uint32_t len = ml_get_u32(st->data + pos);
        const uint8_t *type = st->data + pos + 4;
        if (!memcmp(type, "GOPD", 4)) {
            uint8_t w[8];
            uLong crc;
            code_payload(st, &st->g[k++], &V_SHIP, tmp, &buf, NULL);
            ml_put_u32(w, (uint32_t)buf.size);
            memcpy(w + 4, "GOPD", 4);
            sink_write(out, w, 8);
            sink_write(out, buf.data, buf.size);
            crc = crc32(crc32(0L, Z_NULL, 0), (const Bytef *)"GOPD", 4);
            crc = crc32(crc, buf.data, (uInt)buf.size);
            ml_put_u32(w, (uint32_t)crc);
            sink_write(out, w, 4);
        } else sink_write(out, st->data + pos, 12 + (size_t)len);
        pos += 12 + (size_t)len;
    }
    ml_buffer_free(&buf);
}

/* ---- context variants: this file's coder, the format's binarisation with the
 * context magnitude given by a rule ---- */

enum {
    CTX_PREV2 = 1,    /* |r[i-1]| + |r[i-2]| (the format's) */
    CTX_NBR = 2,      /* twice the mean |r| of the earlier mesh neighbours */
    CTX_TIME = 4,     /* + |r| of the same vertex in the band's previous frame of the GOP */
    CTX_PARENT = 8,   /* + |r| of the same vertex in the parent subband (HF_{j+1}, frame k/2) */
    CTX_NONE = 0      /* no context: one adaptive model per decision (sign too) */
};

static int class_of(uint32_t m)
{
    if (m < 3) return (int)m;
    if (m < 5) return 3;
    if (m < 9) return 4;
    return 5;
}

static const int group_of[ML_COEF_CLASSES] = { 0, 0, 0, 1, 1, 2 };

static uint32_t clip9(uint32_t m) { return m > 9 ? 9 : m; }

/* Context magnitude of value i, from values a decoder has by then: earlier values
 * of the array, earlier neighbours (index < i), other arrays decoded before. The
 * terms of the sum are clipped to 9 (the class tells no sums above 9 apart, so that
 * changes nothing); the neighbours' mean is taken of unclipped magnitudes (clipping
 * before averaging would change it), each capped at 2^16 - 1, summed in 64 bits. */
static uint32_t ctx_at(int mode, const int32_t *r, uint32_t i, const ml_adjacency *adj,
                       const int32_t *prevf, const int32_t *parent)
{
    uint32_t c = 0;
    if (mode & CTX_PREV2) c += (i > 0 ? clip9(mag(r[i - 1])) : 0) + (i > 1 ? clip9(mag(r[i - 2])) : 0);
    if (mode & CTX_NBR) {
        const uint32_t s = adj->start[i], e = adj->start[i + 1];
        uint32_t k;
        uint64_t sum = 0;
        for (k = s; k < e; k++) {
            const uint32_t m = mag(r[adj->earlier[k]]);
            sum += m > 0xFFFF ? 0xFFFF : m;
        }
        if (e > s) {
            const uint64_t mean2 = (2 * sum + (e - s) / 2) / (e - s);   /* twice the mean, rounded */
            c += mean2 > 9 ? 9 : (uint32_t)mean2;
        }
    }
    if ((mode & CTX_TIME) && prevf) c += clip9(mag(prevf[i]));
    if ((mode & CTX_PARENT) && parent) c += clip9(mag(parent[i]));
    return c;
}

static void ctx_encode(ml_range_encoder *e, ml_coef_model *m, const int32_t *r, uint32_t n, int mode,
                       const ml_adjacency *adj, const int32_t *prevf, const int32_t *parent)
{
    uint32_t i;
    int32_t prev = 0;
    int any = 0;
    for (i = 0; i < n; i++) if (r[i]) { any = 1; break; }
    ml_renc_bit(e, &m->all_zero, any);
    if (!any) return;
    for (i = 0; i < n; i++) {
        const int32_t x = r[i];
        const uint32_t am = mag(x);
        const int cls = class_of(ctx_at(mode, r, i, adj, prevf, parent));
        ml_renc_bit(e, &m->zero[cls], x != 0);
        if (x != 0) {
            ml_renc_bit(e, &m->sign[mode == CTX_NONE ? 0 : (prev == 0 ? 0 : prev > 0 ? 1 : 2)], x < 0);
            ml_renc_bit(e, &m->gt1[cls], am > 1);
            if (am > 1) {
                uint32_t val = am - 1;
                int L = 0, k;
                ml_prob *pp = m->prefix[group_of[cls]];
                while ((val >> (L + 1)) != 0) L++;
                for (k = 0; k < L; k++) ml_renc_bit(e, &pp[k], 1);
                ml_renc_bit(e, &pp[L], 0);
                ml_renc_bypass(e, val & ((1u << L) - 1u), L);
            }
        }
        prev = x;
    }
}

static int ctx_decode(ml_range_decoder *d, ml_coef_model *m, int32_t *r, uint32_t n, int mode,
                      const ml_adjacency *adj, const int32_t *prevf, const int32_t *parent)
{
    uint32_t i;
    int32_t prev = 0;
    if (!ml_rdec_bit(d, &m->all_zero)) {
        memset(r, 0, n * sizeof(int32_t));
        return 1;
    }
    for (i = 0; i < n; i++) {
        const int cls = class_of(ctx_at(mode, r, i, adj, prevf, parent));
        int32_t x = 0;
        if (ml_rdec_bit(d, &m->zero[cls])) {
            const int neg = ml_rdec_bit(d, &m->sign[mode == CTX_NONE ? 0 : (prev == 0 ? 0 : prev > 0 ? 1 : 2)]);
            uint32_t am = 1;
            if (ml_rdec_bit(d, &m->gt1[cls])) {
                ml_prob *pp = m->prefix[group_of[cls]];
                int L = 0;
                while (ml_rdec_bit(d, &pp[L]))
                    if (++L >= 30) return 0;
                am = ((1u << L) | ml_rdec_bypass(d, L)) + 1;
            }
            x = neg ? -(int32_t)am : (int32_t)am;
        }
        r[i] = x;
        prev = x;
    }
    return 1;
}

/* Codes every GOP with context rule `mode` into bufs[k]; returns the stream bytes. */
static size_t ctx_bytes(const stream *st, int mode, ml_buffer *bufs)
{
    size_t total = st->size - st->payload_total;
    uint32_t k, i, b, a;
    for (k = 0; k < st->ngop; k++) {
        const gop *g = &st->g[k];
        ml_coef_model model[ML_MAX_LEVELS + 1][3];
        ml_range_encoder rc;
        ml_buffer *out = &bufs[k];
        out->size = 0;
        ml_buffer_append(out, g->payload, g->hdr);
        for (b = 0; b <= st->levels; b++)
            for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
        ml_renc_init(&rc, out);
        for (i = 0; i < g->narr; i++)
            ctx_encode(&rc, &model[g->band[i]][g->axis[i]], g->r + (size_t)i * st->V, st->V, mode, &st->adj,
                       g->prevf[i], g->parent[i]);
        ml_renc_flush(&rc);
        if (out->failed) die("out of memory");
        total += out->size;
    }
    return total;
}

/* Entropy-decodes every GOP of bufs with rule `mode` (mode < 0: the library's
 * ml_coef_decode, the format's coder) into dec (per GOP narr x V) and checks the
 * values. Returns the seconds the decoding took. */
static double ctx_decode_time(const stream *st, int mode, const ml_buffer *bufs, int32_t **dec)
{
    double t0 = now();
    uint32_t k, i, b, a;
    for (k = 0; k < st->ngop; k++) {
        const gop *g = &st->g[k];
        ml_coef_model model[ML_MAX_LEVELS + 1][3];
        ml_range_decoder rd;
        int32_t *base = dec[k];
        for (b = 0; b <= st->levels; b++)
            for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
        ml_rdec_init(&rd, bufs[k].data + g->hdr, bufs[k].size - g->hdr);
        for (i = 0; i < g->narr; i++) {
            int32_t *x = base + (size_t)i * st->V;
            ml_coef_model *m = &model[g->band[i]][g->axis[i]];
            int ok;
            if (mode < 0) ok = ml_coef_decode(&rd, m, x, 1, st->V);
            else {
                /* the context arrays are the decoded ones (same layout as g->r) */
                const int32_t *pf = g->prevf[i] ? base + (g->prevf[i] - g->r) : NULL;
                const int32_t *pa = g->parent[i] ? base + (g->parent[i] - g->r) : NULL;
                ok = ctx_decode(&rd, m, x, st->V, mode, &st->adj, pf, pa);
            }
            if (!ok) die("context decode failed");
        }
    }
    t0 = now() - t0;
    for (k = 0; k < st->ngop; k++)
        if (memcmp(dec[k], st->g[k].r, sizeof(int32_t) * st->g[k].narr * st->V) != 0) die("context decode mismatch");
    return t0;
}

/* ---- static coders and deflate ---- */

#define SYM 32   /* zigzag(r) 0..30, 31 = escape followed by Exp-Golomb 0 of zigzag - 31 */

static uint32_t zigzag(int32_t r) { return r >= 0 ? 2u * (uint32_t)r : 2u * mag(r) - 1u; }

static uint32_t eg0_bits(uint32_t x) /* Exp-Golomb order 0 of x */
{
    uint32_t L = 0;
    while (((x + 1) >> (L + 1)) != 0) L++;
    return 2 * L + 1;
}

/* histogram of the symbols of n values; returns the escape bits */
static double histogram(const int32_t *r, uint32_t n, uint32_t *cnt)
{
    uint32_t i;
    double esc = 0;
    for (i = 0; i < n; i++) {
        uint32_t z = zigzag(r[i]);
        if (z >= SYM - 1) { cnt[SYM - 1]++; esc += eg0_bits(z - (SYM - 1)); }
        else cnt[z]++;
    }
    return esc;
}

/* Static arithmetic code (as rANS codes it) from 12-bit frequencies: its exact
 * length from the counts, plus the table: 5 bits for the alphabet's size M (highest
 * used symbol + 1), then each frequency of symbols < M as Elias gamma of f + 1. */
static double static_freq_bits(const uint32_t *cnt)
{
    uint32_t total = 0, f[SYM], s, M = 0, sum = 0, big = 0;
    double bits = 5;
    for (s = 0; s < SYM; s++) { total += cnt[s]; if (cnt[s]) M = s + 1; }
    if (!total) return 0;
    for (s = 0; s < SYM; s++) {
        f[s] = cnt[s] ? (uint32_t)((double)cnt[s] * 4096.0 / total + 0.5) : 0;
        if (cnt[s] && !f[s]) f[s] = 1;
        sum += f[s];
        if (f[s] > f[big]) big = s;
    }
    f[big] += 4096 - sum;   /* the most frequent symbol takes the rounding */
    if (f[big] == 0 || f[big] > 4096) die("frequency normalisation");
    for (s = 0; s < M; s++) {
        uint32_t x = f[s] + 1, L = 0;
        while ((x >> (L + 1)) != 0) L++;
        bits += 2 * L + 1;
        if (cnt[s]) bits += (double)cnt[s] * log2(4096.0 / f[s]);
    }
    return bits;
}

/* Huffman code lengths for the counts (unrestricted length; the table below stores
 * up to 31), the code's exact length plus its table: 5 bits M, 5 bits per length. */
static double huffman_bits(const uint32_t *cnt)
{
    double w[2 * SYM];
    int parent[2 * SYM], alive[2 * SYM], n = 0, s, nodes, used = 0, M = 0;
    double bits = 5;
    for (s = 0; s < SYM; s++) {
        w[s] = cnt[s];
        alive[s] = cnt[s] > 0;
        parent[s] = -1;
        if (cnt[s]) { used++; M = s + 1; }
    }
    if (!used) return 0;
    nodes = SYM;
    for (n = used; n > 1; n--) {
        int a = -1, b = -1, i;
        for (i = 0; i < nodes; i++) {
            if (!alive[i]) continue;
            if (a < 0 || w[i] < w[a]) { b = a; a = i; }
            else if (b < 0 || w[i] < w[b]) b = i;
        }
        w[nodes] = w[a] + w[b];
        alive[nodes] = 1;
        parent[nodes] = -1;
        alive[a] = alive[b] = 0;
        parent[a] = parent[b] = nodes;
        nodes++;
    }
    for (s = 0; s < SYM; s++) {
        int L = 0, x = s;
        if (!cnt[s]) continue;
        while (parent[x] >= 0) { x = parent[x]; L++; }
        if (L > 31) die("Huffman code too long for its table");
        bits += (double)cnt[s] * L;   /* a single symbol: length 0 */
    }
    return bits + 5.0 * M;
}

typedef struct static_sizes { size_t freq_array, freq_band, huff_array, deflate; double deflate_s, rc_s; } static_sizes;

/* append zigzag LEB128 */
static void put_varint(ml_buffer *b, uint32_t z)
{
    while (z >= 0x80) { ml_buffer_append_u8(b, (z & 0x7F) | 0x80); z >>= 7; }
    ml_buffer_append_u8(b, z);
}

static void static_coders(const stream *st, int repeat, static_sizes *out)
{
    ml_allocator al = ml_allocator_resolve(NULL);
    const size_t fixed = st->size - st->payload_total;
    ml_buffer raw;
    uint8_t **zdata = (uint8_t **)xmalloc(st->ngop * sizeof(uint8_t *));
    size_t *zsize = (size_t *)xmalloc(st->ngop * sizeof(size_t)), *rawsize = (size_t *)xmalloc(st->ngop * sizeof(size_t));
    int32_t *dec = NULL;
    uint32_t k, i, maxarr = 0;
    int rep;
    ml_buffer_init(&raw, &al);
    out->freq_array = out->freq_band = out->huff_array = out->deflate = fixed;
    for (k = 0; k < st->ngop; k++) {
        const gop *g = &st->g[k];
        double fa = 0, fb = 0, ha = 0;
        uint32_t band_cnt[ML_MAX_LEVELS + 1][3][SYM];
        double band_esc[ML_MAX_LEVELS + 1][3];
        uint32_t b, a;
        z_stream z;
        memset(band_cnt, 0, sizeof(band_cnt));
        memset(band_esc, 0, sizeof(band_esc));
        if (g->narr > maxarr) maxarr = g->narr;
        raw.size = 0;
        for (i = 0; i < g->narr; i++) {
            const int32_t *r = g->r + (size_t)i * st->V;
            uint32_t cnt[SYM], v;
            double esc;
            memset(cnt, 0, sizeof(cnt));
            esc = histogram(r, st->V, cnt);
            /* one flag per array: all zero (then nothing else) */
            fa += 1 + (cnt[0] == st->V ? 0 : static_freq_bits(cnt) + esc);
            ha += 1 + (cnt[0] == st->V ? 0 : huffman_bits(cnt) + esc);
            band_esc[g->band[i]][g->axis[i]] += esc;
            for (v = 0; v < SYM; v++) band_cnt[g->band[i]][g->axis[i]][v] += cnt[v];
            for (v = 0; v < st->V; v++) put_varint(&raw, zigzag(r[v]));
        }
        for (b = 0; b <= st->levels; b++)
            for (a = 0; a < 3; a++) {
                uint32_t tot = 0, s;
                for (s = 0; s < SYM; s++) tot += band_cnt[b][a][s];
                fb += 1 + (band_cnt[b][a][0] == tot ? 0 : static_freq_bits(band_cnt[b][a]) + band_esc[b][a]);
            }
        /* rANS ends with its 32-bit state: 4 bytes per GOP */
        out->freq_array += g->hdr + 4 + (size_t)ceil(fa / 8.0);
        out->freq_band += g->hdr + 4 + (size_t)ceil(fb / 8.0);
        out->huff_array += g->hdr + (size_t)ceil(ha / 8.0);
        /* raw deflate, level 9, one stream per GOP (so a GOP still decodes alone) */
        memset(&z, 0, sizeof(z));
        if (deflateInit2(&z, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY) != Z_OK) die("deflateInit2");
        zsize[k] = deflateBound(&z, (uLong)raw.size);
        zdata[k] = (uint8_t *)xmalloc(zsize[k]);
        z.next_in = raw.data;
        z.avail_in = (uInt)raw.size;
        z.next_out = zdata[k];
        z.avail_out = (uInt)zsize[k];
        if (deflate(&z, Z_FINISH) != Z_STREAM_END) die("deflate");
        zsize[k] = z.total_out;
        rawsize[k] = raw.size;
        deflateEnd(&z);
        out->deflate += g->hdr + zsize[k];
    }
    /* decode speed of deflate: inflate and the varint parse, against the range decoder */
    dec = (int32_t *)xmalloc(sizeof(int32_t) * maxarr * st->V);
    {
        uint8_t *rb = NULL;
        size_t rbcap = 0;
        double best = 1e30, best_rc = 1e30;
        for (rep = 0; rep < repeat; rep++) {
            double t0 = now();
            for (k = 0; k < st->ngop; k++) {
                z_stream z;
                size_t p = 0, n = 0, total = (size_t)st->g[k].narr * st->V;
                if (rawsize[k] > rbcap) { free(rb); rb = (uint8_t *)xmalloc(rbcap = rawsize[k]); }
                memset(&z, 0, sizeof(z));
                if (inflateInit2(&z, -15) != Z_OK) die("inflateInit2");
                z.next_in = zdata[k];
                z.avail_in = (uInt)zsize[k];
                z.next_out = rb;
                z.avail_out = (uInt)rawsize[k];
                if (inflate(&z, Z_FINISH) != Z_STREAM_END) die("inflate");
                inflateEnd(&z);
                for (n = 0; n < total; n++) {
                    uint32_t zz = 0, sh = 0;
                    uint8_t c;
                    do { c = rb[p++]; zz |= (uint32_t)(c & 0x7F) << sh; sh += 7; } while (c & 0x80);
                    dec[n] = (zz & 1) ? -(int32_t)((zz + 1) >> 1) : (int32_t)(zz >> 1);
                }
            }
            t0 = now() - t0;
            if (t0 < best) best = t0;
            t0 = now();
            for (k = 0; k < st->ngop; k++) {
                const gop *g = &st->g[k];
                ml_coef_model model[ML_MAX_LEVELS + 1][3];
                ml_range_decoder rd;
                uint32_t b, a;
                for (b = 0; b <= st->levels; b++)
                    for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
                ml_rdec_init(&rd, g->payload + g->hdr, g->size - g->hdr);
                for (i = 0; i < g->narr; i++)
                    if (!ml_coef_decode(&rd, &model[g->band[i]][g->axis[i]], dec + (size_t)i * st->V, 1, st->V))
                        die("decode failed");
            }
            t0 = now() - t0;
            if (t0 < best_rc) best_rc = t0;
        }
        /* the last GOP's values, both ways, against the residuals */
        if (memcmp(dec, st->g[st->ngop - 1].r, sizeof(int32_t) * st->g[st->ngop - 1].narr * st->V) != 0)
            die("decode mismatch");
        out->deflate_s = best;
        out->rc_s = best_rc;
        free(rb);
    }
    for (k = 0; k < st->ngop; k++) free(zdata[k]);
    free(zdata); free(zsize); free(rawsize); free(dec);
    ml_buffer_free(&raw);
}

/* ---- GOP decode with and without the prediction (the library's ml_gop_decode) ---- */

static const variant V_V1 = { HF_RAW, 1, { { LF_INDEX, 0 } } };

/* Times ml_gop_decode over every GOP: version 3 (the shipping payloads, adj, the
 * previous GOP's LF for the temporal axes) and version 1 (payloads re-coded as
 * version 1 codes them: high bands raw, the low band as differences along the
 * index, no temporal mode; adj NULL), best of repeat; both checked. */
static void gop_decode_times(const stream *st, int repeat, double *t_v3, double *t_v1)
{
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_buffer *v1 = (ml_buffer *)xmalloc(st->ngop * sizeof(ml_buffer));
    ml_gop_header *h1 = (ml_gop_header *)xmalloc(st->ngop * sizeof(ml_gop_header));
    int32_t *tmp = (int32_t *)xmalloc(sizeof(int32_t) * 5 * st->V);
    int pass, rep;
    uint32_t k;
    for (k = 0; k < st->ngop; k++) {
        ml_buffer_init(&v1[k], &al);
        code_payload(st, &st->g[k], &V_V1, tmp, &v1[k], NULL);
        h1[k] = st->g[k].h;
        h1[k].flags &= ~ML_GOP_LF_TEMPORAL_ALL;
        check_decodes(st, &st->g[k], st->g[k].payload, st->g[k].size, &st->adj);
        check_decodes(st, &st->g[k], v1[k].data, (uint32_t)v1[k].size, NULL);
    }
    /* the two passes alternate, so drift of the shared machine hits both alike */
    *t_v3 = *t_v1 = 1e30;
    for (rep = 0; rep < repeat; rep++) {
        for (pass = 0; pass < 2; pass++) {
            double t0 = now();
            for (k = 0; k < st->ngop; k++) {
                const gop *g = &st->g[k];
                ml_gop_frames fr;
                frame_slots(st, g, &fr);
                if (pass == 0) {
                    if (ml_gop_decode(g->payload + g->hdr, g->size - g->hdr, &g->h, &g->lay, &fr, st->V, &st->adj,
                                      prev_low(st, g)) != ML_OK)
                        die("version 3 GOP decode failed");
                } else if (ml_gop_decode(v1[k].data + g->hdr, (uint32_t)(v1[k].size - g->hdr), &h1[k], &g->lay, &fr, st->V,
                                         NULL, NULL) != ML_OK)
                    die("version 1 GOP decode failed");
            }
            t0 = now() - t0;
            if (pass == 0 && t0 < *t_v3) *t_v3 = t0;
            if (pass == 1 && t0 < *t_v1) *t_v1 = t0;
        }
    }
    for (k = 0; k < st->ngop; k++) ml_buffer_free(&v1[k]);
    free(v1); free(h1); free(tmp);
}

/* ---- the search for the KG target ---- */

typedef struct point { double quality, kg; size_t bytes; } point;

/* Quality whose stream's real KG is within 0.1% of target (secant on log KG,
 * bisection safeguard; the best of at most 14 encodes), with an internal knob or
 * none. The stream measured is left in out (KNOB_NO_PREDICTION: the transcoded
 * stream is decoded, the knob's own stream stays in out; KNOB_NO_LF_TEMPORAL
 * writes a valid version 3 stream, decoded as it is). */
static point search(const clip *c, double target, int knob, sink *out, int32_t *tmp, const float *table)
{
    point lo = { 0, 0, 0 }, hi = { 0, 0, 0 }, best = { -1, 1e30, 0 }, p = { 0, 0, 0 };
    double qa = 50.0;
    int it, have_lo = 0, have_hi = 0;
    sink tc = { NULL, 0, 0 };
    for (it = 0; it < 14; it++) {
        p.quality = qa;
        encode(c, qa, knob, out);
        p.bytes = out->size;
        if (knob == KNOB_NO_PREDICTION) {
            stream st;
            parse_stream(&st, out->data, out->size, KNOB_NO_PREDICTION, table);
            transcode(&st, &tc, tmp);
            p.kg = stream_kg(c, tc.data, tc.size);
            free_stream(&st);
        } else p.kg = stream_kg(c, out->data, out->size);
        if (fabs(p.kg / target - 1.0) < fabs(best.kg / target - 1.0)) best = p;
        if (fabs(p.kg / target - 1.0) < 0.001) break;
        /* KG falls as quality rises */
        if (p.kg > target) { lo = p; have_lo = 1; } else { hi = p; have_hi = 1; }
        if (have_lo && have_hi) {
            double t = (log(lo.kg) - log(target)) / (log(lo.kg) - log(hi.kg));
            qa = lo.quality + t * (hi.quality - lo.quality);
            /* keep away from the bracket's ends (a plateau would stall the secant) */
            if (qa < lo.quality + 0.1 * (hi.quality - lo.quality) || qa > hi.quality - 0.1 * (hi.quality - lo.quality))
                qa = 0.5 * (lo.quality + hi.quality);
        } else {
            /* log KG falls by about ln2/9 per quality point (the step halves every 9) */
            double dq = log(p.kg / target) / (log(2.0) / 9.0);
            if (dq > 30) dq = 30;
            if (dq < -30) dq = -30;
            qa = p.quality + dq;
            if (qa > 100) qa = 100;
            if (qa < 0) qa = 0;
        }
    }
    if (best.quality != p.quality) encode(c, best.quality, knob, out);
    free(tc.data);
    return best;
}

/* ---- report ---- */

static double bpvf_of(const clip *c, double bytes) { return 8.0 * bytes / ((double)c->V * c->F); }

/* Every clip prints its rows in the same order; the summary collects them by
 * position (row_at counts the current clip's rows). */
#define MAX_ROWS 64
#define MAX_CLIPS 16
static struct { const char *tool, *config, *how; int shipping; double delta[MAX_CLIPS], bpvf[MAX_CLIPS], kg[MAX_CLIPS]; } summary[MAX_ROWS];
static int n_summary, row_at, n_clips;
static const char *clip_name[MAX_CLIPS];
static double clip_bpvf[MAX_CLIPS], clip_kg[MAX_CLIPS];

static void note_row(const char *tool, const char *config, const char *how, double delta, double bpvf, double kg,
                     int shipping)
{
    if (row_at >= MAX_ROWS || n_clips > MAX_CLIPS) return;
    if (row_at >= n_summary) {
        summary[row_at].tool = tool;
        summary[row_at].config = config;
        summary[row_at].how = how;
        summary[row_at].shipping = shipping;
        n_summary = row_at + 1;
    }
    summary[row_at].delta[n_clips - 1] = delta;
    summary[row_at].bpvf[n_clips - 1] = bpvf;
    summary[row_at].kg[n_clips - 1] = kg;
    row_at++;
}

static void row(const clip *c, const char *tool, const char *config, double bytes, double kg, double ship_bytes,
                const char *how, int shipping)
{
    const double delta = 100.0 * (bytes / ship_bytes - 1.0);
    printf("| %s | %s | %.4f | %.4f | %+.2f%% | %s |\n", tool, config, bpvf_of(c, bytes), kg, delta, how);
    note_row(tool, config, how, delta, bpvf_of(c, bytes), kg, shipping);
}

static void print_summary(void)
{
    int i, j;
    if (!n_clips) return;
    printf("\n### Summary: bpvf (change against the shipping encoder), KG reached\n\n| tool | configuration | how |");
    for (j = 0; j < n_clips; j++) printf(" %s |", clip_name[j]);
    printf("\n|---|---|---|");
    for (j = 0; j < n_clips; j++) printf("---|");
    printf("\n| shipping | format version 3, every tool on | measured (real encode, decode) |");
    for (j = 0; j < n_clips; j++) printf(" %.4f (KG %.4f%%) |", clip_bpvf[j], clip_kg[j]);
    printf("\n");
    for (i = 0; i < n_summary; i++) {
        /* leave out the shipping rows of each table (0 by construction) */
        int zero = summary[i].shipping;
        for (j = 0; j < n_clips && zero; j++) zero = summary[i].delta[j] == 0.0;
        if (zero) continue;
        printf("| %s | %s | %s |", summary[i].tool, summary[i].config, summary[i].how);
        for (j = 0; j < n_clips; j++) printf(" %.4f (%+.2f%%, KG %.4f%%) |", summary[i].bpvf[j], summary[i].delta[j], summary[i].kg[j]);
        printf("\n");
    }
}

/* A row of a variant coded with the format's coder: its config, the variant, and
 * whether it is in the format (then decoded back with ml_gop_decode). */
typedef struct vrow { const char *tool, *config; variant var; int in_format; } vrow;

static const char *const HOW_IN = "coded, same steps (in the format, decoded back)";
static const char *const HOW_OUT = "coded, same steps (not in the format)";

static void run_clip(const clip *c, double target, int repeat)
{
    sink ship = { NULL, 0, 0 }, knob = { NULL, 0, 0 }, knob_lf = { NULL, 0, 0 };
    stream st;
    point p, pk, pl;
    int32_t *tmp = (int32_t *)xmalloc(sizeof(int32_t) * 5 * (size_t)c->V);
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_buffer buf, lfbuf, *bufs;
    static float table[ML_COST_TABLE_SIZE];
    double sb, kg, t_v3, t_v1, sim_ship_all = 0;
    static_sizes ss;
    uint32_t k, i, ship_temporal = 0, with_prev = 0;
    int rep;
    int32_t **dec;
    coded cs;
    const double t_start = now();
    static const struct { int mode; const char *name; } ctxs[] = {
        { CTX_PREV2, "shipping: class of \\|r[i-1]\\|+\\|r[i-2]\\|" },
        { CTX_NONE, "no context (one adaptive model per decision, sign included)" },
        { CTX_NBR, "earlier mesh neighbours: 2 x mean \\|r\\|" },
        { CTX_NBR | CTX_TIME, "neighbours + previous time index (same band, same vertex)" },
        { CTX_NBR | CTX_PARENT, "neighbours + parent subband (HF_{j+1}, frame k/2)" },
        { CTX_NBR | CTX_TIME | CTX_PARENT, "neighbours + previous time index + parent" },
        { CTX_PREV2 | CTX_TIME, "shipping + previous time index" },
        { CTX_PREV2 | CTX_TIME | CTX_PARENT, "shipping + previous time index + parent" },
    };
    const int nctx = (int)(sizeof(ctxs) / sizeof(ctxs[0]));
    /* Spatial prediction off: the LF temporal mode stays a tool of its own, so where
     * the spatial rule is removed the LF axis still chooses, by the same cost,
     * between its values and their difference to the previous GOP's LF, each coded
     * with what is left (no prediction, or the index differences). */
    static const vrow spatial_rows[] = {
        { "spatial prediction", "off in the high bands (raw q); LF as shipping", { HF_RAW, 2, { { LF_ADJ, 0 }, { LF_ADJ, 1 } } }, 0 },
        { "spatial prediction", "off in the low band: raw q or raw difference to the previous GOP's LF, the cheaper per GOP and axis",
          { HF_SPATIAL, 2, { { LF_RAW, 0 }, { LF_RAW, 1 } } }, 0 },
        { "spatial prediction", "off in both (HF raw q; LF as the row above)", { HF_RAW, 2, { { LF_RAW, 0 }, { LF_RAW, 1 } } }, 0 },
        { "spatial prediction", "off: HF raw, LF index differences of q or of the difference to the previous GOP's LF, the cheaper (the knob's coding)",
          { HF_RAW, 2, { { LF_INDEX, 0 }, { LF_INDEX, 1 } } }, 0 },
    };
    static const vrow lf_rows[] = {
        { "LF", "without the temporal mode: spatial only (format version 2's LF coding)", { HF_SPATIAL, 1, { { LF_ADJ, 0 } } }, 1 },
        { "LF", "temporal only: every GOP but a segment's first, all axes, previous GOP then spatial", { HF_SPATIAL, 1, { { LF_ADJ, 1 } } }, 1 },
        { "LF", "paper: differences along the vertex index (no temporal mode; version 1's LF coding, HF as shipping)",
          { HF_SPATIAL, 1, { { LF_INDEX, 0 } } }, 0 },
        { "LF", "paper's index differences of q or of the difference to the previous GOP's LF, the cheaper per GOP and axis",
          { HF_SPATIAL, 2, { { LF_INDEX, 0 }, { LF_INDEX, 1 } } }, 0 },
        { "LF", "previous GOP's LF only, the difference coded raw (every GOP but a segment's first)", { HF_SPATIAL, 1, { { LF_RAW, 1 } } }, 0 },
        { "LF", "shipping without the previous-vertex fallback (no earlier neighbour: predicted 0)",
          { HF_SPATIAL, 2, { { LF_ADJ_NOCHAIN, 0 }, { LF_ADJ_NOCHAIN, 1 } } }, 0 },
        { "LF", "best per GOP and axis of spatial, index differences, previous GOP raw, previous GOP then spatial (+1 byte per GOP for the choices)",
          { HF_SPATIAL, 4, { { LF_ADJ, 0 }, { LF_INDEX, 0 }, { LF_RAW, 1 }, { LF_ADJ, 1 } } }, 0 },
    };
    const int nsp = (int)(sizeof(spatial_rows) / sizeof(spatial_rows[0]));
    const int nlf = (int)(sizeof(lf_rows) / sizeof(lf_rows[0]));
    coded sp_c[4], lf_c[8], v1_c, knob_lf_c;
    size_t ctx_size[8];
    double ctx_time[8], lib_time = 0;

    ml_coef_cost_table_init(table);
    ml_buffer_init(&buf, &al);
    ml_buffer_init(&lfbuf, &al);
    p = search(c, target, KNOB_NONE, &ship, tmp, table);
    parse_stream(&st, ship.data, ship.size, KNOB_NONE, table);
    sb = (double)ship.size;
    kg = p.kg;

    /* the shipping payloads re-coded must be the stream's own bytes (the temporal
     * flags chosen again included) */
    if (!same_payloads(&st, &V_SHIP, tmp, &buf)) die("re-coding differs from the stream");
    cs = variant_bytes(&st, &V_SHIP, 1, tmp, &buf, &lfbuf);
    if (cs.bytes != ship.size) die("shipping variant size differs");
    for (i = 0; i < (uint32_t)nsp; i++) sp_c[i] = variant_bytes(&st, &spatial_rows[i].var, spatial_rows[i].in_format, tmp, &buf, &lfbuf);
    for (i = 0; i < (uint32_t)nlf; i++) lf_c[i] = variant_bytes(&st, &lf_rows[i].var, lf_rows[i].in_format, tmp, &buf, &lfbuf);
    /* the best-of-four's choice is not in the format: a byte per GOP signals it */
    lf_c[nlf - 1].bytes += st.ngop;
    v1_c = variant_bytes(&st, &V_V1, 0, tmp, &buf, &lfbuf);
    for (k = 0; k < st.ngop; k++) {
        for (i = 0; i < 3; i++) ship_temporal += (st.g[k].stream_flags & ML_GOP_LF_TEMPORAL(i)) != 0;
        if (st.g[k].prev >= 0) with_prev += 3;
    }
    pk = search(c, target, KNOB_NO_PREDICTION, &knob, tmp, table);
    pl = search(c, target, KNOB_NO_LF_TEMPORAL, &knob_lf, tmp, table);
    {
        /* Each knob's stream is coded as the same-steps row it stands beside says
         * (checked byte for byte): no_prediction as HF raw, LF index differences of
         * q or of the temporal difference; no_lf_temporal as spatial only, no
         * temporal flag. The latter's LF alone is measured as the other rows'. */
        stream sk;
        parse_stream(&sk, knob.data, knob.size, KNOB_NO_PREDICTION, table);
        if (!same_payloads(&sk, &spatial_rows[3].var, tmp, &buf)) die("the no_prediction knob's stream is not the coding it is said to be");
        free_stream(&sk);
        parse_stream(&sk, knob_lf.data, knob_lf.size, KNOB_NO_LF_TEMPORAL, table);
        if (!same_payloads(&sk, &lf_rows[0].var, tmp, &buf)) die("the no_lf_temporal knob's stream is not version 2's LF coding");
        knob_lf_c = variant_bytes(&sk, &lf_rows[0].var, 1, tmp, &buf, &lfbuf);
        free_stream(&sk);
    }
    gop_decode_times(&st, repeat, &t_v3, &t_v1);

    /* contexts: coded, decoded back and timed */
    bufs = (ml_buffer *)xmalloc(nctx * st.ngop * sizeof(ml_buffer));
    dec = (int32_t **)xmalloc(st.ngop * sizeof(int32_t *));
    for (k = 0; k < st.ngop; k++) dec[k] = (int32_t *)xmalloc(sizeof(int32_t) * st.g[k].narr * st.V);
    for (k = 0; k < nctx * st.ngop; k++) ml_buffer_init(&bufs[k], &al);
    for (i = 0; i < (uint32_t)nctx; i++) {
        ctx_size[i] = ctx_bytes(&st, ctxs[i].mode, bufs + i * st.ngop);
        ctx_time[i] = 1e30;
    }
    for (k = 0; k < st.ngop; k++)
        if (bufs[k].size != st.g[k].size || memcmp(bufs[k].data, st.g[k].payload, bufs[k].size) != 0)
            die("the context coder's shipping rule differs from the format");
    /* one decode of each rule in turn, repeat times (drift hits every rule alike);
     * the library's decoder on the shipping bytes in the same rotation */
    lib_time = 1e30;
    for (rep = 0; rep < repeat; rep++) {
        double t;
        for (i = 0; i < (uint32_t)nctx; i++) {
            t = ctx_decode_time(&st, ctxs[i].mode, bufs + i * st.ngop, dec);
            if (t < ctx_time[i]) ctx_time[i] = t;
        }
        t = ctx_decode_time(&st, -1, bufs, dec);
        if (t < lib_time) lib_time = t;
    }

    for (k = 0; k < st.ngop; k++) {
        ml_coef_model m;
        for (i = 0; i < st.g[k].narr; i++) sim_ship_all += price(&m, table, st.g[k].r + (size_t)i * st.V, st.V);
    }
    static_coders(&st, repeat, &ss);

    if (n_clips < MAX_CLIPS) {
        clip_name[n_clips] = c->name;
        clip_bpvf[n_clips] = bpvf_of(c, sb);
        clip_kg[n_clips] = kg;
        n_clips++;
    }
    row_at = 0;
    printf("\n### %s: %u vertices, %u frames, %u GOPs\n\n", c->name, c->V, c->F, st.ngop);
    printf("Shipping encoder (format version %u, filter [4,2], 4 levels, segment 8 GOPs, rd allocation) at quality %.4f: "
           "%zu bytes, KG %.4f%% (target %.2f%%). The LF temporal mode is on in %u of the %u GOP axes that have a "
           "previous GOP in their segment.\n\n", st.info.format_version, p.quality, ship.size, kg, target, ship_temporal,
           with_prev);
    printf("| tool | configuration | bpvf | KG %% | vs shipping | how |\n|---|---|---|---|---|---|\n");
    row(c, "all", "shipping", sb, kg, sb, "measured (real encode, decode)", 1);
    for (i = 0; i < (uint32_t)nsp; i++)
        row(c, spatial_rows[i].tool, spatial_rows[i].config, (double)sp_c[i].bytes, kg, sb, spatial_rows[i].in_format ? HOW_IN : HOW_OUT, 0);
    row(c, "spatial prediction", "off: the knob's coding (row above), allocation re-run", (double)pk.bytes, pk.kg, sb,
        "measured (real encode, internal knob no_prediction; decoded after transcoding)", 0);
    row(c, "spatial prediction", "off and no temporal LF: HF raw, LF index differences (format version 1's coding)",
        (double)v1_c.bytes, kg, sb, "coded, same steps (in the format as version 1, decoded back)", 0);
    printf("\nLF temporal axes chosen where the spatial rule is off (of %u): raw %u, index differences %u.\n\n", with_prev,
           sp_c[1].temporal, sp_c[3].temporal);
    printf("| LF mode | configuration | bpvf | KG %% | vs shipping | LF alone | how |\n|---|---|---|---|---|---|---|\n");
    /* LF alone: the three LF arrays range-coded on their own per GOP, against the
     * shipping LF coded the same way (the high bands are the same in every row) */
#define LFROW(cfg, bytes, lfb, kgv, how) do { \
        const double d_ = 100.0 * ((double)(bytes) / sb - 1.0); \
        printf("| LF | %s | %.4f | %.4f | %+.2f%% | %s | %s |\n", cfg, bpvf_of(c, (double)(bytes)), kgv, d_, lfb, how); \
        note_row("LF", cfg, how, d_, bpvf_of(c, (double)(bytes)), kgv, 0); } while (0)
    {
        char t[64];
        snprintf(t, sizeof t, "%+.2f%%", 0.0);
        printf("| LF | shipping: best per GOP and axis of spatial and previous GOP then spatial (format version 3) | %.4f | %.4f | +0.00%% | %s | measured |\n",
               bpvf_of(c, sb), kg, t);
        note_row("LF", "shipping", "measured", 0.0, bpvf_of(c, sb), kg, 1);
        for (i = 0; i < (uint32_t)nlf; i++) {
            snprintf(t, sizeof t, "%+.2f%%", 100.0 * ((double)lf_c[i].lf_bytes / (double)cs.lf_bytes - 1.0));
            LFROW(lf_rows[i].config, lf_c[i].bytes, t, kg, lf_rows[i].in_format ? HOW_IN : HOW_OUT);
            if (i == 0) {
                snprintf(t, sizeof t, "%+.2f%%", 100.0 * ((double)knob_lf_c.lf_bytes / (double)cs.lf_bytes - 1.0));
                LFROW("without the temporal mode, allocation re-run", pl.bytes, t, pl.kg,
                      "measured (real encode, internal knob no_lf_temporal; library decode)");
            }
        }
    }
#undef LFROW
    printf("\nThe shipping LF arrays, range-coded alone, take %zu bytes: %.1f%% of the stream. Temporal axes (of %u "
           "with a previous GOP): shipping %u; temporal only %u; index differences or previous GOP %u; "
           "without the fallback %u; best of four (previous GOP raw or then spatial) %u. The row \"temporal only\" keeps "
           "a segment's first GOP spatial (nothing to predict from).\n\n",
           cs.lf_bytes, 100.0 * (double)cs.lf_bytes / sb, with_prev, cs.temporal, lf_c[1].temporal, lf_c[3].temporal,
           lf_c[5].temporal, lf_c[6].temporal);
    printf("| contexts | configuration | bpvf | KG %% | vs shipping | how | entropy decode (ms) | vs shipping rule |\n"
           "|---|---|---|---|---|---|---|---|\n");
    for (i = 0; i < (uint32_t)nctx; i++) {
        const char *how = i == 0 ? "measured (bytes identical to the stream's)"
                                 : "coded and decoded back, same steps (not in the format)";
        const double delta = 100.0 * ((double)ctx_size[i] / sb - 1.0);
        printf("| contexts | %s | %.4f | %.4f | %+.2f%% | %s | %.2f | %.2fx |\n", ctxs[i].name, bpvf_of(c, (double)ctx_size[i]),
               kg, delta, how, 1e3 * ctx_time[i], ctx_time[i] / ctx_time[0]);
        note_row("contexts", ctxs[i].name, how, delta, bpvf_of(c, (double)ctx_size[i]), kg, i == 0);
    }
    printf("\nDecode times: entropy decoding of every array of the stream by this file's generic context decoder "
           "(thread CPU time, best of %d, this process); the library's optimised ml_coef_decode takes %.2f ms on the shipping bytes. "
           "Whole-GOP decoding (ml_gop_decode: entropy decoding, prediction, dequantization) takes %.2f ms for "
           "version 3 (spatial prediction, temporal LF where flagged) and %.2f ms for the version 1 coding of the same values "
           "(no prediction, more bits to decode): version 3 takes %.2fx the time.\n\n",
           repeat, 1e3 * lib_time, 1e3 * t_v3, 1e3 * t_v1, t_v3 / t_v1);
    printf("| coder | configuration | bpvf | KG %% | vs shipping | how |\n|---|---|---|---|---|---|\n");
    row(c, "coder", "adaptive binary range coder (shipping)", sb, kg, sb, "measured", 1);
    row(c, "coder", "static per array: 12-bit frequencies (rANS), table in the stream", (double)ss.freq_array, kg, sb,
        "exact size from counts, same steps", 0);
    row(c, "coder", "static per band and axis of a GOP: 12-bit frequencies (rANS), table in the stream", (double)ss.freq_band,
        kg, sb, "exact size from counts, same steps", 0);
    row(c, "coder", "static per array: Huffman, code lengths in the stream", (double)ss.huff_array, kg, sb,
        "exact size from counts, same steps", 0);
    row(c, "coder", "raw deflate (zlib level 9) of the residuals as zigzag varints, per GOP", (double)ss.deflate, kg, sb,
        "measured (compressed, inflated back)", 0);
    printf("\nEntropy decoding of all arrays: range decoder %.2f ms, inflate + varint parse %.2f ms (%.2fx), thread CPU time, best of %d.\n"
           "All coefficient arrays priced by the rate model (ml_coef_cost): %.0f bits; coded: %.0f bits (%.3f%%).\n",
           1e3 * ss.rc_s, 1e3 * ss.deflate_s, ss.deflate_s / ss.rc_s, repeat, sim_ship_all,
           8.0 * (double)(st.payload_total), 100.0 * (sim_ship_all / (8.0 * (double)st.payload_total) - 1.0));
    fprintf(stderr, "tool_gains: %s done in %.1f s\n", c->name, now() - t_start);

    for (k = 0; k < nctx * st.ngop; k++) ml_buffer_free(&bufs[k]);
    for (k = 0; k < st.ngop; k++) free(dec[k]);
    free(bufs); free(dec);
    ml_buffer_free(&buf);
    ml_buffer_free(&lfbuf);
    free_stream(&st);
    free(ship.data); free(knob.data); free(knob_lf.data); free(tmp);
}

int main(int argc, char **argv)
{
    const char *data = "../shared/data";
    double target = 0.3;
    int repeat = 7, i, nclip = 0;
    char paths[3][2][1024];
    clip c;
    const char *spec[16];
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
        else if (!strcmp(argv[i], "--kg") && i + 1 < argc) target = atof(argv[++i]);
        else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
        else if (argv[i][0] != '-' && strchr(argv[i], '=') && nclip < 16) spec[nclip++] = argv[i];
        else {
            fprintf(stderr, "usage: tool_gains [--data DIR] [--kg K] [--repeat R] [NAME=FOLDER | NAME=FILE.pc2:TOPOLOGY.obj ...]\n");
            return 2;
        }
    }
    if (repeat < 1) repeat = 1;
    if (target <= 0) { fprintf(stderr, "tool_gains: --kg must be positive\n"); return 2; }
    printf("## Tool gains at KG %.2f%%\n", target);
    if (!nclip) {
        snprintf(paths[0][0], sizeof paths[0][0], "%s/cow/cow.pc2", data);
        snprintf(paths[0][1], sizeof paths[0][1], "%s/cow/cow.obj", data);
        snprintf(paths[1][0], sizeof paths[1][0], "%s/samba/samba.pc2", data);
        snprintf(paths[1][1], sizeof paths[1][1], "%s/samba/samba.obj", data);
        snprintf(paths[2][0], sizeof paths[2][0], "%s/horse-gallop", data);
        memset(&c, 0, sizeof c); load_clip(&c, "cow", paths[0][0], paths[0][1]); run_clip(&c, target, repeat);
        seq_reader_close(c.reader); free(c.seq);
        memset(&c, 0, sizeof c); load_clip(&c, "samba", paths[1][0], paths[1][1]); run_clip(&c, target, repeat);
        seq_reader_close(c.reader); free(c.seq);
        memset(&c, 0, sizeof c); load_clip(&c, "horse-gallop", paths[2][0], NULL); run_clip(&c, target, repeat);
        seq_reader_close(c.reader); free(c.seq);
    }
    for (i = 0; i < nclip; i++) {
        /* NAME=FOLDER or NAME=FILE.pc2:TOPOLOGY.obj */
        static char name[256], in[1024];
        const char *eq = strchr(spec[i], '='), *colon;
        size_t nl = (size_t)(eq - spec[i]);
        if (nl >= sizeof name) nl = sizeof name - 1;
        memcpy(name, spec[i], nl);
        name[nl] = 0;
        snprintf(in, sizeof in, "%s", eq + 1);
        colon = strchr(in, ':');
        memset(&c, 0, sizeof c);
        if (colon) { in[colon - in] = 0; load_clip(&c, name, in, colon + 1); }
        else load_clip(&c, name, in, NULL);
        run_clip(&c, target, repeat);
        seq_reader_close(c.reader);
        free(c.seq);
    }
    print_summary();
    return 0;
}
