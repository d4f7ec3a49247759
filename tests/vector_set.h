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
#include <string.h>
#include "meshlift.h"
#include "encoder_internal.h"

typedef struct vector_def {
    const char *name;
    uint32_t gx, gy, frames;
    ml_filter filter;
    uint32_t levels, segment_gops;
    int lossless;
    float quality;
    const char *what;
    int conn;   /* 0: the plain grid, coded as a triangle list (CONN method 0);
                 * 1: a grid with holes, two components and an unused vertex, its
                 * triangles shuffled and rotated, valence-coded (method 1) with the
                 * permutation back to that order; 2: the same mesh, reordered;
                 * 3: the grid closed into a torus (a handle: MERGE) with holes,
                 * shuffled, with the permutation; 4: the mesh of 1 with its
                 * triangles shuffled only within blocks of 48 (version 4's
                 * candidate and near lists find most of them); 5: the mesh of 4
                 * with its vertices numbered in the order its triangle list first
                 * uses them (as vertex fetch optimisers number them; the unused
                 * vertex last); 6: the mesh of 5 with the permutation's vertices
                 * in the rank model (ML_ENCODER_PERM_RANKS); 7: the mesh of 5 with
                 * the vertices in the input order and the triangles in the coded
                 * order (ML_REORDER_TRIANGLES: HEAD flag bit 1, version 8) */
    int basis;  /* 1: the basis mode (format version 3; 6 from v26 on); 2: the mixed mode (version 5; 6 from v27 on)
                 * with segments alternating lifting, basis, ... (the encoder's
                 * ML_ENCODER_MIXED_ALTERNATE, so that both kinds are in the vector
                 * whatever their costs) */
} vector_def;

