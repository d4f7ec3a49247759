/* Connectivity coding (CONN methods 0 and 1, spec/format.md section 4).
 *
 * Round trips on generated meshes: closed (subdivided octahedron and icosahedron),
 * open (grids with holes), several components, genus 1 to 3 (torus, voxel slabs
 * with tunnels), unused vertices, a single triangle, irregular grids and shuffled
 * labels; each with the permutation (the decoded list must equal the input exactly)
 * and reordered (the same oriented triangles under the coded vertex order). Meshes
 * the valence coder cannot take must fall back to the triangle list and round-trip
 * exactly too. Every truncation and garbage payloads go through the decoder (this
 * runs under ASan+UBSan in make check). Then the same through the public encoder
 * and decoder, and the HEAD flags. Run from the repository root. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "testutil.h"
#include "codec_util.h"
#include "mesh_gen.h"
#include "connectivity.h"
#include "conn_mesh.h"
#include "header.h"
#include "memory.h"

static void canon(uint32_t *t)
{
    while (t[0] > t[1] || t[0] > t[2]) { uint32_t a = t[0]; t[0] = t[1]; t[1] = t[2]; t[2] = a; }
}

static int cmp_tri(const void *x, const void *y)
{
    const uint32_t *a = (const uint32_t *)x, *b = (const uint32_t *)y;
    int i;
    for (i = 0; i < 3; i++) if (a[i] != b[i]) return a[i] < b[i] ? -1 : 1;
    return 0;
}

/* Same oriented triangles, in any order and rotation? */
static int same_triangle_set(const uint32_t *a, const uint32_t *b, uint32_t T)
{
    uint32_t *x = (uint32_t *)malloc(12 * (size_t)T + 4), *y = (uint32_t *)malloc(12 * (size_t)T + 4), t;
    int same;
    memcpy(x, a, 12 * (size_t)T);
    memcpy(y, b, 12 * (size_t)T);
    for (t = 0; t < T; t++) { canon(x + 3 * t); canon(y + 3 * t); }
    qsort(x, T, 12, cmp_tri);
    qsort(y, T, 12, cmp_tri);
    same = memcmp(x, y, 12 * (size_t)T) == 0;
    free(x); free(y);
    return same;
}

static int same_u32(const uint32_t *a, const uint32_t *b, size_t n)
{
    return n == 0 || memcmp(a, b, n * sizeof(uint32_t)) == 0;
}

static int allowed_error(ml_status s)
{
    return s == ML_ERR_CORRUPT || s == ML_ERR_UNSUPPORTED;
}

/* Garbage through the CONN decoder: every truncation of a valid payload, random bit
 * flips in it, random payloads. Nothing may crash or leak; an accepted payload
 * must give indices below V. */
static void garbage(const char *name, const uint8_t *p, size_t n, uint32_t V, uint32_t T, uint32_t flags,
                    const ml_allocator *a, uint64_t seed, int rounds)
{
    uint8_t *buf = (uint8_t *)malloc(n + 300);
    uint32_t *tri = (uint32_t *)malloc(12 * (size_t)T + 4);
    ml_conn_decoded cd;
    size_t len;
    int i, bad_trunc = 0, bad_flip = 0, bad_rand = 0;
    for (len = 0; len < n; len++) {
        ml_status s;
        memcpy(buf, p, len);
        s = ml_conn_decode_full(buf, (uint32_t)len, V, T, flags, tri, &cd, a);
        if (!allowed_error(s)) bad_trunc++;
        ml_conn_decoded_free(&cd, a);
    }
    for (i = 0; i < rounds; i++) {
        ml_status s;
        uint32_t k, t, flips = 1 + (uint32_t)(test_rng_next(&seed) % 3);
        memcpy(buf, p, n);
        for (k = 0; k < flips; k++) {
            size_t at = (size_t)(test_rng_next(&seed) % n);
            buf[at] ^= (uint8_t)(1u << (test_rng_next(&seed) % 8));
        }
        s = ml_conn_decode_full(buf, (uint32_t)n, V, T, flags, tri, &cd, a);
        if (s == ML_OK) {
            for (t = 0; t < 3 * T; t++) if (tri[t] >= V) bad_flip++;
        } else if (!allowed_error(s)) {
            bad_flip++;
        }
        ml_conn_decoded_free(&cd, a);
    }
    for (i = 0; i < rounds; i++) {
        ml_status s;
        uint32_t k, t, m = 1 + (uint32_t)(test_rng_next(&seed) % 299);
        for (k = 0; k < m; k++) buf[k] = (uint8_t)test_rng_next(&seed);
        buf[0] = (uint8_t)(test_rng_next(&seed) % 4 ? 1 : buf[0] % 3);
        s = ml_conn_decode_full(buf, m, V, T, flags, tri, &cd, a);
        if (s == ML_OK) {
            for (t = 0; t < 3 * T; t++) if (tri[t] >= V) bad_rand++;
        } else if (!allowed_error(s)) {
            bad_rand++;
        }
        ml_conn_decoded_free(&cd, a);
    }
    CHECK_MSG(bad_trunc == 0, "%s: %d truncations not rejected as corrupt", name, bad_trunc);
    CHECK_MSG(bad_flip == 0, "%s: %d flipped payloads misdecoded", name, bad_flip);
    CHECK_MSG(bad_rand == 0, "%s: %d random payloads misdecoded", name, bad_rand);
    free(buf);
    free(tri);
}

