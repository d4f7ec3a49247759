/* mkvectors DIR: writes the conformance vectors of tests/vector_set.h that DIR does
 * not have yet (NAME.mlf and NAME.grid) and DIR/README.md listing them all. Existing
 * vectors are never rewritten: they are streams of older format versions that must
 * keep decoding. New vectors are written in the current format version. */
#include <stdio.h>
#include <string.h>
#include "../tests/vector_set.h"
#include "../tests/codec_util.h"

static int write_file(const char *path, const void *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    if (!f) { fprintf(stderr, "mkvectors: cannot write %s\n", path); return 1; }
    if (size && fwrite(data, 1, size, f) != size) { fclose(f); fprintf(stderr, "mkvectors: write failed: %s\n", path); return 1; }
    return fclose(f) != 0;
}

static unsigned char *read_file(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *p;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END); n = ftell(f); fseek(f, 0, SEEK_SET);
    p = n >= 0 ? (unsigned char *)malloc((size_t)n + 1) : NULL;
    if (p && fread(p, 1, (size_t)n, f) != (size_t)n) { free(p); p = NULL; }
    fclose(f);
    *size = n >= 0 ? (size_t)n : 0;
    return p;
}

int main(int argc, char **argv)
{
    size_t i;
    char path[1024];
    FILE *readme;
    (void)anim_make; (void)anim_free; (void)encode_anim; (void)decode_buf;  /* shared test helpers this tool does not need */
    if (argc != 2) { fprintf(stderr, "usage: mkvectors DIR\n"); return 2; }
    snprintf(path, sizeof(path), "%s/README.md", argv[1]);
    if (!(readme = fopen(path, "w"))) { fprintf(stderr, "mkvectors: cannot write %s\n", path); return 1; }
    fprintf(readme, "# Conformance vectors\n\n"
            "Each `NAME.mlf` must decode to `NAME.grid`: the integer grid coordinates\n"
            "(section 12 of format.md) as int32 little-endian, x y z per vertex, vertex by\n"
            "vertex, frame by frame. Made by `tools/mkvectors.c` from `tests/vector_set.h`;\n"
            "checked by `tests/test_vectors.c` (decode, and re-encode to identical bytes).\n"
            "A vector with a `NAME.mesh` file (version 9) has CONN method 2: it names the\n"
            "CONN payload of the vector that file names, which the decoder must be given.\n\n"
            "| vector | vertices | frames | filter | levels | segment GOPs | coding | format | what it covers |\n"
            "|---|---|---|---|---|---|---|---|---|\n");
    for (i = 0; i < VECTOR_COUNT; i++) {
        const vector_def *v = &vector_set[i];
        static const char *fname[] = { "[2,0]", "[2,2]", "[4,2]", "[6,2]" };
        uint32_t *tri, ntri, n = 0, V = v->gx * v->gy;
        float *f = vector_frames(v, &tri, &ntri);
        mem_out m = { 0, 0, 0 };
        int32_t *grid;
        ml_mesh *mesh = NULL;
        ml_status s;
        snprintf(path, sizeof(path), "%s/%s.mlf", argv[1], v->name);
        {
            FILE *exists = fopen(path, "rb");
            if (exists) {
                unsigned char head[30];
                size_t got = fread(head, 1, sizeof(head), exists);
                fclose(exists);
                fprintf(readme, "| %s | %u | %u | %s | %u | %u | %s | %u | %s |\n", v->name, V, v->frames,
                        fname[v->filter], v->levels, v->segment_gops, v->basis == 2 ? "mixed" : v->basis ? "basis" : v->lossless ? "lossless" : "lossy",
                        got >= 18 ? (unsigned)(head[16] | head[17] << 8) : 0u, v->what);
                free(f); free(tri);
                continue;
            }
        }
        if (vector_mesh_of(v->name)) {
            /* the mesh of the vector whose CONN payload this one names */
            size_t size = 0;
            unsigned char *other;
            snprintf(path, sizeof(path), "%s/%s.mlf", argv[1], vector_mesh_of(v->name));
            other = read_file(path, &size);
            if (!other || ml_mesh_create(other, size, NULL, &mesh) != ML_OK) {
                fprintf(stderr, "mkvectors: %s: no mesh from %s\n", v->name, path);
                return 1;
            }
            free(other);
            snprintf(path, sizeof(path), "%s/%s.mesh", argv[1], v->name);
            if (write_file(path, vector_mesh_of(v->name), strlen(vector_mesh_of(v->name)))) return 1;
        }
        if ((s = vector_encode(v, f, tri, ntri, mesh, mem_write, &m)) != ML_OK) { fprintf(stderr, "mkvectors: %s: %s\n", v->name, ml_status_string(s)); return 1; }
        grid = (int32_t *)malloc(((size_t)v->frames * V * 3 + 1) * sizeof(int32_t));
        s = decode_buf_mesh(m.data, m.size, 0, 0, NULL, grid, v->frames, &n, V, mesh);
        ml_mesh_destroy(mesh);
        mesh = NULL;
        if (s != ML_OK || n != v->frames) { fprintf(stderr, "mkvectors: %s does not decode\n", v->name); return 1; }
        snprintf(path, sizeof(path), "%s/%s.mlf", argv[1], v->name);
        if (write_file(path, m.data, m.size)) return 1;
        snprintf(path, sizeof(path), "%s/%s.grid", argv[1], v->name);
        /* int32 little-endian whatever the host */
        {
            size_t k, count = (size_t)v->frames * V * 3;
            unsigned char *le = (unsigned char *)malloc(count * 4 + 1);
            for (k = 0; k < count; k++) {
                uint32_t u = (uint32_t)grid[k];
                le[4 * k] = (unsigned char)u; le[4 * k + 1] = (unsigned char)(u >> 8);
                le[4 * k + 2] = (unsigned char)(u >> 16); le[4 * k + 3] = (unsigned char)(u >> 24);
            }
            if (write_file(path, le, count * 4)) return 1;
            free(le);
        }
        fprintf(readme, "| %s | %u | %u | %s | %u | %u | %s | %u | %s |\n", v->name, V, v->frames, fname[v->filter],
                v->levels, v->segment_gops, v->basis == 2 ? "mixed" : v->basis ? "basis" : v->lossless ? "lossless" : "lossy",
                m.size >= 18 ? (unsigned)(m.data[16] | m.data[17] << 8) : 0u, v->what);
        free(grid); free(m.data); free(f); free(tri);
    }
    return fclose(readme) != 0;
}