static const vector_def vector_set[] = {
    { "v01_lossless_4-2_L4_K2", 6, 5, 40, ML_FILTER_4_2, 4, 2, 1, 0, "default filter, lossless, 2.5 GOPs per segment pattern", 0, 0 },
    { "v02_lossy_4-2_L4_K0", 8, 6, 37, ML_FILTER_4_2, 4, 0, 0, 50, "one segment, partial last GOP, lossy", 0, 0 },
    { "v03_lossy_2-0_L3_K1", 5, 5, 20, ML_FILTER_2_0, 3, 1, 0, 40, "no update step, a segment per GOP", 0, 0 },
    { "v04_lossy_2-2_L2_K3", 7, 4, 29, ML_FILTER_2_2, 2, 3, 0, 60, "5/3 filter", 0, 0 },
    { "v05_lossy_6-2_L5_K0", 6, 6, 70, ML_FILTER_6_2, 5, 0, 0, 45, "longest filter, 5 levels", 0, 0 },
    { "v06_lossless_6-2_L8_K0", 4, 3, 9, ML_FILTER_6_2, 8, 0, 1, 0, "8 levels on a stream shorter than one GOP", 0, 0 },
    { "v07_lossless_4-2_L0_K4", 4, 4, 6, ML_FILTER_4_2, 0, 4, 1, 0, "no transform (GOP of one frame)", 0, 0 },
    { "v08_single_frame", 5, 4, 1, ML_FILTER_4_2, 4, 8, 0, 50, "a single frame", 0, 0 },
    { "v09_no_frames", 3, 3, 0, ML_FILTER_4_2, 4, 8, 0, 50, "no frames at all", 0, 0 },
    { "v10_lossy_4-2_L4_K1_lowq", 9, 7, 33, ML_FILTER_4_2, 4, 1, 0, 5, "coarse steps: many zero arrays", 0, 0 },
    /* format version 2: spatial prediction */
    { "v11_v2_lossless_4-2_L4_K2", 7, 6, 40, ML_FILTER_4_2, 4, 2, 1, 0, "version 2, lossless: prediction residuals exact", 0, 0 },
    { "v12_v2_lossy_6-2_L5_K0", 8, 7, 45, ML_FILTER_6_2, 5, 0, 0, 40, "version 2, lossy, one segment", 0, 0 },
    { "v13_v2_lossy_2-0_L2_K3", 6, 9, 23, ML_FILTER_2_0, 2, 3, 0, 65, "version 2, no update step, partial last GOP", 0, 0 },
    /* CONN method 1: valence coding */
    { "v14_v2_valence_perm", 13, 8, 24, ML_FILTER_4_2, 3, 2, 1, 0, "valence-coded CONN with the permutation: holes, two components, an unused vertex", 1, 0 },
    { "v15_v2_valence_reorder", 11, 9, 20, ML_FILTER_2_2, 2, 0, 1, 0, "valence-coded CONN in traversal order (reorder, HEAD flag bit 0)", 2, 0 },
    { "v16_v2_valence_torus", 10, 9, 18, ML_FILTER_6_2, 2, 1, 1, 0, "valence-coded CONN of a torus with holes (merge, dummy vertices), with the permutation", 3, 0 },
    /* format version 3: the basis mode */
    { "v17_v3_basis_two_segments", 5, 4, 300, ML_FILTER_4_2, 4, 8, 0, 60, "basis mode (BSEG): two segments of 150 frames, triangle list", 0, 1 },
    { "v18_v3_basis_valence_perm", 13, 8, 40, ML_FILTER_4_2, 4, 8, 0, 75, "basis mode (BSEG), one segment, valence-coded CONN with the permutation (prediction over holes and two components)", 1, 1 },
    /* format version 3: the lifting mode's low band predicted from the previous GOP */
    { "v19_v3_lf_temporal_lossless", 8, 7, 80, ML_FILTER_4_2, 3, 0, 1, 0, "version 3 lifting: LF axes predicted from the previous GOP (GOPD flags bits 1..3), lossless, one segment of ten GOPs", 0, 0 },
    { "v20_v3_lf_temporal_lossy", 9, 8, 100, ML_FILTER_6_2, 4, 3, 0, 55, "version 3 lifting, lossy: LF temporal modes in three-GOP segments, partial last GOP, valence-coded CONN with the permutation", 1, 0 },
    /* format version 4: the permutation part's candidate and near lists */
    { "v21_v4_perm_local_order", 22, 15, 12, ML_FILTER_4_2, 2, 0, 1, 0, "version 4 permutation: triangles shuffled within blocks of 48 (every path of 4.4, a full cache)", 4, 0 },
    { "v22_v4_perm_torus", 10, 9, 18, ML_FILTER_6_2, 2, 1, 1, 0, "version 4 permutation of the shuffled torus with holes (merge, dummy vertices)", 3, 0 },
    { "v23_v4_perm_lossy", 13, 8, 24, ML_FILTER_4_2, 3, 2, 0, 70, "version 4 permutation of the shuffled grid with holes, two components and an unused vertex, lossy", 1, 0 },
    /* format version 5: the mixed mode */
    { "v24_v5_mixed_alternating", 6, 5, 36, ML_FILTER_4_2, 2, 2, 0, 60, "mixed mode: lifting, basis, lifting, basis segments of 8 frames, then a short lifting segment (4 frames, closed early); GOPD first_frame and segment-start flag, shared GOP index, LF temporal prediction in the second GOP of a lifting segment", 0, 2 },
    { "v25_v5_mixed_valence_basis_last", 13, 8, 30, ML_FILTER_6_2, 3, 1, 0, 55, "mixed mode over the valence-coded grid with holes and the permutation: lifting, basis, lifting segments of 8 frames, then a short basis segment (6 frames)", 1, 2 },
    /* format version 6: the BSEG's 16-bit reconstruction (form 1) */
    { "v26_v6_basis_form16", 5, 4, 300, ML_FILTER_4_2, 4, 8, 0, 65, "version 6 basis mode: two segments of 150 frames in form 1 (the 16-bit reconstruction, sums modulo 2^32)", 0, 1 },
    { "v27_v6_mixed_form16", 13, 8, 30, ML_FILTER_6_2, 3, 1, 0, 60, "version 6 mixed mode over the valence-coded grid with holes and the permutation: lifting, basis (form 1), lifting segments, then a short basis segment", 1, 2 },
    /* format version 7: the permutation part's vertex lists */
    { "v28_v7_perm_local_order", 22, 15, 12, ML_FILTER_4_2, 2, 0, 1, 0, "version 7 permutation: triangles shuffled within blocks of 48 (the walk's recent list or the ranks' near list, next_new's successor, the rotation's rank context)", 4, 0 },
    { "v29_v7_perm_torus_lossy", 12, 10, 20, ML_FILTER_6_2, 3, 1, 0, 60, "version 7 permutation of the shuffled torus with holes, lossy, a segment per GOP", 3, 0 },
    { "v30_v7_mixed_perm", 13, 8, 30, ML_FILTER_4_2, 3, 1, 0, 55, "version 7 mixed mode (lifting, basis, ... segments) over the shuffled grid with holes and the version 7 permutation", 1, 2 },
    { "v31_v7_perm_first_use", 17, 12, 10, ML_FILTER_4_2, 2, 0, 1, 0, "version 7 permutation of vertices numbered by first use (the encoder takes the ranks and their near list; next_new's successor, the rotation's rank context)", 5, 0 },
    { "v32_v7_perm_ranks_near", 17, 12, 10, ML_FILTER_2_2, 2, 1, 0, 50, "version 7 permutation in the rank model with the near list, vertices numbered by first use, lossy", 6, 0 },
    { "v33_v8_vertex_order_only", 17, 12, 10, ML_FILTER_4_2, 2, 0, 0, 50, "version 8: the vertices in the input order, the triangles in the coded order (HEAD flag bit 1, the permutation part's vertex part only), vertices numbered by first use, lossy", 7, 0 },
    { "v34_v8_basis_vertex_order_only", 13, 8, 40, ML_FILTER_4_2, 4, 8, 0, 75, "version 8 basis mode with the vertices in the input order and the triangles in the coded order (HEAD flag bit 1)", 7, 1 },
    { "v35_v9_named_conn", 17, 12, 30, ML_FILTER_2_2, 3, 2, 0, 60, "version 9: CONN method 2 names the CONN payload of v31 (same mesh, other length and settings); decoded with v31's payload (NAME.mesh names it)", 5, 0 },
    { "v36_v9_basis_named_conn", 13, 8, 24, ML_FILTER_4_2, 4, 8, 0, 70, "version 9 basis mode whose CONN method 2 names v34's payload (the vertices in the input order, the triangles in the coded order)", 7, 1 },
};
#define VECTOR_COUNT (sizeof(vector_set) / sizeof(vector_set[0]))

