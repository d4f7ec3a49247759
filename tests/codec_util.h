/* Helpers for the library-level tests: a synthetic animation, encoding into memory,
 * and decoding a memory buffer fed in pieces. */
#ifndef MESHLIFT_CODEC_UTIL_H
#define MESHLIFT_CODEC_UTIL_H

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "meshlift.h"
#include "encoder_internal.h"

typedef struct mem_out { unsigned char *data; size_t size, cap; } mem_out;

static int mem_write(void *user, const void *data, size_t size)
{
    mem_out *m = (mem_out *)user;
    if (m->size + size > m->cap) {
        size_t cap = m->cap ? m->cap : 4096;
        unsigned char *p;
        while (cap < m->size + size) cap *= 2;
        p = (unsigned char *)realloc(m->data, cap);
        if (!p) return 1;
        m->data = p; m->cap = cap;
    }
    memcpy(m->data + m->size, data, size);
    m->size += size;
    return 0;
}

/* Failing allocator (ml_allocator with user = a `failing`): the k-th call
 * (1-based, fail_at) returns NULL; counts live blocks, for the tests that fail
 * every allocation in turn and check nothing leaks. */
typedef struct failing { size_t calls, fail_at, live; } failing;
static inline void *fail_alloc(void *u, size_t n)
{
    failing *f = (failing *)u;
    if (++f->calls == f->fail_at) return NULL;
    f->live++;
    return malloc(n);
}
static inline void fail_free(void *u, void *p)
{
    failing *f = (failing *)u;
    if (!p) return;
    f->live--;
    free(p);
}

/* A grid of gx*gy vertices on a wavy, rotating sheet: smooth non-rigid motion. */
typedef struct anim { uint32_t V, T, ntri; uint32_t *tri; float *xyz; } anim;

static void anim_make(anim *a, uint32_t gx, uint32_t gy, uint32_t T, double speed)
{
    uint32_t x, y, t, n = 0;
    a->V = gx * gy; a->T = T; a->ntri = 2 * (gx - 1) * (gy - 1);
    a->tri = (uint32_t *)malloc(3 * (size_t)a->ntri * sizeof(uint32_t));
    a->xyz = (float *)malloc((size_t)T * a->V * 3 * sizeof(float));
    for (y = 0; y + 1 < gy; y++)
        for (x = 0; x + 1 < gx; x++) {
            uint32_t v = y * gx + x;
            a->tri[n++] = v; a->tri[n++] = v + 1; a->tri[n++] = v + gx;
            a->tri[n++] = v + 1; a->tri[n++] = v + gx + 1; a->tri[n++] = v + gx;
        }
    for (t = 0; t < T; t++) {
        double ph = speed * t, c = cos(0.02 * t), s = sin(0.02 * t);
        for (y = 0; y < gy; y++)
            for (x = 0; x < gx; x++) {
                double u = (double)x / gx, w = (double)y / gy;
                double px = u, py = w, pz = 0.1 * sin(6.0 * u + ph) * cos(4.0 * w - 0.7 * ph);
                float *p = a->xyz + ((size_t)t * a->V + y * gx + x) * 3;
                p[0] = (float)(c * px - s * pz); p[1] = (float)py; p[2] = (float)(s * px + c * pz + 0.05 * t / (T + 1.0));
            }
    }
}

static void anim_free(anim *a) { free(a->tri); free(a->xyz); }

/* KG error (percent) of decoded frames against the input, and the largest error
 * in grid steps (inline: not every test that includes this file measures it). */
static inline double anim_kg_error(const anim *a, const float *dec, uint32_t frames, double step, double *max_steps)
{
    double err = 0.0, dev = 0.0;
    uint32_t t, v, k;
    *max_steps = 0.0;
    for (t = 0; t < frames; t++) {
        const float *o = a->xyz + (size_t)t * a->V * 3, *d = dec + (size_t)t * a->V * 3;
        double mean[3] = { 0, 0, 0 };
        for (v = 0; v < a->V; v++)
            for (k = 0; k < 3; k++) mean[k] += o[3 * v + k] / (double)a->V;
        for (v = 0; v < a->V; v++)
            for (k = 0; k < 3; k++) {
                const double e = (double)o[3 * v + k] - d[3 * v + k], m = o[3 * v + k] - mean[k];
                err += e * e;
                dev += m * m;
                if (fabs(e) / step > *max_steps) *max_steps = fabs(e) / step;
            }
    }
    return 100.0 * sqrt(err / dev);
}

