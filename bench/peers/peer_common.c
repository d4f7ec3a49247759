/* Shared plumbing of the peer programs (see peer_common.h). */
#include "peer_common.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "metrics.h"
#include "seq_reader.h"

int peer_parse_args(int argc, char **argv, peer_args *a, const char *prog)
{
    int i;
    memset(a, 0, sizeof *a);
    a->name = "";
    a->repeat = 3;
    for (i = 1; i < argc; i++) {
        const char *s = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(s, "--topology") && v) { a->topology = v; i++; }
        else if (!strcmp(s, "--name") && v) { a->name = v; i++; }
        else if (!strcmp(s, "--repeat") && v) { a->repeat = atoi(v); i++; }
        else if (!strcmp(s, "--quick")) a->quick = 1;
        else if (!strcmp(s, "--dump") && v) { a->dump = v; i++; }
        else if (s[0] != '-' && !a->in) a->in = s;
        else {
            fprintf(stderr, "usage: %s IN [--topology OBJ] [--name LABEL] [--repeat R] [--quick] [--dump PREFIX]\n", prog);
            return -1;
        }
    }
    if (!a->in) { fprintf(stderr, "%s: no input\n", prog); return -1; }
    if (a->repeat < 1) a->repeat = 1;
    return 0;
}

void peer_load(const peer_args *a, peer_seq *s)
{
    seq_reader *r;
    char err[512];
    uint32_t cap = 64, ntri;
    const uint32_t *tri;

    memset(s, 0, sizeof *s);
    if (seq_reader_open(a->in, a->topology, 0, &r, err, sizeof err) != 0) {
        fprintf(stderr, "peer: %s\n", err);
        exit(1);
    }
    s->V = seq_reader_vertex_count(r);
    tri = seq_reader_triangles(r, &ntri);
    s->T = ntri;
    s->tri = (uint32_t *)malloc((size_t)ntri * 3 * sizeof(uint32_t) + 1);
    s->xyz = (float *)malloc((size_t)cap * s->V * 3 * sizeof(float));
    if (!s->tri || !s->xyz) { fprintf(stderr, "peer: out of memory\n"); exit(1); }
    memcpy(s->tri, tri, (size_t)ntri * 3 * sizeof(uint32_t));
    for (;;) {
        int k;
        if (s->F == cap) {
            cap *= 2;
            s->xyz = (float *)realloc(s->xyz, (size_t)cap * s->V * 3 * sizeof(float));
            if (!s->xyz) { fprintf(stderr, "peer: out of memory\n"); exit(1); }
        }
        k = seq_reader_next(r, s->xyz + (size_t)s->F * s->V * 3, err, sizeof err);
        if (k < 0) { fprintf(stderr, "peer: %s\n", err); exit(1); }
        if (k == 0) break;
        s->F++;
    }
    seq_reader_close(r);
    if (s->F == 0 || s->V == 0) { fprintf(stderr, "peer: %s has no frames\n", a->in); exit(1); }
}

void peer_free(peer_seq *s)
{
    free(s->tri);
    free(s->xyz);
    memset(s, 0, sizeof *s);
}

double peer_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double peer_memcpy_seconds(const peer_seq *s, int repeat)
{
    size_t frame = (size_t)s->V * 3 * sizeof(float);
    char *dst = (char *)malloc(frame * s->F);
    double best = 1e30;
    int i;
    uint32_t t;
    if (!dst) return 0.0;
    /* copy frame by frame, as mlbench does. One untimed copy first faults the
     * destination's pages in (a memset would not: the compiler may turn malloc +
     * memset(0) into calloc, whose pages stay unmapped); then at least 3 timed runs,
     * the copy being cheap */
    if (repeat < 3) repeat = 3;
    for (i = -1; i < repeat; i++) {
        double t0 = peer_now();
        for (t = 0; t < s->F; t++) memcpy(dst + t * frame, (const char *)s->xyz + t * frame, frame);
        t0 = peer_now() - t0;
        if (i >= 0 && t0 < best) best = t0;
    }
    free(dst);
    return best;
}

peer_error peer_measure(const peer_seq *s, const float *dec)
{
    metrics m;
    metrics_result r;
    peer_error e;
    uint32_t t;
    size_t n = (size_t)s->V * 3;
    metrics_init(&m, s->V);
    for (t = 0; t < s->F; t++) metrics_add_frame(&m, s->xyz + t * n, dec + t * n);
    metrics_get(&m, &r);
    e.kg_percent = r.kg_error_percent;
    e.rmse_over_diag = r.rmse_over_diag;
    e.max_over_diag = r.max_error_over_diag;
    return e;
}

void peer_print_row(const peer_args *a, const peer_seq *s, const peer_row *r)
{
    double vf = (double)s->V * (double)s->F;
    printf("%s,%s,%s,%zu,%.4f,%.5f,%.4e,%.4e,%.4f,%.4f,%.1f,%.1f,%.1f,%zu,%zu,%u,%u\n",
           a->name, r->codec, r->params, r->bytes, 8.0 * (double)r->bytes / vf, r->err.kg_percent,
           r->err.rmse_over_diag, r->err.max_over_diag, r->enc_s, r->dec_s,
           r->enc_s > 0 ? vf / r->enc_s / 1e6 : 0.0, r->dec_s > 0 ? vf / r->dec_s / 1e6 : 0.0,
           r->copy_s > 0 ? vf / r->copy_s / 1e6 : 0.0, r->enc_peak, r->dec_peak, r->enc_latency,
           r->dec_latency);
    fflush(stdout);
}

void peer_dump(const peer_args *a, const char *suffix, const void *data, size_t n)
{
    char path[1024];
    FILE *f;
    if (!a->dump) return;
    snprintf(path, sizeof path, "%s-%s", a->dump, suffix);
    if (!(f = fopen(path, "wb")) || fwrite(data, 1, n, f) != n || fclose(f) != 0) {
        fprintf(stderr, "peer: cannot write %s\n", path);
        exit(1);
    }
}

void peer_bbox(const peer_seq *s, float lo[3], float hi[3])
{
    size_t i, n = (size_t)s->V * s->F;
    int c;
    for (c = 0; c < 3; c++) lo[c] = hi[c] = s->xyz[c];
    for (i = 0; i < n; i++)
        for (c = 0; c < 3; c++) {
            float v = s->xyz[3 * i + c];
            if (v < lo[c]) lo[c] = v;
            if (v > hi[c]) hi[c] = v;
        }
}