/* Vectors whose CONN (method 2, version 9) names another vector's CONN payload:
 * they are encoded with a mesh made from that vector's stream and decoded with it;
 * spec/vectors/NAME.mesh holds the other vector's name. */
static const char *vector_mesh_of(const char *name)
{
    static const char *const pairs[][2] = {
        { "v35_v9_named_conn", "v31_v7_perm_first_use" },
        { "v36_v9_basis_named_conn", "v34_v8_basis_vertex_order_only" },
    };
    size_t i;
    for (i = 0; i < sizeof(pairs) / sizeof(pairs[0]); i++)
        if (strcmp(pairs[i][0], name) == 0) return pairs[i][1];
    return NULL;
}

/* The triangles of vector v: the grid's two triangles per quad; for conn >= 1 with
 * the column of quads in the middle cut out (two components), a hole every few quads,
 * the first triangle left out (vertex 0 unused), and the list shuffled and each
 * triangle's corners rotated, so the permutation has something to restore; for
 * conn >= 5 the vertices renumbered, *relabel (if given) getting the map from grid
 * index to number (NULL for the others; free it). */
static uint32_t *vector_triangles(const vector_def *v, uint32_t *ntri, uint32_t **relabel)
{
    uint32_t x, y, n = 0, k, *t = (uint32_t *)malloc((6 * (size_t)v->gx * v->gy + 1) * sizeof(uint32_t));
    const uint32_t cut = v->gx / 2 - 1;
    if (relabel) *relabel = NULL;
    if (v->conn == 3) {
        /* quads wrap around in both directions */
        for (y = 0; y < v->gy; y++)
            for (x = 0; x < v->gx; x++) {
                uint32_t a = y * v->gx + x, b = y * v->gx + (x + 1) % v->gx;
                uint32_t c = ((y + 1) % v->gy) * v->gx + x, d = ((y + 1) % v->gy) * v->gx + (x + 1) % v->gx;
                if (x % 4 == 2 && y % 3 == 1) continue;
                t[n++] = a; t[n++] = b; t[n++] = c;
                t[n++] = b; t[n++] = d; t[n++] = c;
            }
    }
    for (y = 0; v->conn != 3 && y + 1 < v->gy; y++)
        for (x = 0; x + 1 < v->gx; x++) {
            uint32_t i = y * v->gx + x;
            if (v->conn && (x == cut || (x % 4 == 2 && y % 3 == 1 && x + 1 != cut && x != cut + 1))) continue;
            if (!(v->conn && x == 0 && y == 0)) { t[n++] = i; t[n++] = i + 1; t[n++] = i + v->gx; }
            t[n++] = i + 1; t[n++] = i + v->gx + 1; t[n++] = i + v->gx;
        }
    *ntri = n / 3;
    if (v->conn) {
        uint32_t *s = (uint32_t *)malloc(((size_t)n + 1) * sizeof(uint32_t)), m = *ntri;
        for (k = 0; k < m; k++) {
            uint32_t to = m % 5 ? (k * 5 + 3) % m : m - 1 - k, r = k % 3, c;
            if (v->conn >= 4) to = k / 48 * 48 + (k / 48 * 48 + 48 <= m ? k * 29 % 48 : k % 48);
            for (c = 0; c < 3; c++) s[3 * to + c] = t[3 * k + (c + r) % 3];
        }
        free(t);
        t = s;
    }
    if (v->conn >= 5) {
        /* number the vertices as the list first uses them, the unused ones last */
        const uint32_t V = v->gx * v->gy;
        uint32_t *label = (uint32_t *)malloc(((size_t)V + 1) * sizeof(uint32_t)), next = 0, i;
        for (i = 0; i < V; i++) label[i] = UINT32_MAX;
        for (k = 0; k < n; k++)
            if (label[t[k]] == UINT32_MAX) label[t[k]] = next++;
        for (i = 0; i < V; i++)
            if (label[i] == UINT32_MAX) label[i] = next++;
        for (k = 0; k < n; k++) t[k] = label[t[k]];
        if (relabel) *relabel = label;
        else free(label);
    }
    return t;
}