/* Encodes m the three ways (ML_REORDER_NONE, _ALL, _TRIANGLES) and checks the round
 * trips; returns the method. */
static uint32_t roundtrip(const char *name, const tmesh *m, uint32_t expect_method, int fuzz_rounds)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    uint32_t *tri = (uint32_t *)malloc(12 * (size_t)m->T + 4), method = 99, *full_perm = NULL;
    size_t bytes[3] = { 0, 0, 0 }, perm = 0, vertex_part = 0;
    int reorder;
    for (reorder = ML_REORDER_NONE; reorder <= ML_REORDER_TRIANGLES; reorder++) {
        ml_buffer out;
        ml_conn_coded cc;
        ml_conn_decoded cd;
        ml_status s;
        ml_buffer_init(&out, &a);
        s = ml_conn_encode_mesh(m->tri, m->T, m->V, 0, reorder, &out, &cc, &a);
        CHECK_MSG(s == ML_OK, "%s: encode %d", name, (int)s);
        if (s != ML_OK) { ml_buffer_free(&out); continue; }
        method = cc.method;
        CHECK_MSG(cc.method == expect_method, "%s: method %u, expected %u (verdict %d)", name, cc.method,
                  expect_method, cc.verdict);
        CHECK(cc.head_flags == (cc.method != 1 ? 0 : reorder == ML_REORDER_ALL ? ML_HEAD_FLAG_TRAVERSAL
                                : reorder == ML_REORDER_TRIANGLES ? ML_HEAD_FLAG_TRIANGLES_CODED : 0));
        s = ml_conn_decode_full(out.data, (uint32_t)out.size, m->V, m->T, cc.head_flags, tri, &cd, &a);
        CHECK_MSG(s == ML_OK, "%s: decode %d (reorder %d)", name, (int)s, reorder);
        if (s == ML_OK) {
            if (reorder == ML_REORDER_NONE || cc.method == 0) {
                CHECK_MSG(same_u32(tri, m->tri, 3 * (size_t)m->T), "%s: triangle list differs", name);
            } else if (reorder == ML_REORDER_TRIANGLES) {
                /* the input's vertex numbering, the input's triangles (oriented as
                 * given) in the coded order: the coded list renumbered */
                uint32_t i, ok = cd.perm != NULL && full_perm != NULL;
                for (i = 0; ok && i < m->V; i++) if (cd.perm[i] != full_perm[i]) ok = 0;
                CHECK_MSG(ok, "%s: the vertex part alone gives another permutation", name);
                CHECK_MSG(same_triangle_set(m->tri, tri, m->T), "%s: triangles in coded order differ", name);
                for (i = 0; ok && i < 3 * m->T; i++) if (tri[i] != cd.perm[cc.tri[i]]) ok = 0;
                CHECK_MSG(ok, "%s: the triangles are not the coded list renumbered", name);
                vertex_part = cd.perm_bytes;
                CHECK_MSG(m->T == 0 || cd.perm_bytes < perm, "%s: vertex part %u bytes, whole permutation %zu",
                          name, cd.perm_bytes, perm);
            } else {
                uint32_t *mapped = (uint32_t *)malloc(12 * (size_t)m->T + 4), *seen, i, ok = 1;
                seen = (uint32_t *)calloc(m->V + 1, sizeof(uint32_t));
                for (i = 0; i < m->V; i++) {
                    if (cc.order[i] >= m->V || seen[cc.order[i]]) ok = 0;
                    else seen[cc.order[i]] = 1;
                }
                CHECK_MSG(ok, "%s: the vertex order is not a permutation", name);
                for (i = 0; ok && i < 3 * m->T; i++) mapped[i] = cc.order[m->tri[i]];
                CHECK_MSG(ok && same_triangle_set(mapped, tri, m->T), "%s: reordered triangles differ", name);
                CHECK(same_u32(tri, cc.tri, 3 * (size_t)m->T));
                free(mapped);
                free(seen);
            }
            if (cc.method == 1 && reorder != ML_REORDER_ALL) {
                uint32_t i, ok = cd.perm != NULL && cd.coded_tri != NULL;
                for (i = 0; ok && i < m->V; i++) if (cd.perm[cc.order[i]] != i) ok = 0;
                CHECK_MSG(ok, "%s: decoded permutation differs", name);
                CHECK(ok && same_u32(cd.coded_tri, cc.tri, 3 * (size_t)m->T));
                CHECK(cd.perm_bytes == cc.perm_bytes);
                if (reorder == ML_REORDER_NONE) {
                    perm = cc.perm_bytes;
                    full_perm = (uint32_t *)malloc(4 * (size_t)m->V);
                    if (full_perm) memcpy(full_perm, cd.perm, 4 * (size_t)m->V);
                }
            }
        }
        ml_conn_decoded_free(&cd, &a);
        bytes[reorder] = out.size;
        if (fuzz_rounds) garbage(name, out.data, out.size, m->V, m->T, cc.head_flags, &a, 77 + reorder, fuzz_rounds);
        ml_conn_coded_free(&cc, &a);
        ml_buffer_free(&out);
    }
    fprintf(stderr, "  %-28s V %6u T %6u  method %u  reordered %7.3f bpv  with permutation %7.3f bpv (of which permutation %6.3f, "
            "its vertex part %6.3f)\n", name, m->V, m->T, method, 8.0 * bytes[1] / m->V, 8.0 * bytes[0] / m->V,
            8.0 * perm / m->V, 8.0 * vertex_part / m->V);
    free(tri);
    free(full_perm);
    return method;
}

