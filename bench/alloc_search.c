/* alloc_search: how close the bit allocation comes to the best allocation a slow
 * search finds, on real encodes.
 *
 *   alloc_search IN [--topology OBJ] [--kg-error E] [--levels N] [--no-search]
 *
 * For a KG error target E it measures (every byte counted, error on the decoded
 * output):
 *   - the first version's per-level rule, its quality found by bisection to give E;
 *   - the allocation: streaming (per GOP) and two-pass (one lambda);
 *   - a greedy search over fixed per-subband steps (the same for every GOP): from
 *     the rule's steps made finer, repeatedly coarsen the one subband step (by a
 *     quarter octave) that saves the most bytes while KG error stays <= E, then try
 *     pairs (one subband finer, another coarser) until no move saves bytes.
 * Each evaluation is a complete encode and decode, so this takes minutes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "meshlift.h"
#include "metrics.h"
#include "seq_reader.h"

typedef struct seq { uint32_t V, F, ntri; const uint32_t *tri; float *xyz; } seq;
typedef struct mem { unsigned char *d; size_t n, cap; } mem;

static int mem_write(void *u, const void *data, size_t size)
{
    mem *m = (mem *)u;
    if (m->n + size > m->cap) {
        size_t cap = m->cap ? m->cap * 2 : 1 << 20;
        while (cap < m->n + size) cap *= 2;
        if (!(m->d = (unsigned char *)realloc(m->d, cap))) return 1;
        m->cap = cap;
    }
    memcpy(m->d + m->n, data, size);
    m->n += size;
    return 0;
}

static long evals;

/* Encodes with cfg and returns bytes; *kg receives the KG error of the decode. */
static size_t run(const seq *s, ml_encoder_config cfg, double *kg)
{
    static mem m;
    ml_encoder *e;
    ml_decoder_config dc;
    ml_decoder *d;
    metrics mt;
    metrics_result mr;
    float *f = (float *)malloc((size_t)s->V * 3 * sizeof(float));
    size_t pos = 0, used;
    uint32_t t, n = 0;
    m.n = 0;
    cfg.write = mem_write; cfg.write_user = &m; cfg.frame_count = s->F;
    if (ml_encoder_create(&cfg, s->V, s->tri, s->ntri, &e) != ML_OK) { fprintf(stderr, "create failed\n"); exit(1); }
    for (t = 0; t < s->F; t++) ml_encoder_push_frame(e, s->xyz + (size_t)t * s->V * 3);
    ml_encoder_finish(e);
    ml_encoder_destroy(e);
    ml_decoder_config_default(&dc);
    ml_decoder_create(&dc, &d);
    metrics_init(&mt, s->V);
    while (pos < m.n) {
        ml_decoder_push(d, m.d + pos, m.n - pos, &used);
        pos += used;
        while (ml_decoder_pull_frame(d, f, NULL) == ML_OK) { metrics_add_frame(&mt, s->xyz + (size_t)n * s->V * 3, f); n++; }
    }
    ml_decoder_destroy(d);
    metrics_get(&mt, &mr);
    free(f);
    evals++;
    *kg = mr.kg_error_percent;
    return m.n;
}

static double bpvf(const seq *s, size_t bytes) { return 8.0 * bytes / ((double)s->V * s->F); }