/* Encodes all frames of a with cfg (write callback filled in) and the encoder's
 * internal switches `tools` (encoder_internal.h; 0: none). Returns the status. */
static ml_status encode_anim_tools(const anim *a, ml_encoder_config cfg, unsigned tools, mem_out *out)
{
    ml_encoder *e;
    ml_status s;
    uint32_t t;
    cfg.write = mem_write;
    cfg.write_user = out;
    if ((s = ml_encoder_create(&cfg, a->V, a->tri, a->ntri, &e)) != ML_OK) return s;
    if (tools) s = ml_encoder_internal_disable(e, tools);
    for (t = 0; t < a->T && s == ML_OK; t++) s = ml_encoder_push_frame(e, a->xyz + (size_t)t * a->V * 3);
    if (s == ML_OK) s = ml_encoder_finish(e);
    ml_encoder_destroy(e);
    return s;
}

/* Encodes all frames of a with cfg. Returns the status. */
static ml_status encode_anim(const anim *a, ml_encoder_config cfg, mem_out *out)
{
    return encode_anim_tools(a, cfg, 0, out);
}

/* Decodes buf feeding pieces whose sizes come from `piece` (0: whole buffer; 1: one
 * byte at a time; else pseudo-random 1..piece). Stores up to max_frames frames of
 * floats in frames (may be NULL) and grid integers in grid (may be NULL). Returns
 * the final status (of finish, or the first error); *nframes receives the count. */
static ml_status decode_buf_mesh(const unsigned char *buf, size_t size, size_t piece, uint64_t seed,
                                 float *frames, int32_t *grid, uint32_t max_frames, uint32_t *nframes,
                                 uint32_t V, const ml_mesh *mesh)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status s = ML_OK, fs;
    size_t pos = 0;
    uint32_t n = 0;
    float *tmpf = (float *)malloc((size_t)V * 3 * sizeof(float) + 4);
    int32_t *tmpi = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t) + 4);
    ml_decoder_config_default(&dc);
    dc.mesh = mesh;
    if (ml_decoder_create(&dc, &d) != ML_OK) { free(tmpf); free(tmpi); return ML_ERR_OUT_OF_MEMORY; }
    for (;;) {
        size_t want = size - pos, used = 0;
        uint32_t idx;
        if (piece == 1) want = want ? 1 : 0;
        else if (piece > 1 && want) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            want = 1 + (size_t)((seed >> 33) % piece);
            if (want > size - pos) want = size - pos;
        }
        if (want) { s = ml_decoder_push(d, buf + pos, want, &used); pos += used; }
        for (;;) {
            ml_status ps = grid ? ml_decoder_pull_frame_grid(d, tmpi, &idx) : ml_decoder_pull_frame(d, tmpf, &idx);
            if (ps != ML_OK) break;
            if (idx != n) { s = ML_ERR_CORRUPT; goto out; }
            if (n < max_frames) {
                if (frames) memcpy(frames + (size_t)n * V * 3, tmpf, (size_t)V * 3 * sizeof(float));
                if (grid) memcpy(grid + (size_t)n * V * 3, tmpi, (size_t)V * 3 * sizeof(int32_t));
            }
            n++;
        }
        if (s != ML_OK || pos == size) break;
    }
    fs = ml_decoder_finish(d);
    if (s == ML_OK) s = fs;
    for (;;) {  /* frames released by finish (none expected) and the final status */
        uint32_t idx;
        ml_status ps = grid ? ml_decoder_pull_frame_grid(d, tmpi, &idx) : ml_decoder_pull_frame(d, tmpf, &idx);
        if (ps != ML_OK) { if (ps != ML_END && s == ML_OK) s = ps; break; }
        n++;
    }
out:
    *nframes = n;
    ml_decoder_destroy(d);
    free(tmpf); free(tmpi);
    return s;
}

/* decode_buf_mesh without a mesh (the stream's own connectivity). */
static ml_status decode_buf(const unsigned char *buf, size_t size, size_t piece, uint64_t seed,
                            float *frames, int32_t *grid, uint32_t max_frames, uint32_t *nframes,
                            uint32_t V)
{
    return decode_buf_mesh(buf, size, piece, seed, frames, grid, max_frames, nframes, V, NULL);
}

#endif