/* Integer-valued motion: a parabolic wave with a drift; every value is k/256. */
static float *vector_frames(const vector_def *v, uint32_t **tri, uint32_t *ntri)
{
    uint32_t V = v->gx * v->gy, x, y, t, *label = NULL;
    float *f = (float *)malloc(((size_t)v->frames * V * 3 + 1) * sizeof(float));
    *tri = vector_triangles(v, ntri, &label);
    for (t = 0; t < v->frames; t++)
        for (y = 0; y < v->gy; y++)
            for (x = 0; x < v->gx; x++) {
                int32_t ph = (int32_t)((x * 7 + y * 3 + t * 5) % 64) - 32;
                int32_t wave = 1024 - ph * ph;          /* parabola in [0, 1024] */
                float *p = f + ((size_t)t * V + (label ? label[y * v->gx + x] : y * v->gx + x)) * 3;
                p[0] = (float)((int32_t)(x * 256) + (int32_t)(t * 3)) / 256.0f;
                p[1] = (float)((int32_t)(y * 256) - (int32_t)((t * t) % 97)) / 256.0f;
                p[2] = (float)(wave / 4 + (int32_t)((x * y * t) % 13)) / 256.0f;
            }
    free(label);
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
    c.triangle_list = v->conn == 0;
    c.reorder = v->conn == 2 ? ML_REORDER_ALL : v->conn == 7 ? ML_REORDER_TRIANGLES : ML_REORDER_NONE;
    if (v->basis) c.mode = v->basis == 2 ? ML_MODE_MIXED : ML_MODE_BASIS;
    return c;
}

/* Encodes a vector's animation with its configuration (the mixed vectors with
 * their segments alternating). Returns the status. */
static ml_status vector_encode(const vector_def *v, const float *xyz, const uint32_t *tri, uint32_t ntri,
                               const ml_mesh *mesh, ml_write_fn write, void *user)
{
    ml_encoder_config c = vector_config(v);
    c.mesh = mesh;
    ml_encoder *e;
    ml_status s;
    uint32_t t, V = v->gx * v->gy;
    c.write = write;
    c.write_user = user;
    if ((s = ml_encoder_create(&c, V, tri, ntri, &e)) != ML_OK) return s;
    if (v->basis == 2) s = ml_encoder_internal_disable(e, ML_ENCODER_MIXED_ALTERNATE);
    if (v->conn == 6) s = ml_encoder_internal_disable(e, ML_ENCODER_PERM_RANKS);
    for (t = 0; t < v->frames && s == ML_OK; t++) s = ml_encoder_push_frame(e, xyz + (size_t)t * V * 3);
    if (s == ML_OK) s = ml_encoder_finish(e);
    ml_encoder_destroy(e);
    return s;
}

#endif
