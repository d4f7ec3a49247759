/* Connectivity by reference (CONN method 2, format version 9): a clip encoded with
 * ml_encoder_config.mesh names the mesh's CONN payload (its size and hash) instead
 * of coding it again. In every mode and reorder setting the named clip is the
 * clip coded alone but for HEAD's version and the 13-byte CONN, and decodes with
 * the mesh, at once, by bytes and resilient, to the same frames, triangles and
 * description (method 2); without the mesh, with another mesh's, with a damaged
 * name or a version before 9 it stops at CONN with ML_ERR_NEED_MESH (or
 * unsupported) and no frame. The encoder refuses a mesh that is not the clip's,
 * and ml_mesh_create refuses a named clip. */
#include <stdio.h>
#include <zlib.h>
#include "testutil.h"
#include "codec_util.h"
#include "mesh_decode.h"
#include "stream_craft.h"

static uint32_t chunk_len(const mem_out *m, size_t at) { return ml_get_u32(m->data + at); }

/* Offset of the n-th chunk (0 = HEAD) of a stream, from the chunk lengths. */
static size_t chunk_at(const mem_out *m, int n)
{
    size_t at = ML_SIGNATURE_SIZE;
    while (n-- > 0) at += ML_CHUNK_OVERHEAD + (size_t)chunk_len(m, at);
    return at;
}

/* FNV-1a 64 of n bytes, as spec/format.md 4.5 writes it. */
static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325u;
    while (n--) h = (h ^ *p++) * 0x100000001b3u;
    return h;
}

static int same_name(const ml_conn_name *a, const ml_conn_name *b)
{
    return a->payload_bytes == b->payload_bytes && a->hash == b->hash && !a->external == !b->external;
}

typedef struct kind { const char *name; ml_mode mode; int reorder, triangle_list; uint32_t levels; } kind;

static ml_encoder_config clip_config(const anim *a, const kind *k, const ml_mesh *mesh)
{
    ml_encoder_config c;
    ml_encoder_config_default(&c);
    c.mode = k->mode;
    c.reorder = k->reorder;
    c.triangle_list = k->triangle_list;
    c.levels = k->levels;
    c.segment_gops = 2;
    c.quality = 55;
    c.frame_count = a->T;
    c.mesh = mesh;
    return c;
}

