/* The conformance vector set: each vector is an animation made with integer
 * arithmetic only (every coordinate is k / 256 exactly, so no libm or rounding
 * difference can change it) and an encoder configuration. tools/mkvectors writes
 * spec/vectors/NAME.mlf and NAME.grid (the decoded integer grid, int32 LE, frame by
 * frame); tests/test_vectors.c checks that the library decodes every .mlf to its
 * .grid and that encoding the same input gives the same bytes. */
#ifndef MESHLIFT_VECTOR_SET_H
#define MESHLIFT_VECTOR_SET_H

#include <stdint.h>
#include <stdlib.h>
#include "meshlift.h"

typedef struct vector_def {
    const char *name;
    uint32_t gx, gy, frames;
    ml_filter filter;
    uint32_t levels, segment_gops;
    int lossless;
    float quality;
    const char *what;
} vector_def;

static const vector_def vector_set[] = {
    { "v01_lossless_4-2_L4_K2", 6, 5, 40, ML_FILTER_4_2, 4, 2, 1, 0, "default filter, lossless, 2.5 GOPs per segment pattern" },
    { "v02_lossy_4-2_L4_K0", 8, 6, 37, ML_FILTER_4_2, 4, 0, 0, 50, "one segment, partial last GOP, lossy" },
    { "v03_lossy_2-0_L3_K1", 5, 5, 20, ML_FILTER_2_0, 3, 1, 0, 40, "no update step, a segment per GOP" },
    { "v04_lossy_2-2_L2_K3", 7, 4, 29, ML_FILTER_2_2, 2, 3, 0, 60, "5/3 filter" },
    { "v05_lossy_6-2_L5_K0", 6, 6, 70, ML_FILTER_6_2, 5, 0, 0, 45, "longest filter, 5 levels" },
    { "v06_lossless_6-2_L8_K0", 4, 3, 9, ML_FILTER_6_2, 8, 0, 1, 0, "8 levels on a stream shorter than one GOP" },
    { "v07_lossless_4-2_L0_K4", 4, 4, 6, ML_FILTER_4_2, 0, 4, 1, 0, "no transform (GOP of one frame)" },
    { "v08_single_frame", 5, 4, 1, ML_FILTER_4_2, 4, 8, 0, 50, "a single frame" },
    { "v09_no_frames", 3, 3, 0, ML_FILTER_4_2, 4, 8, 0, 50, "no frames at all" },
    { "v10_lossy_4-2_L4_K1_lowq", 9, 7, 33, ML_FILTER_4_2, 4, 1, 0, 5, "coarse steps: many zero arrays" },
    /* format version 2: spatial prediction */
    { "v11_v2_lossless_4-2_L4_K2", 7, 6, 40, ML_FILTER_4_2, 4, 2, 1, 0, "version 2, lossless: prediction residuals exact" },
    { "v12_v2_lossy_6-2_L5_K0", 8, 7, 45, ML_FILTER_6_2, 5, 0, 0, 40, "version 2, lossy, one segment" },
    { "v13_v2_lossy_2-0_L2_K3", 6, 9, 23, ML_FILTER_2_0, 2, 3, 0, 65, "version 2, no update step, partial last GOP" },
};
#define VECTOR_COUNT (sizeof(vector_set) / sizeof(vector_set[0]))

/* Integer-valued motion: a parabolic wave with a drift; every value is k/256. */
static float *vector_frames(const vector_def *v, uint32_t **tri, uint32_t *ntri)
{
    uint32_t V = v->gx * v->gy, x, y, t, n = 0;
    float *f = (float *)malloc(((size_t)v->frames * V * 3 + 1) * sizeof(float));
    *ntri = 2 * (v->gx - 1) * (v->gy - 1);
    *tri = (uint32_t *)malloc((3 * (size_t)*ntri + 1) * sizeof(uint32_t));
    for (y = 0; y + 1 < v->gy; y++)
        for (x = 0; x + 1 < v->gx; x++) {
            uint32_t i = y * v->gx + x;
            (*tri)[n++] = i; (*tri)[n++] = i + 1; (*tri)[n++] = i + v->gx;
            (*tri)[n++] = i + 1; (*tri)[n++] = i + v->gx + 1; (*tri)[n++] = i + v->gx;
        }
    for (t = 0; t < v->frames; t++)
        for (y = 0; y < v->gy; y++)
            for (x = 0; x < v->gx; x++) {
                int32_t ph = (int32_t)((x * 7 + y * 3 + t * 5) % 64) - 32;
                int32_t wave = 1024 - ph * ph;          /* parabola in [0, 1024] */
                float *p = f + ((size_t)t * V + y * v->gx + x) * 3;
                p[0] = (float)((int32_t)(x * 256) + (int32_t)(t * 3)) / 256.0f;
                p[1] = (float)((int32_t)(y * 256) - (int32_t)((t * t) % 97)) / 256.0f;
                p[2] = (float)(wave / 4 + (int32_t)((x * y * t) % 13)) / 256.0f;
            }
    return f;
}

static ml_encoder_config vector_config(const vector_def *v)
{
    ml_encoder_config c;
    ml_encoder_config_default(&c);
    c.filter = v->filter;
    c.levels = v->levels;
    c.segment_gops = v->segment_gops;
    c.lossless = v->lossless;
    if (!v->lossless) c.quality = v->quality;
    c.fps_num = 24;
    c.fps_den = 1;
    c.frame_count = v->frames;
    return c;
}

#endif