static int hole_every_4x3(uint32_t x, uint32_t y) { return x % 4 == 2 && y % 3 == 1; }
static int hole_big(uint32_t x, uint32_t y) { return x >= 3 && x < 9 && y >= 2 && y < 6; }
static int hole_cut(uint32_t x, uint32_t y) { (void)y; return x == 7 || (x % 5 == 2 && y % 4 == 2); }

static void test_meshes(void)
{
    tmesh m, s;
    static const uint32_t tunnels2[2][2] = { { 1, 1 }, { 3, 1 } };
    static const uint32_t tunnels3[3][2] = { { 1, 1 }, { 3, 1 }, { 2, 3 } };
    int i;

    gen_octa_sphere(&m, 0); roundtrip("octahedron", &m, 1, 200); tm_free(&m);
    gen_octa_sphere(&m, 3); roundtrip("octahedron sphere L3", &m, 1, 200); tm_free(&m);
    gen_ico_sphere(&m, 0); roundtrip("icosahedron", &m, 1, 0); tm_free(&m);
    gen_ico_sphere(&m, 4); roundtrip("icosahedron sphere L4", &m, 1, 0); tm_free(&m);
    gen_ico_sphere(&m, 3); tm_shuffle(&m, 5, 0); roundtrip("icosphere L3 shuffled", &m, 1, 100); tm_free(&m);

    gen_grid(&m, 20, 15, NULL, 0); roundtrip("grid 20x15", &m, 1, 0); tm_free(&m);
    gen_grid(&m, 21, 16, hole_every_4x3, 0); roundtrip("grid with holes", &m, 1, 100); tm_free(&m);
    gen_grid(&m, 14, 9, hole_big, 0); roundtrip("grid with a big hole", &m, 1, 0); tm_free(&m);
    gen_grid(&m, 18, 12, hole_cut, 0); roundtrip("grid cut in two, holes", &m, 1, 0); tm_free(&m);
    gen_grid(&m, 40, 30, NULL, 99); roundtrip("grid, random diagonals", &m, 1, 0); tm_free(&m);
    gen_grid(&m, 25, 25, hole_every_4x3, 7); tm_shuffle(&m, 11, 0); roundtrip("irregular holed grid shuffled", &m, 1, 0); tm_free(&m);

    gen_torus(&m, 12, 8); roundtrip("torus 12x8", &m, 1, 100); tm_free(&m);
    gen_torus(&m, 3, 3); roundtrip("torus 3x3", &m, 1, 0); tm_free(&m);
    gen_torus(&m, 30, 17); tm_shuffle(&m, 3, 0); roundtrip("torus shuffled", &m, 1, 0); tm_free(&m);
    gen_voxel_slab(&m, 5, 3, tunnels2, 2); roundtrip("double torus (voxel slab)", &m, 1, 100); tm_free(&m);
    gen_voxel_slab(&m, 5, 5, tunnels3, 3); tm_shuffle(&m, 8, 0); roundtrip("genus 3 slab shuffled", &m, 1, 0); tm_free(&m);

    /* several components, unused vertices */
    gen_ico_sphere(&m, 2);
    gen_torus(&s, 9, 6); tm_append(&m, &s, 5.0); tm_free(&s);
    gen_grid(&s, 8, 6, hole_every_4x3, 0); tm_append(&m, &s, -5.0); tm_free(&s);
    gen_voxel_slab(&s, 5, 3, tunnels2, 2); tm_append(&m, &s, 10.0); tm_free(&s);
    roundtrip("4 components", &m, 1, 50);
    tm_shuffle(&m, 21, 17);
    roundtrip("4 components, 17 unused, shuffled", &m, 1, 50);
    tm_free(&m);
    for (i = 0; i < 12; i++) {
        gen_octa_sphere(&s, 0);
        if (i == 0) { tm_init(&m); }
        tm_append(&m, &s, 3.0 * i);
        tm_free(&s);
    }
    roundtrip("12 octahedra", &m, 1, 0);
    tm_free(&m);
    /* a vertex of valence 300 (the permutation coder counts its unused triangles
     * with a rank structure, those of the other vertices by a scan), in the input
     * order and shuffled */
    tm_init(&m);
    tm_vertex(&m, 0, 0, 0);
    for (i = 0; i < 300; i++) tm_vertex(&m, cos(0.0209439510 * i), sin(0.0209439510 * i), 0.01 * i);
    for (i = 0; i < 300; i++) tm_tri(&m, 0, 1 + (uint32_t)i, 1 + (uint32_t)(i + 1) % 300);
    roundtrip("fan of 300", &m, 1, 0);
    tm_shuffle(&m, 13, 0);
    roundtrip("fan of 300, shuffled", &m, 1, 20);
    tm_free(&m);
    tm_init(&m);
    tm_vertex(&m, 0, 0, 0); tm_vertex(&m, 1, 0, 0); tm_vertex(&m, 0, 1, 0);
    tm_tri(&m, 0, 1, 2);
    roundtrip("one triangle", &m, 1, 300);
    tm_shuffle(&m, 2, 4);
    roundtrip("one triangle, 4 unused", &m, 1, 300);
    tm_free(&m);
    tm_init(&m);
    tm_vertex(&m, 0, 0, 0); tm_vertex(&m, 1, 0, 0);
    roundtrip("no triangles", &m, 0, 300);
    tm_free(&m);
}

