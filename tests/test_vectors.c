/* Conformance: every vector in spec/vectors decodes to its expected integers, in
 * one piece and byte by byte (so old streams keep decoding). The encoder must also
 * reproduce the lossless vectors' bytes from the same input: a difference means the
 * bitstream changed (a new format version and new vectors) or an encoder choice the
 * format leaves open did (the permutation's choice among the ways to a triangle:
 * then the vector is made again by tools/mkvectors, in the same version, and the
 * reference decoder must decode it). Lossy vectors are free to be encoded better.
 * Run from the repository root. */
#include <stdio.h>
#include "testutil.h"
#include "vector_set.h"
#include "codec_util.h"

static unsigned char *read_file(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *p;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END); n = ftell(f); fseek(f, 0, SEEK_SET);
    p = (unsigned char *)malloc((size_t)n + 1);
    if (p && fread(p, 1, (size_t)n, f) != (size_t)n) { free(p); p = NULL; }
    fclose(f);
    *size = (size_t)n;
    return p;
}

int main(void)
{
    size_t i;
    (void)anim_make; (void)anim_free; (void)encode_anim;  /* shared test helpers this test does not need */
    for (i = 0; i < VECTOR_COUNT; i++) {
        const vector_def *v = &vector_set[i];
        char path[512];
        size_t mlf_size, grid_size, k;
        unsigned char *mlf, *grid;
        uint32_t *tri, ntri, n = 0, V = v->gx * v->gy;
        float *f;
        int32_t *got;
        mem_out m = { 0, 0, 0 };
        ml_mesh *mesh = NULL;
        int same = 1;
        snprintf(path, sizeof(path), "spec/vectors/%s.mlf", v->name);
        mlf = read_file(path, &mlf_size);
        snprintf(path, sizeof(path), "spec/vectors/%s.grid", v->name);
        grid = read_file(path, &grid_size);
        CHECK_MSG(mlf && grid, "vector %s missing", v->name);
        if (!mlf || !grid) continue;
        CHECK(grid_size == (size_t)v->frames * V * 12);
        if (vector_mesh_of(v->name)) {
            /* CONN names another vector's payload: decoded (and encoded) with the
             * mesh of that vector's stream, which NAME.mesh names */
            size_t other_size = 0, named_size = 0;
            unsigned char *other, *named;
            snprintf(path, sizeof(path), "spec/vectors/%s.mesh", v->name);
            named = read_file(path, &named_size);
            CHECK_MSG(named && named_size == strlen(vector_mesh_of(v->name)) &&
                      memcmp(named, vector_mesh_of(v->name), named_size) == 0, "%s.mesh", v->name);
            free(named);
            snprintf(path, sizeof(path), "spec/vectors/%s.mlf", vector_mesh_of(v->name));
            other = read_file(path, &other_size);
            CHECK(other && ml_mesh_create(other, other_size, NULL, &mesh) == ML_OK);
            free(other);
            /* without it the stream stops at CONN */
            CHECK(decode_buf(mlf, mlf_size, 0, 0, NULL, NULL, 0, &n, V) == ML_ERR_NEED_MESH && n == 0);
        }
        got = (int32_t *)malloc(grid_size + 4);
        CHECK_MSG(decode_buf_mesh(mlf, mlf_size, 0, 0, NULL, got, v->frames, &n, V, mesh) == ML_OK && n == v->frames,
                  "vector %s does not decode", v->name);
        for (k = 0; k < grid_size / 4; k++) {
            uint32_t u = (uint32_t)grid[4 * k] | ((uint32_t)grid[4 * k + 1] << 8) |
                         ((uint32_t)grid[4 * k + 2] << 16) | ((uint32_t)grid[4 * k + 3] << 24);
            if ((uint32_t)got[k] != u) { same = 0; break; }
        }
        CHECK_MSG(same, "vector %s decodes to other integers", v->name);
        CHECK(decode_buf_mesh(mlf, mlf_size, 1, 0, NULL, got, v->frames, &n, V, mesh) == ML_OK && n == v->frames);
        f = vector_frames(v, &tri, &ntri);
        CHECK(vector_encode(v, f, tri, ntri, mesh, mem_write, &m) == ML_OK);
        /* only vectors of the version the encoder writes for them can be reproduced
         * (every stream is now written in the current version) */
        if (v->lossless && mlf_size > 22 && m.size > 22 && (mlf[16] | mlf[17] << 8) == (m.data[16] | m.data[17] << 8))
            CHECK_MSG(m.size == mlf_size && memcmp(m.data, mlf, mlf_size) == 0,
                      "vector %s: the encoder no longer produces these bytes (format change?)", v->name);
        free(m.data); free(f); free(tri); free(got); free(mlf); free(grid);
        ml_mesh_destroy(mesh);
    }
    TEST_MAIN_END("test_vectors");
}