static void test_kinds(void)
{
    static const kind kinds[] = {
        { "lifting", ML_MODE_LIFTING, ML_REORDER_NONE, 0, 3 },
        { "lifting, reorder all", ML_MODE_LIFTING, ML_REORDER_ALL, 0, 2 },
        { "lifting, triangle list", ML_MODE_LIFTING, ML_REORDER_NONE, 1, 3 },
        { "basis", ML_MODE_BASIS, ML_REORDER_NONE, 0, 3 },
        { "basis, reorder triangles", ML_MODE_BASIS, ML_REORDER_TRIANGLES, 0, 3 },
        { "mixed", ML_MODE_MIXED, ML_REORDER_NONE, 0, 2 },
    };
    size_t i;
    for (i = 0; i < sizeof(kinds) / sizeof(kinds[0]); i++) {
        const kind *k = &kinds[i];
        anim a, b;
        mem_out ma = { 0, 0, 0 }, own = { 0, 0, 0 }, named = { 0, 0, 0 };
        ml_mesh *mesh = NULL, *again = NULL;
        decoded r_own, r_named;
        size_t conn_own, conn_named, after_own, after_named, piece;
        anim_make(&a, 11, 9, 40, 0.2);
        anim_make(&b, 11, 9, 57, 0.55);
        CHECK(encode_anim(&a, clip_config(&a, k, NULL), &ma) == ML_OK);
        CHECK_MSG(ml_mesh_create(ma.data, ma.size, NULL, &mesh) == ML_OK, "%s", k->name);
        CHECK(encode_anim(&b, clip_config(&b, k, NULL), &own) == ML_OK);
        CHECK_MSG(encode_anim(&b, clip_config(&b, k, mesh), &named) == ML_OK, "%s", k->name);
        /* HEAD version 9, CONN of 13 bytes (method 2, the size, the hash), the rest
         * byte for byte the clip coded alone */
        conn_own = chunk_at(&own, 1);
        conn_named = chunk_at(&named, 1);
        CHECK(memcmp(named.data + conn_named + 4, "CONN", 4) == 0 && chunk_len(&named, conn_named) == 13);
        CHECK(named.data[conn_named + 8] == 2 && named.data[16] == 9 && named.data[17] == 0);
        CHECK_MSG(own.data[16] != 9, "%s: version %u alone", k->name, own.data[16]);
        CHECK((uint32_t)(named.data[conn_named + 9] | named.data[conn_named + 10] << 8 |
                         named.data[conn_named + 11] << 16 | (uint32_t)named.data[conn_named + 12] << 24) ==
              chunk_len(&own, conn_own));
        after_own = conn_own + 12 + chunk_len(&own, conn_own);
        after_named = conn_named + 12 + 13;
        CHECK_MSG(own.size - after_own == named.size - after_named &&
                  memcmp(own.data + after_own, named.data + after_named, own.size - after_own) == 0,
                  "%s: the chunks after CONN differ", k->name);
        CHECK(memcmp(own.data + 20, named.data + 20, 44) == 0);   /* HEAD but its version */
        /* decoded with the mesh: the frames and triangles of the clip alone */
        decode_with(&own, NULL, 0, 0, 0, b.V, b.T, b.T, &r_own);
        CHECK_MSG(r_own.status == ML_END && r_own.frames == b.T, "%s", k->name);
        /* the names: the clip alone goes by its own payload's (the mesh's, which
         * the named clip carries), the named clip by the one it carries */
        {
            ml_conn_name mesh_name;
            CHECK(ml_mesh_get_name(mesh, &mesh_name) == ML_OK && !mesh_name.external);
            CHECK(r_own.name_status == ML_OK && !r_own.name.external &&
                  r_own.name.payload_bytes == chunk_len(&own, conn_own) &&
                  r_own.name.hash == fnv1a(own.data + conn_own + 8, chunk_len(&own, conn_own)));
            CHECK_MSG(same_name(&r_own.name, &mesh_name), "%s: the clip alone and its mesh go by one name", k->name);
        }
        for (piece = 0; piece < 2; piece++) {
            decode_with(&named, mesh, piece, 0, (int)piece, b.V, b.T, b.T, &r_named);
            CHECK_MSG(r_named.status == ML_END && r_named.frames == b.T && r_named.uses_mesh == 1,
                      "%s, piece %u: status %d, %u frames", k->name, (unsigned)piece, (int)r_named.status,
                      r_named.frames);
            CHECK(memcmp(r_own.grid, r_named.grid, (size_t)b.T * b.V * 12) == 0);
            CHECK(r_own.tri && r_named.tri && memcmp(r_own.tri, r_named.tri, 3 * (size_t)b.ntri * 4) == 0);
            CHECK(r_named.conn.method == ML_CONN_METHOD_EXTERNAL && r_named.conn.payload_bytes == 13 &&
                  r_named.conn.permutation_bytes == 0);
            CHECK(r_named.name_status == ML_OK && r_named.name.external &&
                  r_named.name.payload_bytes == r_own.name.payload_bytes && r_named.name.hash == r_own.name.hash);
            CHECK(r_named.conn.traversal_order == r_own.conn.traversal_order &&
                  r_named.conn.has_permutation == r_own.conn.has_permutation &&
                  r_named.conn.triangles_reordered == r_own.conn.triangles_reordered);
            decoded_free(&r_named);
        }
        /* without the mesh: stopped at CONN, no frame */
        decode_with(&named, NULL, 0, 0, 0, b.V, b.T, b.T, &r_named);
        CHECK_MSG(r_named.status == ML_ERR_NEED_MESH && r_named.frames == 0 && !r_named.tri,
                  "%s: status %d", k->name, (int)r_named.status);
        /* ... and says which mesh it needs */
        CHECK(r_named.name_status == ML_OK && r_named.name.external &&
              r_named.name.payload_bytes == r_own.name.payload_bytes && r_named.name.hash == r_own.name.hash);
        decoded_free(&r_named);
        decode_with(&named, NULL, 0, 0, 1, b.V, b.T, b.T, &r_named);   /* resilient: CONN damage is not skipped */
        CHECK(r_named.status == ML_ERR_NEED_MESH && r_named.frames == 0);
        decoded_free(&r_named);
        /* a named clip has no connectivity to make a mesh of */
        CHECK(ml_mesh_create(named.data, named.size, NULL, &again) == ML_ERR_NEED_MESH && again == NULL);
        /* a mesh made from the clip coded alone is the same mesh */
        CHECK(ml_mesh_create(own.data, own.size, NULL, &again) == ML_OK);
        decode_with(&named, again, 0, 0, 0, b.V, b.T, b.T, &r_named);
        CHECK(r_named.status == ML_END && r_named.frames == b.T &&
              memcmp(r_own.grid, r_named.grid, (size_t)b.T * b.V * 12) == 0);
        decoded_free(&r_named);
        ml_mesh_destroy(again);
        decoded_free(&r_own);
        ml_mesh_destroy(mesh);
        free(ma.data); free(own.data); free(named.data);
        anim_free(&a); anim_free(&b);
    }
}