/* What the valence coder must refuse, and the triangle list then codes exactly. */
static void test_fallback(void)
{
    tmesh m;
    ml_allocator a = ml_allocator_resolve(NULL);
    ml_hmesh h;
    ml_hmesh_verdict vd;
    uint32_t t;
    /* an edge shared by three triangles */
    gen_grid(&m, 5, 4, NULL, 0);
    t = tm_vertex(&m, 1, 1, 1);
    tm_tri(&m, 1, 5, t);   /* 1-5 is the diagonal of the first quad */
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK && vd == ML_HMESH_NONMANIFOLD_EDGE);
    roundtrip("non-manifold edge", &m, 0, 100);
    tm_free(&m);
    /* two fans touching at a vertex (a bowtie) */
    tm_init(&m);
    tm_vertex(&m, 0, 0, 0); tm_vertex(&m, 1, 0, 0); tm_vertex(&m, 0, 1, 0);
    tm_vertex(&m, -1, 0, 0); tm_vertex(&m, 0, -1, 0);
    tm_tri(&m, 0, 1, 2); tm_tri(&m, 0, 3, 4);
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK && vd == ML_HMESH_NONMANIFOLD_VERTEX);
    roundtrip("non-manifold vertex", &m, 0, 100);
    tm_free(&m);
    /* a triangle listed twice; the same triangle both ways round */
    gen_grid(&m, 4, 4, NULL, 0);
    tm_tri(&m, m.tri[3], m.tri[4], m.tri[5]);
    /* (inside the grid its edges get three triangles) */
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK &&
          (vd == ML_HMESH_DUPLICATE || vd == ML_HMESH_NONMANIFOLD_EDGE));
    roundtrip("duplicated triangle", &m, 0, 0);
    tm_free(&m);
    gen_grid(&m, 4, 4, NULL, 0);
    tm_tri(&m, m.tri[0], m.tri[1], m.tri[2]);   /* on the border */
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK && vd == ML_HMESH_DUPLICATE);
    roundtrip("duplicated border triangle", &m, 0, 0);
    tm_free(&m);
    tm_init(&m);
    tm_vertex(&m, 0, 0, 0); tm_vertex(&m, 1, 0, 0); tm_vertex(&m, 0, 1, 0);
    tm_tri(&m, 0, 1, 2); tm_tri(&m, 0, 2, 1);
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK && vd == ML_HMESH_DUPLICATE);
    roundtrip("two-sided triangle", &m, 0, 0);
    tm_free(&m);
    /* a degenerate triangle */
    gen_grid(&m, 4, 3, NULL, 0);
    tm_tri(&m, 1, 1, 5);
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK && vd == ML_HMESH_DEGENERATE);
    roundtrip("degenerate triangle", &m, 0, 100);
    tm_free(&m);
    /* one triangle flipped in a grid; a Moebius strip */
    gen_grid(&m, 6, 5, NULL, 0);
    t = m.tri[9]; m.tri[9] = m.tri[10]; m.tri[10] = t;
    CHECK(ml_hmesh_build(&h, m.tri, m.T, m.V, &vd, &a) == ML_OK && vd == ML_HMESH_ORIENTATION);
    roundtrip("inconsistent orientation", &m, 0, 0);
    tm_free(&m);
    {
        uint32_t i, n = 10;
        tm_init(&m);
        for (i = 0; i < 2 * n; i++) tm_vertex(&m, i, 0, 0);
        for (i = 0; i < n; i++) {
            uint32_t a0 = i, b0 = i + n, a1 = (i + 1) % n, b1 = (i + 1) % n + n;
            if (i == n - 1) { uint32_t x = a1; a1 = b1; b1 = x; }  /* the half twist */
            tm_tri(&m, a0, a1, b0);
            tm_tri(&m, a1, b1, b0);
        }
        roundtrip("Moebius strip", &m, 0, 0);
        tm_free(&m);
    }
}

/* A tiny payload that claims a huge mesh must fail at once. */
static void test_bounded_work(void)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    const uint32_t V = 1u << 20, T = 1u << 21;
    uint32_t *tri = (uint32_t *)malloc(12 * (size_t)T);
    uint64_t seed = 5;
    clock_t c0 = clock();
    int i;
    for (i = 0; i < 200; i++) {
        uint8_t p[64];
        uint32_t k, n = 3 + (uint32_t)(test_rng_next(&seed) % 60);
        ml_conn_decoded cd;
        for (k = 0; k < n; k++) p[k] = (uint8_t)test_rng_next(&seed);
        p[0] = 1;
        p[1] = (uint8_t)(n - 2 - test_rng_next(&seed) % 3);
        p[2] = 0;
        if (i % 2) memset(p + 3, i % 4 == 1 ? 0x00 : 0xFF, n - 3);  /* the most skewed decisions */
        CHECK(allowed_error(ml_conn_decode_full(p, n, V, T, (uint32_t)(i % 3 == 0), tri, &cd, &a)));
        ml_conn_decoded_free(&cd, &a);
    }
    CHECK_MSG((double)(clock() - c0) / CLOCKS_PER_SEC < 20.0, "200 tiny payloads took %.1f s",
              (double)(clock() - c0) / CLOCKS_PER_SEC);
    free(tri);
}

