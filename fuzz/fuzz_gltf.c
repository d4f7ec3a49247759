/* Fuzz target: the command line's glTF 2.0 import (cli/gltf_import.cpp on
 * tinygltf): loading, the scene's parts, the animation's plan and the baking of
 * frames (hierarchy, channels, skinning, morph targets).
 *
 * Input: byte 0 (bit 0: a .glb name, else .gltf; bits 1-2: which of frames 0, 1,
 * the middle and the last are evaluated besides the first), then the file.
 * Buffers come from data URIs or the .glb's own chunk (a relative URI names no
 * file here). Invariants: opening returns 0 or -1, an error names the file; an
 * accepted scene has triangle indices below its vertex count, at least one
 * frame, and each evaluated frame is finite or refused with a message naming the
 * file; its application chunks are readable. */
#include "fuzz_common.h"
#include <math.h>
#include <unistd.h>
#include "gltf_io.h"

/* Each frame's message names the file as the scene does ("path: ..."). */
static void gltf_fuzz_named(const char *err, const char *path)
{
    const size_t n = strlen(path);
    FUZZ_CHECK(strncmp(err, path, n) == 0 && err[n] == ':');
}

static void gltf_fuzz_frame(gltf_scene *scene, uint32_t k, float *xyz, uint32_t V, const char *path)
{
    char err[512];
    uint32_t i;
    err[0] = '\0';
    if (gltf_scene_frame(scene, k, xyz, err, sizeof(err)) == 0) {
        for (i = 0; i < 3 * V; i++) FUZZ_CHECK(isfinite(xyz[i]));
    } else {
        gltf_fuzz_named(err, path);
    }
}

FUZZ_ENTRY(gltf)
{
    char path[128], err[512];
    gltf_scene *scene = NULL;
    FILE *f;
    if (size < 1) return 0;
    snprintf(path, sizeof(path), "/tmp/meshlift-fuzz-gltf-%ld.%s", (long)getpid(), data[0] & 1 ? "glb" : "gltf");
    f = fopen(path, "wb");
    FUZZ_CHECK(f != NULL);
    FUZZ_CHECK(size == 1 || fwrite(data + 1, 1, size - 1, f) == size - 1);
    FUZZ_CHECK(fclose(f) == 0);
    err[0] = '\0';
    if (gltf_scene_open(path, NULL, &scene, err, sizeof(err)) != 0) {
        gltf_fuzz_named(err, path);
        FUZZ_CHECK(scene == NULL);
    } else {
        const uint32_t V = gltf_scene_vertex_count(scene), F = gltf_scene_frame_count(scene);
        uint32_t T = 0, i;
        const uint32_t *tri = gltf_scene_triangles(scene, &T);
        float *xyz;
        size_t c;
        unsigned sum = 0;
        FUZZ_CHECK(V >= 1 && F >= 1);
        for (i = 0; i < 3 * T; i++) FUZZ_CHECK(tri[i] < V);
        for (c = 0; c < gltf_scene_chunk_count(scene); c++) {
            char type[4];
            const void *p = NULL;
            size_t n = 0;
            gltf_scene_chunk(scene, c, type, &p, &n);
            FUZZ_CHECK(n == 0 || p != NULL);
            sum = (unsigned)crc32(sum, (const Bytef *)p, (uInt)n);   /* every byte read (ASan checks them) */
        }
        (void)sum;
        xyz = (float *)malloc(12u * (size_t)V);
        FUZZ_CHECK(xyz != NULL);
        gltf_fuzz_frame(scene, 0, xyz, V, path);
        switch ((data[0] >> 1) & 3) {
        case 1: if (F > 1) gltf_fuzz_frame(scene, 1, xyz, V, path); break;
        case 2: gltf_fuzz_frame(scene, F / 2, xyz, V, path); break;
        case 3: gltf_fuzz_frame(scene, F - 1, xyz, V, path); break;
        default: break;
        }
        free(xyz);
        gltf_scene_close(scene);
    }
    remove(path);
    return 0;
}