/* The wrong mesh: the decoder needs the right one, the encoder refuses it. */
static void test_wrong_mesh(void)
{
    static const kind basis = { "basis", ML_MODE_BASIS, ML_REORDER_NONE, 0, 3 };
    static const kind basis_rt = { "basis", ML_MODE_BASIS, ML_REORDER_TRIANGLES, 0, 3 };
    static const kind lifting_all = { "lifting", ML_MODE_LIFTING, ML_REORDER_ALL, 0, 3 };
    anim a, b, c;
    mem_out ma = { 0, 0, 0 }, mb = { 0, 0, 0 }, mrt = { 0, 0, 0 }, named = { 0, 0, 0 }, x = { 0, 0, 0 };
    ml_mesh *mesh_a = NULL, *mesh_b = NULL, *mesh_rt = NULL;
    decoded r;
    size_t conn;
    anim_make(&a, 11, 9, 40, 0.2);
    anim_make(&b, 9, 11, 40, 0.2);    /* as many vertices and triangles, other faces */
    anim_make(&c, 11, 9, 33, 0.4);
    CHECK(encode_anim(&a, clip_config(&a, &basis, NULL), &ma) == ML_OK);
    CHECK(encode_anim(&b, clip_config(&b, &basis, NULL), &mb) == ML_OK);
    CHECK(encode_anim(&a, clip_config(&a, &basis_rt, NULL), &mrt) == ML_OK);
    CHECK(ml_mesh_create(ma.data, ma.size, NULL, &mesh_a) == ML_OK);
    CHECK(ml_mesh_create(mb.data, mb.size, NULL, &mesh_b) == ML_OK);
    CHECK(ml_mesh_create(mrt.data, mrt.size, NULL, &mesh_rt) == ML_OK);
    CHECK(encode_anim(&c, clip_config(&c, &basis, mesh_a), &named) == ML_OK);
    /* another mesh of as many vertices and triangles; the same faces in another order */
    decode_with(&named, mesh_b, 0, 0, 0, c.V, c.T, c.T, &r);
    CHECK(r.status == ML_ERR_NEED_MESH && r.frames == 0 && r.uses_mesh == 0);
    decoded_free(&r);
    decode_with(&named, mesh_rt, 0, 0, 0, c.V, c.T, c.T, &r);
    CHECK(r.status == ML_ERR_NEED_MESH && r.frames == 0);
    decoded_free(&r);
    decode_with(&named, mesh_a, 1, 0, 0, c.V, c.T, c.T, &r);
    CHECK(r.status == ML_END && r.frames == c.T);
    decoded_free(&r);
    /* one bit of the hash, of the size; the version before 9; a longer payload */
    conn = chunk_at(&named, 1);
    CHECK(mem_write(&x, named.data, named.size) == 0);
    x.data[conn + 8 + 12] ^= 0x10;
    sc_fix_crc(x.data + conn);
    decode_with(&x, mesh_a, 0, 0, 0, c.V, c.T, c.T, &r);
    CHECK(r.status == ML_ERR_NEED_MESH && r.frames == 0);
    {
        /* the name it needs is the flipped one (bit 4 of the hash's byte 7) */
        ml_conn_name na;
        CHECK(ml_mesh_get_name(mesh_a, &na) == ML_OK);
        CHECK(r.name_status == ML_OK && r.name.external && r.name.payload_bytes == na.payload_bytes &&
              (r.name.hash ^ na.hash) == (uint64_t)0x10 << 56);
    }
    decoded_free(&r);
    memcpy(x.data, named.data, named.size);
    x.data[conn + 8 + 1] ^= 1;
    sc_fix_crc(x.data + conn);
    decode_with(&x, mesh_a, 0, 0, 0, c.V, c.T, c.T, &r);
    CHECK(r.status == ML_ERR_NEED_MESH);
    decoded_free(&r);
    memcpy(x.data, named.data, named.size);
    x.data[16] = 8;
    sc_fix_crc(x.data + 8);
    decode_with(&x, mesh_a, 0, 0, 0, c.V, c.T, c.T, &r);
    CHECK_MSG(r.status == ML_ERR_UNSUPPORTED && r.frames == 0, "status %d", (int)r.status);
    decoded_free(&r);
    /* the encoder: a mesh of other faces, of another reorder setting */
    {
        mem_out y = { 0, 0, 0 };
        CHECK(encode_anim(&c, clip_config(&c, &basis, mesh_b), &y) == ML_ERR_INVALID_ARGUMENT);
        CHECK(encode_anim(&c, clip_config(&c, &basis, mesh_rt), &y) == ML_ERR_INVALID_ARGUMENT);
        CHECK(encode_anim(&c, clip_config(&c, &lifting_all, mesh_a), &y) == ML_ERR_INVALID_ARGUMENT);
        CHECK(encode_anim(&c, clip_config(&c, &basis_rt, mesh_rt), &y) == ML_OK);
        free(y.data);
    }
    ml_mesh_destroy(mesh_a); ml_mesh_destroy(mesh_b); ml_mesh_destroy(mesh_rt);
    free(ma.data); free(mb.data); free(mrt.data); free(named.data); free(x.data);
    anim_free(&a); anim_free(&b); anim_free(&c);
}