static ml_status decode_all(const mem_out *m, uint32_t V, int32_t *grid, uint32_t frames, uint32_t *tri, uint32_t T,
                            ml_conn_info *info)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status s;
    size_t used;
    uint32_t n = 0;
    const uint32_t *dt;
    uint32_t count;
    ml_decoder_config_default(&dc);
    if (ml_decoder_create(&dc, &d) != ML_OK) return ML_ERR_OUT_OF_MEMORY;
    s = ml_decoder_push(d, m->data, m->size, &used);
    while (s == ML_OK && n < frames && ml_decoder_pull_frame_grid(d, grid + 3 * (size_t)V * n, NULL) == ML_OK) {
        n++;
        if (used < m->size) { size_t more; s = ml_decoder_push(d, m->data + used, m->size - used, &more); used += more; }
    }
    if (s == ML_OK) s = ml_decoder_finish(d);
    if (s == ML_OK && n != frames) s = ML_ERR_TRUNCATED;
    if (s == ML_OK && ml_decoder_get_triangles(d, &dt, &count) == ML_OK && count == T) memcpy(tri, dt, 12 * (size_t)T);
    if (s == ML_OK) s = ml_decoder_get_connectivity(d, info);
    ml_decoder_destroy(d);
    return s;
}

/* ml_encoder_get_connectivity: nothing before the stream starts, then what a
 * decoder of the stream reports. */
static void check_encoder_conn(const anim *an, ml_encoder_config c, const char *what)
{
    ml_encoder *e;
    ml_conn_info ei, di;
    mem_out out = { 0, 0, 0 };
    int32_t *grid = (int32_t *)malloc((size_t)an->T * an->V * 12 + 4);
    uint32_t *tri = (uint32_t *)malloc(12 * (size_t)an->ntri + 4), t;
    c.write = mem_write;
    c.write_user = &out;
    c.frame_count = an->T;
    CHECK(ml_encoder_create(&c, an->V, an->tri, an->ntri, &e) == ML_OK);
    CHECK_MSG(ml_encoder_get_connectivity(e, &ei) == ML_NEED_INPUT, "%s: connectivity before the first frame", what);
    for (t = 0; t < an->T; t++) CHECK(ml_encoder_push_frame(e, an->xyz + (size_t)t * an->V * 3) == ML_OK);
    CHECK(ml_encoder_finish(e) == ML_OK);
    CHECK(ml_encoder_get_connectivity(e, &ei) == ML_OK);
    CHECK(ml_encoder_get_connectivity(NULL, &ei) == ML_ERR_INVALID_ARGUMENT);
    ml_encoder_destroy(e);
    CHECK(decode_all(&out, an->V, grid, an->T, tri, an->ntri, &di) == ML_OK);
    CHECK_MSG(ei.method == di.method && ei.traversal_order == di.traversal_order &&
              ei.triangles_reordered == di.triangles_reordered &&
              ei.has_permutation == di.has_permutation && ei.payload_bytes == di.payload_bytes &&
              ei.permutation_bytes == di.permutation_bytes,
              "%s: the encoder reports method %d, order %d, permutation %d, %u / %u bytes; the decoder %d, %d, %d, "
              "%u / %u", what, (int)ei.method, ei.traversal_order, ei.has_permutation, ei.payload_bytes,
              ei.permutation_bytes, (int)di.method, di.traversal_order, di.has_permutation, di.payload_bytes,
              di.permutation_bytes);
    free(out.data);
    free(grid);
    free(tri);
}

/* Through the public API: frames and triangles come back in the input order, or in
 * the coded order with reorder; ml_decoder_get_connectivity says which. */
