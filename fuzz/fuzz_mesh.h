/* The fuzzers' known mesh: a small sheet every harness (and tools/mkfuzzcorpus, for
 * the seeds) encodes the same way, so that clips naming its connectivity (CONN
 * method 2, spec/format.md 4.5) decode past CONN when a harness gives a decoder
 * this mesh. Integer-valued motion: the same bytes on every machine. */
#ifndef MESHLIFT_FUZZ_MESH_H
#define MESHLIFT_FUZZ_MESH_H

#include <stdlib.h>
#include <string.h>
#include "meshlift.h"

#define FUZZ_MESH_GX 6u
#define FUZZ_MESH_GY 5u
#define FUZZ_MESH_V (FUZZ_MESH_GX * FUZZ_MESH_GY)
#define FUZZ_MESH_T (2u * (FUZZ_MESH_GX - 1u) * (FUZZ_MESH_GY - 1u))

typedef struct fuzz_mesh_out { unsigned char *data; size_t size, cap; } fuzz_mesh_out;

static int fuzz_mesh_write(void *user, const void *data, size_t size)
{
    fuzz_mesh_out *o = (fuzz_mesh_out *)user;
    if (o->size + size > o->cap) {
        size_t cap = o->cap ? o->cap : 1024;
        unsigned char *p;
        while (cap < o->size + size) cap *= 2;
        if (!(p = (unsigned char *)realloc(o->data, cap))) return 1;
        o->data = p;
        o->cap = cap;
    }
    memcpy(o->data + o->size, data, size);
    o->size += size;
    return 0;
}

/* A clip of the known mesh: `frames` frames of a wave of the given phase step,
 * encoded with cfg (its mesh field may name the known mesh). Returns the status. */
static ml_status fuzz_mesh_clip(uint32_t frames, uint32_t phase, ml_encoder_config cfg, fuzz_mesh_out *out)
{
    uint32_t tri[3 * FUZZ_MESH_T], x, y, t, n = 0;
    float xyz[3 * FUZZ_MESH_V];
    ml_encoder *e;
    ml_status s;
    for (y = 0; y + 1 < FUZZ_MESH_GY; y++)
        for (x = 0; x + 1 < FUZZ_MESH_GX; x++) {
            const uint32_t v = y * FUZZ_MESH_GX + x;
            tri[n++] = v; tri[n++] = v + 1; tri[n++] = v + FUZZ_MESH_GX;
            tri[n++] = v + 1; tri[n++] = v + FUZZ_MESH_GX + 1; tri[n++] = v + FUZZ_MESH_GX;
        }
    cfg.write = fuzz_mesh_write;
    cfg.write_user = out;
    if ((s = ml_encoder_create(&cfg, FUZZ_MESH_V, tri, FUZZ_MESH_T, &e)) != ML_OK) return s;
    for (t = 0; t < frames && s == ML_OK; t++) {
        for (y = 0; y < FUZZ_MESH_GY; y++)
            for (x = 0; x < FUZZ_MESH_GX; x++) {
                float *p = xyz + 3 * (y * FUZZ_MESH_GX + x);
                const int32_t ph = (int32_t)((x * 5 + y * 3 + t * phase) % 32) - 16;
                p[0] = (float)(int32_t)(x * 64 + t) / 64.0f;
                p[1] = (float)(int32_t)(y * 64) / 64.0f;
                p[2] = (float)(256 - ph * ph) / 64.0f;
            }
        s = ml_encoder_push_frame(e, xyz);
    }
    if (s == ML_OK) s = ml_encoder_finish(e);
    ml_encoder_destroy(e);
    return s;
}

/* The known mesh, made once from a default encode of its first clip (NULL if
 * that failed). Kept for the process: the harnesses give it to a decoder of
 * every input. */
static const ml_mesh *fuzz_known_mesh(void)
{
    static ml_mesh *mesh;
    static int tried;
    if (!tried) {
        ml_encoder_config c;
        fuzz_mesh_out o = { NULL, 0, 0 };
        tried = 1;
        ml_encoder_config_default(&c);
        c.levels = 2;
        c.segment_gops = 2;
        if (fuzz_mesh_clip(8, 3, c, &o) != ML_OK || ml_mesh_create(o.data, o.size, NULL, &mesh) != ML_OK)
            mesh = NULL;
        free(o.data);
    }
    return mesh;
}

#endif
