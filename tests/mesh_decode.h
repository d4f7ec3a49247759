/* Decoding a whole stream into memory for the tests of clips of one mesh
 * (test_mesh_share, test_mesh_external): the frames on the grid, the triangles,
 * the connectivity's description and name, the decoder's peak and whether it took
 * the mesh. */
#ifndef MESHLIFT_MESH_DECODE_H
#define MESHLIFT_MESH_DECODE_H

#include "testutil.h"
#include "codec_util.h"

typedef struct decoded {
    ml_status status;
    uint32_t frames;
    int32_t *grid;          /* frames x 3V */
    uint32_t *tri;          /* 3T, a copy */
    ml_conn_info conn;
    uint64_t peak;
    int uses_mesh;
    uint32_t lost;
    ml_stream_info info;
    ml_status name_status;  /* ml_decoder_get_conn_name's, and its name */
    ml_conn_name name;
} decoded;

static void decoded_free(decoded *r) { free(r->grid); free(r->tri); memset(r, 0, sizeof(*r)); }

/* Decodes m with the mesh (may be NULL) in pieces of `piece` bytes (0: at once; a
 * negative-free LCG picks 1..piece when random is set), at most max frames kept. */
static void decode_with(const mem_out *m, const ml_mesh *mesh, size_t piece, int random, int resilient,
                        uint32_t V, uint32_t T, uint32_t max, decoded *r)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0;
    uint64_t seed = 12345;
    int32_t *g = (int32_t *)malloc((size_t)V * 12);
    uint32_t idx;
    ml_status s = ML_OK, ps;
    memset(r, 0, sizeof(*r));
    r->grid = (int32_t *)calloc((size_t)max * V * 3 + 1, sizeof(int32_t));
    ml_decoder_config_default(&dc);
    dc.mesh = mesh;
    dc.resilient = resilient;
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    CHECK(ml_decoder_uses_mesh(d) == 0);
    for (;;) {
        size_t want = m->size - pos, used = 0;
        if (piece && want > piece) want = piece;
        if (random && want > 1) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            want = 1 + (size_t)((seed >> 33) % want);
        }
        if (want) { s = ml_decoder_push(d, m->data + pos, want, &used); pos += used; }
        while ((ps = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) {
            if (r->frames < max) memcpy(r->grid + (size_t)r->frames * V * 3, g, (size_t)V * 12);
            r->frames++;
        }
        if (s != ML_OK || pos == m->size) break;
    }
    if (s == ML_OK) s = ml_decoder_finish(d);
    while ((ps = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) {
        if (r->frames < max) memcpy(r->grid + (size_t)r->frames * V * 3, g, (size_t)V * 12);
        r->frames++;
    }
    r->status = s != ML_OK ? s : ps;
    {
        const uint32_t *tri;
        uint32_t n;
        if (ml_decoder_get_triangles(d, &tri, &n) == ML_OK) {
            r->tri = (uint32_t *)malloc(3 * (size_t)n * sizeof(uint32_t) + 4);
            memcpy(r->tri, tri, 3 * (size_t)n * sizeof(uint32_t));
        }
        (void)T;
    }
    ml_decoder_get_connectivity(d, &r->conn);
    r->peak = ml_decoder_peak_memory(d);
    r->uses_mesh = ml_decoder_uses_mesh(d);
    r->lost = ml_decoder_frames_lost(d);
    ml_decoder_get_info(d, &r->info);
    r->name_status = ml_decoder_get_conn_name(d, &r->name);
    ml_decoder_destroy(d);
    free(g);
}

#endif