static void test_codec(void)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    tmesh m, s;
    anim an;
    uint32_t frames = 20, t, v, *tri;
    int32_t *ref, *got;
    ml_encoder_config c;
    ml_conn_info info;
    mem_out out = { 0, 0, 0 };
    ml_conn_coded cc;
    ml_buffer scratch;
    gen_grid(&m, 15, 11, hole_every_4x3, 3);
    gen_torus(&s, 10, 7); tm_append(&m, &s, 3.0); tm_free(&s);
    tm_shuffle(&m, 41, 3);
    an.V = m.V; an.T = frames; an.ntri = m.T; an.tri = m.tri;
    an.xyz = (float *)malloc((size_t)frames * m.V * 12);
    for (t = 0; t < frames; t++)
        for (v = 0; v < m.V; v++) {
            float *p = an.xyz + ((size_t)t * m.V + v) * 3;
            p[0] = m.xyz[3 * v] + 0.01f * (float)t;
            p[1] = m.xyz[3 * v + 1] * (1.0f + 0.02f * (float)t);
            p[2] = m.xyz[3 * v + 2] + 0.05f * (float)(v % 7) * (float)t / (float)frames;
        }
    ref = (int32_t *)malloc((size_t)frames * m.V * 12);
    got = (int32_t *)malloc((size_t)frames * m.V * 12);
    tri = (uint32_t *)malloc(12 * (size_t)m.T);
    ml_encoder_config_default(&c);
    c.lossless = 1;
    c.triangle_list = 1;
    check_encoder_conn(&an, c, "triangle list");
    c.triangle_list = 0;
    check_encoder_conn(&an, c, "valence, input order");
    c.reorder = 1;
    check_encoder_conn(&an, c, "valence, reordered");
    c.reorder = ML_REORDER_TRIANGLES;
    check_encoder_conn(&an, c, "valence, vertices as given, triangles reordered");
    c.reorder = 0;
    /* the reference: the triangle list, vertices as given */
    c.triangle_list = 1;
    CHECK(encode_anim(&an, c, &out) == ML_OK);
    CHECK(decode_all(&out, m.V, ref, frames, tri, m.T, &info) == ML_OK);
    CHECK(info.method == ML_CONN_METHOD_TRIANGLE_LIST && !info.has_permutation && !info.traversal_order);
    CHECK(memcmp(tri, m.tri, 12 * (size_t)m.T) == 0);
    free(out.data); out.data = NULL; out.size = out.cap = 0;
    /* default: valence coding, the input order restored */
    c.triangle_list = 0;
    CHECK(encode_anim(&an, c, &out) == ML_OK);
    CHECK(decode_all(&out, m.V, got, frames, tri, m.T, &info) == ML_OK);
    CHECK(info.method == ML_CONN_METHOD_VALENCE && info.has_permutation && !info.traversal_order &&
          !info.triangles_reordered);
    CHECK(info.permutation_bytes > 0 && info.permutation_bytes < info.payload_bytes);
    CHECK(memcmp(tri, m.tri, 12 * (size_t)m.T) == 0);
    CHECK_MSG(memcmp(got, ref, (size_t)frames * m.V * 12) == 0, "frames differ with the permutation");
    free(out.data); out.data = NULL; out.size = out.cap = 0;
    {
        /* ML_REORDER_TRIANGLES: the same frames (the vertices as given), the input's
         * triangles in another order, a permutation part of the vertices only */
        const uint32_t whole = info.permutation_bytes;
        c.reorder = ML_REORDER_TRIANGLES;
        CHECK(encode_anim(&an, c, &out) == ML_OK);
        CHECK(out.size > 20 && out.data[8 + 8] == ML_FORMAT_VERSION_TRIANGLE_ORDER && out.data[8 + 10] == 2);
        CHECK(decode_all(&out, m.V, got, frames, tri, m.T, &info) == ML_OK);
        CHECK(info.method == ML_CONN_METHOD_VALENCE && info.has_permutation && !info.traversal_order &&
              info.triangles_reordered);
        CHECK_MSG(info.permutation_bytes > 0 && info.permutation_bytes < whole,
                  "vertex part %u bytes, the whole permutation %u", info.permutation_bytes, whole);
        CHECK_MSG(memcmp(got, ref, (size_t)frames * m.V * 12) == 0, "frames differ with the vertex part alone");
        CHECK_MSG(same_triangle_set(tri, m.tri, m.T), "the triangles of a vertex-order stream differ");
        CHECK(memcmp(tri, m.tri, 12 * (size_t)m.T) != 0);   /* (this shuffled mesh's coded order is another) */
        free(out.data); out.data = NULL; out.size = out.cap = 0;
    }
    /* reorder: traversal order, as ml_conn_encode_mesh numbers it */
    c.reorder = 1;
    CHECK(encode_anim(&an, c, &out) == ML_OK);
    CHECK(decode_all(&out, m.V, got, frames, tri, m.T, &info) == ML_OK);
    CHECK(info.method == ML_CONN_METHOD_VALENCE && !info.has_permutation && info.traversal_order);
    CHECK(info.permutation_bytes == 0);
    ml_buffer_init(&scratch, &a);
    CHECK(ml_conn_encode_mesh(m.tri, m.T, m.V, 0, 1, &scratch, &cc, &a) == ML_OK);
    CHECK(cc.order && memcmp(tri, cc.tri, 12 * (size_t)m.T) == 0);
    {
        /* the public function gives the same order */
        int same = 1;
        uint32_t *order = (uint32_t *)malloc(4 * (size_t)m.V);
        CHECK(ml_encoder_vertex_order(m.V, m.tri, m.T, 0, NULL, order) == ML_OK);
        CHECK(cc.order && memcmp(order, cc.order, 4 * (size_t)m.V) == 0);
        for (t = 0; t < frames; t++)
            for (v = 0; v < m.V; v++)
                if (memcmp(got + ((size_t)t * m.V + order[v]) * 3, ref + ((size_t)t * m.V + v) * 3, 12)) same = 0;
        CHECK_MSG(same, "reordered frames are not the coded permutation of the input");
        CHECK(ml_encoder_vertex_order(m.V, m.tri, m.T, 1, NULL, order) == ML_OK);
        for (v = 0; v < m.V; v++) if (order[v] != v) same = 0;
        CHECK_MSG(same, "the order of a triangle-list stream is the identity");
        v = m.tri[0];
        m.tri[0] = m.V;
        CHECK(ml_encoder_vertex_order(m.V, m.tri, m.T, 0, NULL, order) == ML_ERR_INVALID_ARGUMENT);
        m.tri[0] = v;
        free(order);
    }
    ml_conn_coded_free(&cc, &a);
    ml_buffer_free(&scratch);
    free(out.data); out.data = NULL; out.size = out.cap = 0;
    /* reorder has no effect on the fallback */
    tm_tri(&m, m.tri[0], m.tri[1], m.tri[2]);
    an.ntri = m.T; an.tri = m.tri;
    free(tri);
    tri = (uint32_t *)malloc(12 * (size_t)m.T);
    CHECK(encode_anim(&an, c, &out) == ML_OK);
    CHECK(decode_all(&out, m.V, got, frames, tri, m.T, &info) == ML_OK);
    CHECK(info.method == ML_CONN_METHOD_TRIANGLE_LIST && !info.has_permutation && !info.traversal_order);
    CHECK(memcmp(tri, m.tri, 12 * (size_t)m.T) == 0 && memcmp(got, ref, (size_t)frames * m.V * 12) == 0);
    free(out.data);
    /* config: reorder is ML_REORDER_NONE, _ALL or _TRIANGLES, triangle_list 0 or 1 */
    {
        ml_encoder *e = NULL;
        c.write = mem_write; c.write_user = &out;
        c.reorder = 3;
        CHECK(ml_encoder_create(&c, m.V, m.tri, m.T, &e) == ML_ERR_INVALID_ARGUMENT && !e);
        c.reorder = -1;
        CHECK(ml_encoder_create(&c, m.V, m.tri, m.T, &e) == ML_ERR_INVALID_ARGUMENT && !e);
        c.reorder = 0; c.triangle_list = -1;
        CHECK(ml_encoder_create(&c, m.V, m.tri, m.T, &e) == ML_ERR_INVALID_ARGUMENT && !e);
    }
    free(an.xyz); free(ref); free(got); free(tri);
    tm_free(&m);
}

