/* conn_size: meshlift's CONN chunk sizes, for the comparison with Draco
 * (bench/conn_bench/README.md).
 *
 *   conn_size --gen DIR      writes the generated test meshes to DIR/NAME.obj
 *   conn_size MESH.obj ...   one line per mesh: method, connectivity bytes and bits
 *                            per vertex (the whole CONN payload of a --reorder
 *                            stream: method byte, sizes, range coder flush), the
 *                            permutation's bytes and bits per vertex (the extra of
 *                            the default stream), the triangle list (method 0) for
 *                            reference, and the coder's operation counts
 *
 * The sizes are those of ml_conn_encode_mesh, the function the encoder calls, so
 * they are exactly what `meshlift encode` writes into CONN. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "obj.h"
#include "connectivity.h"
#include "memory.h"
#include "../../tests/mesh_gen.h"

static int hole_every_4x3(uint32_t x, uint32_t y) { return x % 4 == 2 && y % 3 == 1; }
static int hole_cut(uint32_t x, uint32_t y) { return x == 30 || (x % 7 == 3 && y % 5 == 2); }

static int write_mesh(const char *dir, const char *name, const tmesh *m)
{
    char path[1024], err[256];
    snprintf(path, sizeof(path), "%s/%s.obj", dir, name);
    if (obj_write_file(path, m->xyz, m->V, m->tri, m->T, err, sizeof(err)) != 0) {
        fprintf(stderr, "conn_size: %s\n", err);
        return 1;
    }
    printf("%s\n", path);
    return 0;
}

static int generate(const char *dir)
{
    static const uint32_t tunnels2[2][2] = { { 1, 1 }, { 3, 1 } };
    static uint32_t tunnels8[8][2];
    tmesh m, s;
    int r = 0, i;
    gen_grid(&m, 101, 81, hole_every_4x3, 5); r |= write_mesh(dir, "gen_grid_holes", &m); tm_free(&m);
    gen_grid(&m, 61, 50, hole_cut, 9); r |= write_mesh(dir, "gen_grid_two_parts", &m); tm_free(&m);
    gen_ico_sphere(&m, 2);
    for (i = 0; i < 7; i++) { gen_ico_sphere(&s, 3); tm_append(&m, &s, 3.0 * (i + 1)); tm_free(&s); }
    gen_grid(&s, 30, 20, hole_every_4x3, 2); tm_append(&m, &s, -3.0); tm_free(&s);
    r |= write_mesh(dir, "gen_components", &m); tm_free(&m);
    gen_torus(&m, 120, 40); r |= write_mesh(dir, "gen_torus", &m); tm_free(&m);
    gen_voxel_slab(&m, 5, 3, tunnels2, 2);
    for (i = 0; i < 4; i++) tm_subdivide(&m);
    r |= write_mesh(dir, "gen_double_torus", &m); tm_free(&m);
    for (i = 0; i < 8; i++) { tunnels8[i][0] = 1 + 2 * (uint32_t)(i % 4); tunnels8[i][1] = 1 + 2 * (uint32_t)(i / 4); }
    gen_voxel_slab(&m, 9, 5, (const uint32_t (*)[2])tunnels8, 8);
    for (i = 0; i < 3; i++) tm_subdivide(&m);
    r |= write_mesh(dir, "gen_genus8", &m); tm_free(&m);
    gen_ico_sphere(&m, 5); r |= write_mesh(dir, "gen_sphere", &m); tm_free(&m);
    return r;
}

int main(int argc, char **argv)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    int i;
    (void)gen_octa_sphere; (void)tm_shuffle;  /* generators this program does not use */
    if (argc == 3 && strcmp(argv[1], "--gen") == 0) return generate(argv[2]);
    if (argc < 2) { fprintf(stderr, "usage: conn_size --gen DIR | conn_size MESH.obj ...\n"); return 2; }
    printf("mesh\tV\tT\tmethod\tconn_bytes\tconn_bpv\tperm_bytes\tperm_bpv\tlist_bpv\tcomponents\tdummies\tsplits\tmerges\tenc_ms\n");
    for (i = 1; i < argc; i++) {
        obj_mesh m;
        char err[512];
        ml_buffer b, p, l;
        ml_conn_coded cr, cp;
        clock_t c0;
        double ms;
        if (obj_read_mesh(argv[i], &m, err, sizeof(err)) != 0) { fprintf(stderr, "conn_size: %s\n", err); return 1; }
        ml_buffer_init(&b, &a); ml_buffer_init(&p, &a); ml_buffer_init(&l, &a);
        c0 = clock();
        if (ml_conn_encode_mesh(m.triangles, m.triangle_count, m.vertex_count, 0, 1, &b, &cr, &a) != ML_OK ||
            ml_conn_encode_mesh(m.triangles, m.triangle_count, m.vertex_count, 0, 0, &p, &cp, &a) != ML_OK ||
            ml_conn_encode(m.triangles, m.triangle_count, &l, &a) != ML_OK) {
            fprintf(stderr, "conn_size: %s: out of memory\n", argv[i]);
            return 1;
        }
        ms = 1000.0 * (double)(clock() - c0) / CLOCKS_PER_SEC;
        printf("%s\t%u\t%u\t%s\t%zu\t%.4f\t%u\t%.4f\t%.4f\t%u\t%u\t%u\t%u\t%.1f\n", argv[i], m.vertex_count,
               m.triangle_count, cr.method ? "valence" : "list", b.size, 8.0 * b.size / m.vertex_count,
               cp.perm_bytes, 8.0 * cp.perm_bytes / m.vertex_count, 8.0 * l.size / m.vertex_count,
               cr.stats.components, cr.stats.dummies, cr.stats.splits, cr.stats.merges, ms);
        ml_conn_coded_free(&cr, &a); ml_conn_coded_free(&cp, &a);
        ml_buffer_free(&b); ml_buffer_free(&p); ml_buffer_free(&l);
        obj_mesh_free(&m);
    }
    return 0;
}