/* Squared error of the decoded frames against the input. */
static double grid_sse(const decoded *r, const anim *a)
{
    double e = 0.0;
    size_t j;
    for (j = 0; j < (size_t)a->T * a->V * 3; j++) {
        const double x = r->info.grid_origin[j % 3] + (double)r->info.grid_step * r->grid[j] - a->xyz[j];
        e += x * x;
    }
    return e;
}

/* A target met on the clip's own bytes: a named clip at a rate spends what the
 * connectivity no longer takes on its frames, and a KG error target in two
 * passes (the analysis encodes with the mesh too) reaches its error. */
static void test_targets(void)
{
    static const kind lifting = { "lifting", ML_MODE_LIFTING, ML_REORDER_NONE, 0, 3 };
    anim a, b;
    mem_out ma = { 0, 0, 0 }, own = { 0, 0, 0 }, named = { 0, 0, 0 };
    ml_mesh *mesh = NULL;
    ml_encoder_config c;
    anim_make(&a, 17, 15, 48, 0.2);
    anim_make(&b, 17, 15, 64, 0.35);
    CHECK(encode_anim(&a, clip_config(&a, &lifting, NULL), &ma) == ML_OK);
    CHECK(ml_mesh_create(ma.data, ma.size, NULL, &mesh) == ML_OK);
    c = clip_config(&b, &lifting, NULL);
    c.target = ML_TARGET_RATE;
    c.target_value = 3.0;
    CHECK(encode_anim(&b, c, &own) == ML_OK);
    c.mesh = mesh;
    CHECK(encode_anim(&b, c, &named) == ML_OK);
    {
        const double bpvf_own = 8.0 * (double)own.size / ((double)b.V * b.T);
        const double bpvf_named = 8.0 * (double)named.size / ((double)b.V * b.T);
        decoded ro, rn;
        CHECK_MSG(fabs(bpvf_own - 3.0) < 0.15 && fabs(bpvf_named - 3.0) < 0.15, "bpvf %.3f alone, %.3f named",
                  bpvf_own, bpvf_named);
        decode_with(&own, NULL, 0, 0, 0, b.V, b.T, b.T, &ro);
        decode_with(&named, mesh, 0, 0, 0, b.V, b.T, b.T, &rn);
        CHECK(ro.status == ML_END && rn.status == ML_END && rn.frames == b.T);
        /* the named clip's frames got the connectivity's bytes: closer to the input */
        CHECK_MSG(grid_sse(&rn, &b) < grid_sse(&ro, &b), "squared error %.4g named, %.4g alone",
                  grid_sse(&rn, &b), grid_sse(&ro, &b));
        decoded_free(&ro); decoded_free(&rn);
    }
    ml_mesh_destroy(mesh);
    free(ma.data); free(own.data); free(named.data);
    anim_free(&a); anim_free(&b);
}