static void test_head_flags(void)
{
    ml_stream_info in, out;
    uint8_t p[ML_HEAD_SIZE];
    uint32_t flags;
    memset(&in, 0, sizeof(in));
    in.format_version = 2; in.vertex_count = 3; in.fps_num = in.fps_den = 1; in.grid_bits = 16; in.grid_step = 1.0f;
    ml_header_pack_flags(&in, ML_HEAD_FLAG_TRAVERSAL, p);
    CHECK(ml_header_parse_flags(p, ML_HEAD_SIZE, &out, &flags) == ML_OK && flags == ML_HEAD_FLAG_TRAVERSAL);
    ml_header_pack_flags(&in, 2, p);
    CHECK(ml_header_parse_flags(p, ML_HEAD_SIZE, &out, &flags) == ML_ERR_CORRUPT);
    in.format_version = 1;
    ml_header_pack_flags(&in, ML_HEAD_FLAG_TRAVERSAL, p);
    CHECK(ml_header_parse_flags(p, ML_HEAD_SIZE, &out, &flags) == ML_ERR_CORRUPT);
    ml_header_pack_flags(&in, 0, p);
    CHECK(ml_header_parse_flags(p, ML_HEAD_SIZE, &out, &flags) == ML_OK && flags == 0);
}

/* The conformance vectors of method 1 say what they are. */
static void test_vectors_conn(void)
{
    static const char *names[3] = { "spec/vectors/v14_v2_valence_perm.mlf", "spec/vectors/v15_v2_valence_reorder.mlf",
                                    "spec/vectors/v16_v2_valence_torus.mlf" };
    int i;
    for (i = 0; i < 3; i++) {
        FILE *f = fopen(names[i], "rb");
        unsigned char *buf;
        long n;
        ml_decoder_config dc;
        ml_decoder *d;
        size_t used;
        ml_conn_info info;
        CHECK_MSG(f != NULL, "%s missing", names[i]);
        if (!f) continue;
        fseek(f, 0, SEEK_END); n = ftell(f); fseek(f, 0, SEEK_SET);
        buf = (unsigned char *)malloc((size_t)n);
        CHECK(fread(buf, 1, (size_t)n, f) == (size_t)n);
        fclose(f);
        ml_decoder_config_default(&dc);
        CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        /* frames are not pulled: the decoder stops after the first GOP, CONN is in */
        ml_decoder_push(d, buf, (size_t)n, &used);
        CHECK(ml_decoder_get_connectivity(d, &info) == ML_OK);
        CHECK(info.method == ML_CONN_METHOD_VALENCE);
        CHECK(info.has_permutation == (i != 1) && info.traversal_order == (i == 1));
        ml_decoder_destroy(d);
        free(buf);
    }
}

/* Renumbers m's vertices in the order its triangle list first uses them (as
 * vertex fetch optimisers do), the unused ones last. */
static void tm_first_use(tmesh *m)
{
    uint32_t *label = (uint32_t *)malloc(((size_t)m->V + 1) * sizeof(uint32_t)), next = 0, i;
    for (i = 0; i < m->V; i++) label[i] = UINT32_MAX;
    for (i = 0; i < 3 * m->T; i++)
        if (label[m->tri[i]] == UINT32_MAX) label[m->tri[i]] = next++;
    for (i = 0; i < m->V; i++)
        if (label[i] == UINT32_MAX) label[i] = next++;
    for (i = 0; i < 3 * m->T; i++) m->tri[i] = label[m->tri[i]];
    free(label);
}

/* Swaps triangles only within blocks of 24 (a list with local order, as real
 * meshes have), rotating some. */