int main(int argc, char **argv)
{
    const char *in = NULL, *topo = NULL;
    double E = 0.5, kg;
    seq s;
    ml_encoder_config base, c;
    seq_reader *r;
    char err[512];
    uint32_t cap = 64, nsub, i, steps[27], best_steps[27];
    size_t bytes, rule_bytes, stream_bytes, two_bytes, best;
    double lo = 0, hi = 100, rule_q = 50, rule_kg = 0, stream_kg, two_kg, lambda;
    int k, search = 1;
    ml_encoder_config_default(&base);
    for (k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--topology") && k + 1 < argc) topo = argv[++k];
        else if (!strcmp(argv[k], "--kg-error") && k + 1 < argc) E = atof(argv[++k]);
        else if (!strcmp(argv[k], "--levels") && k + 1 < argc) base.levels = (uint32_t)atoi(argv[++k]);
        else if (!strcmp(argv[k], "--no-search")) search = 0;
        else if (!in) in = argv[k];
        else { fprintf(stderr, "usage: alloc_search IN [--topology OBJ] [--kg-error E] [--levels N] [--no-search]\n"); return 2; }
    }
    if (!in) { fprintf(stderr, "usage: alloc_search IN [--topology OBJ] [--kg-error E] [--levels N]\n"); return 2; }
    if (seq_reader_open(in, topo, 0, &r, err, sizeof(err)) != 0) { fprintf(stderr, "%s\n", err); return 1; }
    s.V = seq_reader_vertex_count(r); s.tri = seq_reader_triangles(r, &s.ntri); s.F = 0;
    s.xyz = (float *)malloc((size_t)cap * s.V * 3 * sizeof(float));
    for (;;) {
        int got;
        if (s.F == cap) { cap *= 2; s.xyz = (float *)realloc(s.xyz, (size_t)cap * s.V * 3 * sizeof(float)); }
        got = seq_reader_next(r, s.xyz + (size_t)s.F * s.V * 3, err, sizeof(err));
        if (got < 0) { fprintf(stderr, "%s\n", err); return 1; }
        if (!got) break;
        s.F++;
    }
    nsub = 3 * (base.levels + 1);
    printf("%s: %u vertices, %u frames; target KG error %.3f%%\n", in, s.V, s.F, E);

    /* the rule, its quality bisected to meet E */
    for (k = 0; k < 14; k++) {
        double q = 0.5 * (lo + hi);
        c = base; c.allocation = ML_ALLOCATION_RULE; c.quality = (float)q;
        bytes = run(&s, c, &kg);
        if (kg <= E) { hi = q; rule_q = q; rule_bytes = bytes; rule_kg = kg; } else lo = q;
    }
    c = base; c.allocation = ML_ALLOCATION_RULE; c.quality = (float)rule_q;
    rule_bytes = run(&s, c, &rule_kg);
    printf("rule (quality %.2f):        %.4f bpvf at KG %.4f%%\n", rule_q, bpvf(&s, rule_bytes), rule_kg);

    c = base; c.target = ML_TARGET_KG_ERROR; c.target_value = E;
    stream_bytes = run(&s, c, &stream_kg);
    printf("allocation, per GOP:        %.4f bpvf at KG %.4f%%\n", bpvf(&s, stream_bytes), stream_kg);
    {
        ml_encoder *e;
        uint32_t t;
        c = base; c.target = ML_TARGET_KG_ERROR; c.target_value = E; c.analysis_only = 1; c.frame_count = s.F;
        ml_encoder_create(&c, s.V, s.tri, s.ntri, &e);
        for (t = 0; t < s.F; t++) ml_encoder_push_frame(e, s.xyz + (size_t)t * s.V * 3);
        ml_encoder_finish(e);
        ml_encoder_analysis_lambda(e, ML_TARGET_KG_ERROR, E, &lambda);
        ml_encoder_destroy(e);
        c = base; c.target = ML_TARGET_LAMBDA; c.target_value = lambda;
        two_bytes = run(&s, c, &two_kg);
        printf("allocation, two-pass:       %.4f bpvf at KG %.4f%%\n", bpvf(&s, two_bytes), two_kg);
    }

    printf("allocation / rule: per GOP %.3f, two-pass %.3f\n", (double)stream_bytes / rule_bytes,
           (double)two_bytes / rule_bytes);
    /* greedy search from the rule's steps at a finer quality */
    if (search) {
        ml_encoder_config probe = base;
        double q0 = rule_q + 6.0, b0;
        uint32_t j;
        b0 = pow(2.0, (100.0 - q0) / 9.0);
        steps[0] = steps[1] = steps[2] = (uint32_t)(b0 + 0.5) ? (uint32_t)(b0 + 0.5) : 1;
        for (j = 1; j <= base.levels; j++) {
            uint32_t st = (uint32_t)(b0 * pow(2.0, (double)(base.levels - j + 1) / 2.0) + 0.5);
            steps[3 * j] = steps[3 * j + 1] = steps[3 * j + 2] = st ? st : 1;
        }
        (void)probe;
        c = base; c.allocation = ML_ALLOCATION_FIXED; c.fixed_steps = steps;
        best = run(&s, c, &kg);
        memcpy(best_steps, steps, sizeof(steps));
        printf("search start:               %.4f bpvf at KG %.4f%%\n", bpvf(&s, best), kg);
        for (;;) {
            size_t round_best = best;
            uint32_t move = nsub, a;
            int pair = 0;
            uint32_t pa = 0, pb = 0;
            for (i = 0; i < nsub; i++) {
                memcpy(steps, best_steps, sizeof(steps));
                steps[i] = (uint32_t)(steps[i] * 1.1892 + 0.5) > steps[i] ? (uint32_t)(steps[i] * 1.1892 + 0.5) : steps[i] + 1;
                c.fixed_steps = steps;
                bytes = run(&s, c, &kg);
                if (kg <= E && bytes < round_best) { round_best = bytes; move = i; }
            }
            if (move == nsub) {
                /* no single coarsening fits: one subband finer, another coarser */
                for (i = 0; i < nsub && !pair; i++) {
                    for (a = 0; a < nsub; a++) {
                        if (a == i || best_steps[i] <= 1) continue;
                        memcpy(steps, best_steps, sizeof(steps));
                        steps[i] = (uint32_t)(steps[i] / 1.1892 + 0.5) < steps[i] ? (uint32_t)(steps[i] / 1.1892 + 0.5) : steps[i] - 1;
                        if (!steps[i]) steps[i] = 1;
                        steps[a] = (uint32_t)(steps[a] * 1.4142 + 0.5);
                        c.fixed_steps = steps;
                        bytes = run(&s, c, &kg);
                        if (kg <= E && bytes < round_best) { round_best = bytes; pair = 1; pa = i; pb = a; break; }
                    }
                }
                if (!pair) break;
                best_steps[pa] = (uint32_t)(best_steps[pa] / 1.1892 + 0.5) < best_steps[pa] ? (uint32_t)(best_steps[pa] / 1.1892 + 0.5) : best_steps[pa] - 1;
                if (!best_steps[pa]) best_steps[pa] = 1;
                best_steps[pb] = (uint32_t)(best_steps[pb] * 1.4142 + 0.5);
            } else {
                best_steps[move] = (uint32_t)(best_steps[move] * 1.1892 + 0.5) > best_steps[move] ? (uint32_t)(best_steps[move] * 1.1892 + 0.5) : best_steps[move] + 1;
            }
            best = round_best;
            fprintf(stderr, "  search: %.4f bpvf after %ld encodes\n", bpvf(&s, best), evals);
        }
        c.fixed_steps = best_steps;
        best = run(&s, c, &kg);
        printf("greedy search (%ld encodes): %.4f bpvf at KG %.4f%%\n", evals, bpvf(&s, best), kg);
        printf("  steps (band: x y z):");
        for (j = 0; j <= base.levels; j++) printf("  %s%u: %u %u %u", j ? "HF" : "LF", j, best_steps[3 * j], best_steps[3 * j + 1], best_steps[3 * j + 2]);
        printf("\n");
        printf("allocation / search: per GOP %.3f, two-pass %.3f; rule / search %.3f\n",
               (double)stream_bytes / best, (double)two_bytes / best, (double)rule_bytes / best);
    }
    seq_reader_close(r);
    free(s.xyz);
    return 0;
}