/* ml_decoder_get_conn_name before CONN is read, and its bad arguments. */
static void test_name_states(void)
{
    static const kind basis = { "basis", ML_MODE_BASIS, ML_REORDER_NONE, 0, 3 };
    anim a;
    mem_out m = { 0, 0, 0 };
    ml_decoder_config dc;
    ml_decoder *d;
    ml_conn_name name;
    size_t used = 0;
    const size_t conn = 8 + 12 + 48;   /* after the signature and HEAD */
    anim_make(&a, 11, 9, 20, 0.3);
    CHECK(encode_anim(&a, clip_config(&a, &basis, NULL), &m) == ML_OK);
    CHECK(chunk_at(&m, 1) == conn);
    ml_decoder_config_default(&dc);
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    CHECK(ml_decoder_get_conn_name(d, &name) == ML_NEED_INPUT);
    CHECK(ml_decoder_push(d, m.data, conn + 12 + chunk_len(&m, conn) - 1, &used) == ML_OK);
    CHECK(ml_decoder_get_conn_name(d, &name) == ML_NEED_INPUT);   /* CONN not whole yet */
    CHECK(ml_decoder_push(d, m.data + used, 1, &used) == ML_OK);
    CHECK(ml_decoder_get_conn_name(d, &name) == ML_OK && !name.external &&
          name.payload_bytes == chunk_len(&m, conn));
    CHECK(ml_decoder_get_conn_name(d, NULL) == ML_ERR_INVALID_ARGUMENT);
    CHECK(ml_decoder_get_conn_name(NULL, &name) == ML_ERR_INVALID_ARGUMENT);
    CHECK(ml_mesh_get_name(NULL, &name) == ML_ERR_INVALID_ARGUMENT);
    ml_decoder_destroy(d);
    free(m.data);
    anim_free(&a);
}

int main(void)
{
    test_name_states();
    test_kinds();
    test_wrong_mesh();
    test_targets();
    (void)decode_buf;
    SC_USE_ALL();
    TEST_MAIN_END("test_mesh_external");
}