static void tm_local_shuffle(tmesh *m)
{
    uint32_t *t = (uint32_t *)malloc(12 * (size_t)m->T + 4), k, j;
    for (k = 0; k < m->T; k++) {
        const uint32_t to = k / 24 * 24 + 24 <= m->T ? k / 24 * 24 + k * 7 % 24 : k;
        for (j = 0; j < 3; j++) t[3 * to + j] = m->tri[3 * k + (j + k) % 3];
    }
    memcpy(m->tri, t, 12 * (size_t)m->T);
    free(t);
}

/* Starts every triangle at its smallest vertex index (orientation kept), as many
 * exporters write them. */
static void tm_min_first(tmesh *m)
{
    uint32_t k;
    for (k = 0; k < m->T; k++) {
        uint32_t *p = m->tri + 3 * k;
        while (p[0] > p[1] || p[0] > p[2]) { const uint32_t a = p[0]; p[0] = p[1]; p[1] = p[2]; p[2] = a; }
    }
}

/* The permutation part of format versions 4 and 7, each vertex model: every one
 * restores the input exactly when decoded as its version; version 7's lists make
 * the part smaller where the input order has the locality they look for. */
static uint32_t perm_bytes_of(const char *name, const tmesh *m, uint32_t version, int model)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    uint32_t *tri = (uint32_t *)malloc(12 * (size_t)m->T + 4), i, bytes = 0;
    ml_buffer out;
    ml_conn_coded cc;
    ml_conn_decoded cd;
    ml_status s;
    ml_buffer_init(&out, &a);
    s = ml_conn_encode_mesh_version(m->tri, m->T, m->V, 0, 0, version, model, &out, &cc, &a);
    CHECK_MSG(s == ML_OK && cc.method == 1, "%s: version %u model %d: encode %d", name, version, model, (int)s);
    if (s == ML_OK) {
        s = ml_conn_decode_version(out.data, (uint32_t)out.size, m->V, m->T, 0, version, tri, &cd, &a);
        CHECK_MSG(s == ML_OK && same_u32(tri, m->tri, 3 * (size_t)m->T), "%s: version %u model %d: decode %d",
                  name, version, model, (int)s);
        if (s == ML_OK && cd.perm) {
            uint32_t ok = 1;
            for (i = 0; i < m->V; i++) if (cd.perm[cc.order[i]] != i) ok = 0;
            CHECK_MSG(ok, "%s: version %u model %d: permutation differs", name, version, model);
        }
        ml_conn_decoded_free(&cd, &a);
        bytes = cc.perm_bytes;
        ml_conn_coded_free(&cc, &a);
    }
    ml_buffer_free(&out);
    free(tri);
    return bytes;
}

static void test_perm_versions(void)
{
    static const char *names[] = { "holed grid, local, first use, min first", "icosphere L3 shuffled",
                                   "fan of 300 shuffled", "torus, local order" };
    int k;
    for (k = 0; k < 4; k++) {
        tmesh m;
        uint32_t b4[3], b7[3], i;
        int model;
        if (k == 0) { gen_grid(&m, 30, 24, hole_every_4x3, 0); tm_local_shuffle(&m); tm_first_use(&m); tm_min_first(&m); }
        else if (k == 1) { gen_ico_sphere(&m, 3); tm_shuffle(&m, 5, 3); }
        else if (k == 2) {
            tm_init(&m);
            tm_vertex(&m, 0, 0, 0);
            for (i = 0; i < 300; i++) tm_vertex(&m, cos(0.0209439510 * i), sin(0.0209439510 * i), 0.01 * i);
            for (i = 0; i < 300; i++) tm_tri(&m, 0, 1 + i, 1 + (i + 1) % 300);
            tm_shuffle(&m, 13, 0);
        } else { gen_torus(&m, 30, 17); tm_local_shuffle(&m); }
        for (model = -1; model <= 1; model++) {
            b4[model + 1] = perm_bytes_of(names[k], &m, 4, model);
            b7[model + 1] = perm_bytes_of(names[k], &m, 7, model);
        }
        fprintf(stderr, "  %-40s permutation bytes, version 4 / 7: smaller %u / %u, walk %u / %u, ranks %u / %u\n",
                names[k], b4[0], b7[0], b4[1], b7[1], b4[2], b7[2]);
        /* the smaller model is the smaller of the two */
        CHECK(b4[0] == (b4[1] < b4[2] ? b4[1] : b4[2]) && b7[0] == (b7[1] < b7[2] ? b7[1] : b7[2]));
        /* first-use numbering, triangles from their smallest index: what version 7
         * serves (3% smaller here, 1142 against 1177 bytes, since the encoder
         * prices every way to a triangle: that took 12% off version 4's and 10% off
         * version 7's, 1344 and 1270 bytes with the old first-entry rule; on random
         * orders version 7's flags cost a few bytes more) */
        if (k == 0) CHECK_MSG(b7[0] < b4[0] * 0.98, "first-use order: version 7 %u bytes, version 4 %u", b7[0], b4[0]);
        tm_free(&m);
    }
}

int main(void)
{
    (void)anim_make; (void)anim_free; (void)decode_buf;
    fprintf(stderr, "connectivity round trips:\n");
    test_meshes();
    test_fallback();
    test_bounded_work();
    test_codec();
    test_head_flags();
    test_vectors_conn();
    test_perm_versions();
    TEST_MAIN_END("test_connectivity");
}
