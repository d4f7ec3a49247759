/* A mesh decoded once (ml_mesh_create) and given to the decoders of other streams
 * of the same connectivity (ml_decoder_config.mesh): in every mode and reorder
 * setting, a clip of other motion than the mesh's takes the mesh's connectivity
 * and decodes to the frames, triangles and description a decoder of its own
 * gives, fed at once, by bytes and in pieces, with less memory; two decoders
 * share one mesh at the same time; resilient decoding of damaged data and a
 * seek by bytes behave as without it; a stream of another connectivity, or of
 * the same one with other HEAD flags or a version of other rules, decodes its own,
 * and a version of the same rules (the coder's order: lifting 4, basis 6) shares. ml_mesh_create reads no
 * byte past CONN and refuses a bad signature, a damaged or cut CONN chunk and bad
 * arguments, and every allocation failed in turn leaks nothing. */
#include <stdio.h>
#include <zlib.h>
#include "testutil.h"
#include "codec_util.h"
#include "mesh_decode.h"
#include "stream_craft.h"

/* Both decodes gave the same frames, triangles and description. */
static int same_decode(const decoded *a, const decoded *b, uint32_t V, uint32_t ntri, uint32_t max)
{
    const uint32_t n = a->frames < max ? a->frames : max;
    return a->status == b->status && a->frames == b->frames && a->lost == b->lost &&
           memcmp(a->grid, b->grid, (size_t)n * V * 12) == 0 && a->tri && b->tri &&
           memcmp(a->tri, b->tri, 3 * (size_t)ntri * sizeof(uint32_t)) == 0 &&
           memcmp(&a->conn, &b->conn, sizeof(a->conn)) == 0;
}

typedef struct clip_kind { const char *name; ml_mode mode; int reorder; uint32_t levels; } clip_kind;

static void encode_clip(const anim *a, const clip_kind *k, mem_out *m)
{
    ml_encoder_config c;
    ml_encoder_config_default(&c);
    c.mode = k->mode;
    c.reorder = k->reorder;
    c.levels = k->levels;
    c.segment_gops = 2;
    c.quality = 55;
    c.frame_count = a->T;
    CHECK(encode_anim(a, c, m) == ML_OK);
}

/* Clip A makes the mesh; clip B (other motion, other length, the same mesh) takes it. */
static void test_modes(void)
{
    static const clip_kind kinds[] = {
        { "lifting", ML_MODE_LIFTING, ML_REORDER_NONE, 3 },
        { "lifting, reorder all", ML_MODE_LIFTING, ML_REORDER_ALL, 2 },
        { "lifting, 0 levels", ML_MODE_LIFTING, ML_REORDER_NONE, 0 },
        { "basis", ML_MODE_BASIS, ML_REORDER_NONE, 3 },
        { "basis, reorder triangles", ML_MODE_BASIS, ML_REORDER_TRIANGLES, 3 },
        { "mixed", ML_MODE_MIXED, ML_REORDER_NONE, 2 },
    };
    size_t i;
    for (i = 0; i < sizeof(kinds) / sizeof(kinds[0]); i++) {
        anim a, b;
        mem_out ma = { 0, 0, 0 }, mb = { 0, 0, 0 };
        ml_mesh *mesh = NULL;
        decoded own, shared;
        const size_t pieces[3] = { 0, 1, 700 };
        size_t p;
        anim_make(&a, 11, 9, 40, 0.2);
        anim_make(&b, 11, 9, 57, 0.55);
        encode_clip(&a, &kinds[i], &ma);
        encode_clip(&b, &kinds[i], &mb);
        CHECK_MSG(ml_mesh_create(ma.data, ma.size, NULL, &mesh) == ML_OK, "%s", kinds[i].name);
        CHECK(mesh && ml_mesh_memory(mesh) > 3 * (size_t)b.ntri * sizeof(uint32_t));
        decode_with(&mb, NULL, 0, 0, 0, b.V, b.T, b.T, &own);
        CHECK_MSG(own.status == ML_END && own.frames == b.T && own.uses_mesh == 0, "%s", kinds[i].name);
        {
            /* the helper every test decodes with gives those frames */
            int32_t *grid = (int32_t *)malloc((size_t)b.T * b.V * 12);
            uint32_t n = 0;
            CHECK(decode_buf(mb.data, mb.size, 0, 0, NULL, grid, b.T, &n, b.V) == ML_OK && n == b.T &&
                  memcmp(grid, own.grid, (size_t)b.T * b.V * 12) == 0);
            free(grid);
        }
        for (p = 0; p < 3; p++) {
            decode_with(&mb, mesh, pieces[p], pieces[p] == 700, 0, b.V, b.T, b.T, &shared);
            CHECK_MSG(shared.uses_mesh == 1, "%s, pieces %u", kinds[i].name, (unsigned)pieces[p]);
            CHECK_MSG(same_decode(&own, &shared, b.V, b.ntri, b.T), "%s, pieces %u", kinds[i].name, (unsigned)pieces[p]);
            /* the connectivity's memory is the mesh's */
            CHECK_MSG(shared.peak + 3 * (uint64_t)b.ntri * sizeof(uint32_t) <= own.peak,
                      "%s: peak %llu with the mesh, %llu without", kinds[i].name,
                      (unsigned long long)shared.peak, (unsigned long long)own.peak);
            decoded_free(&shared);
        }
        /* the clip the mesh was made from takes it too */
        {
            decoded own_a, shared_a;
            decode_with(&ma, NULL, 0, 0, 0, a.V, a.T, a.T, &own_a);
            decode_with(&ma, mesh, 0, 0, 0, a.V, a.T, a.T, &shared_a);
            CHECK(shared_a.uses_mesh == 1 && same_decode(&own_a, &shared_a, a.V, a.ntri, a.T));
            decoded_free(&own_a);
            decoded_free(&shared_a);
        }
        decoded_free(&own);
        ml_mesh_destroy(mesh);
        free(ma.data); free(mb.data);
        anim_free(&a); anim_free(&b);
    }
}

/* A stream with one HEAD byte (at `at`) set to `value` and its CRC made again,
 * decoded with the mesh of the stream as it was: HEAD and CONN no longer describe
 * the mesh's connectivity, so the decoder decodes its own, as one without the mesh
 * does (the same status, frames and triangles). */
static void own_after_head_edit(const mem_out *src, size_t at, unsigned char value, const anim *a)
{
    mem_out cr = { 0, 0, 0 };
    ml_mesh *mesh = NULL;
    decoded own, shared;
    CHECK(ml_mesh_create(src->data, src->size, NULL, &mesh) == ML_OK);
    CHECK(mem_write(&cr, src->data, src->size) == 0);
    cr.data[at] = value;
    sc_fix_crc(cr.data + ML_SIGNATURE_SIZE);   /* HEAD's */
    decode_with(&cr, NULL, 0, 0, 0, a->V, a->T, a->T, &own);
    decode_with(&cr, mesh, 0, 0, 0, a->V, a->T, a->T, &shared);
    CHECK(shared.uses_mesh == 0 && own.status == shared.status && own.frames == shared.frames);
    CHECK(own.status != ML_END || memcmp(own.tri, shared.tri, 3 * (size_t)a->ntri * 4) == 0);
    decoded_free(&own); decoded_free(&shared);
    ml_mesh_destroy(mesh);
    free(cr.data);
}

/* Another connectivity, or the same one with other HEAD flags: decoded as its own. */
static void test_mismatch(void)
{
    static const clip_kind lifting = { "lifting", ML_MODE_LIFTING, ML_REORDER_NONE, 3 };
    static const clip_kind basis = { "basis", ML_MODE_BASIS, ML_REORDER_NONE, 3 };
    static const clip_kind basis_rt = { "basis", ML_MODE_BASIS, ML_REORDER_TRIANGLES, 3 };
    anim a, b, c;
    mem_out ma = { 0, 0, 0 }, mb = { 0, 0, 0 }, mc = { 0, 0, 0 }, mrt = { 0, 0, 0 };
    ml_mesh *mesh = NULL;
    decoded own, shared;
    anim_make(&a, 11, 9, 40, 0.2);
    anim_make(&b, 9, 11, 40, 0.2);    /* as many vertices and triangles, other faces */
    anim_make(&c, 10, 9, 40, 0.2);
    encode_clip(&a, &basis, &ma);
    encode_clip(&b, &basis, &mb);
    encode_clip(&c, &basis, &mc);
    encode_clip(&a, &basis_rt, &mrt);
    CHECK(ml_mesh_create(ma.data, ma.size, NULL, &mesh) == ML_OK);
    decode_with(&mb, NULL, 0, 0, 0, b.V, b.T, b.T, &own);
    decode_with(&mb, mesh, 0, 0, 0, b.V, b.T, b.T, &shared);
    CHECK(own.status == ML_END && shared.uses_mesh == 0 && same_decode(&own, &shared, b.V, b.ntri, b.T));
    decoded_free(&own); decoded_free(&shared);
    decode_with(&mc, NULL, 0, 0, 0, c.V, c.T, c.T, &own);
    decode_with(&mc, mesh, 1, 0, 0, c.V, c.T, c.T, &shared);
    CHECK(own.status == ML_END && shared.uses_mesh == 0 && same_decode(&own, &shared, c.V, c.ntri, c.T));
    decoded_free(&own); decoded_free(&shared);
    /* the same faces with the triangles reordered: HEAD flag bit 1 and CONN differ */
    decode_with(&mrt, NULL, 0, 0, 0, a.V, a.T, a.T, &own);
    decode_with(&mrt, mesh, 0, 0, 0, a.V, a.T, a.T, &shared);
    CHECK(own.status == ML_END && shared.uses_mesh == 0 && same_decode(&own, &shared, a.V, a.ntri, a.T));
    decoded_free(&own); decoded_free(&shared);
    ml_mesh_destroy(mesh);
    {
        /* HEAD's version alone changed (7 -> 6: the permutation part's rules of
         * version 4): the CONN payload is the mesh's, the rules are not */
        CHECK(ma.data[16] == 7 && ma.data[17] == 0);
        own_after_head_edit(&ma, 16, 6, &a);
    }
    {
        /* in the coder's order, lifting streams are version 4 and basis ones 6, but
         * without a permutation part CONN decodes alike: the lifting clip's mesh
         * serves the basis clip */
        static const clip_kind lifting_all = { "lifting", ML_MODE_LIFTING, ML_REORDER_ALL, 3 };
        static const clip_kind basis_all = { "basis", ML_MODE_BASIS, ML_REORDER_ALL, 3 };
        mem_out ml = { 0, 0, 0 }, mbs = { 0, 0, 0 };
        encode_clip(&a, &lifting_all, &ml);
        encode_clip(&b, &basis_all, &mbs);
        CHECK(ml.data[16] == 4 && mbs.data[16] == 6);
        CHECK(ml_mesh_create(ml.data, ml.size, NULL, &mesh) == ML_OK);
        decode_with(&mbs, NULL, 0, 0, 0, b.V, b.T, b.T, &own);
        decode_with(&mbs, mesh, 0, 0, 0, b.V, b.T, b.T, &shared);
        /* b has other faces than a: its own */
        CHECK(shared.uses_mesh == 0 && same_decode(&own, &shared, b.V, b.ntri, b.T));
        decoded_free(&own); decoded_free(&shared);
        free(mbs.data); mbs.data = NULL; mbs.size = mbs.cap = 0;
        {
            anim a2;
            anim_make(&a2, 11, 9, 52, 0.45);   /* a's faces, other motion */
            encode_clip(&a2, &basis_all, &mbs);
            decode_with(&mbs, NULL, 0, 0, 0, a2.V, a2.T, a2.T, &own);
            decode_with(&mbs, mesh, 0, 0, 0, a2.V, a2.T, a2.T, &shared);
            CHECK(own.status == ML_END && shared.uses_mesh == 1 && same_decode(&own, &shared, a2.V, a2.ntri, a2.T));
            decoded_free(&own); decoded_free(&shared);
            anim_free(&a2);
        }
        ml_mesh_destroy(mesh);
        free(ml.data); free(mbs.data);
    }
    {
        /* HEAD's flags alone changed (its CRC made again): the CONN payload is the
         * mesh's, but it now decodes otherwise (flag bit 1 cleared: the permutation
         * part goes on to the triangles, spec section 4.4) */
        CHECK(memcmp(mrt.data + 12, "HEAD", 4) == 0 && (mrt.data[18] & 2) != 0);
        own_after_head_edit(&mrt, 18, (unsigned char)(mrt.data[18] & ~2u), &a);
    }
    /* a lifting clip of the same faces: a format version of its own, so its own CONN */
    {
        mem_out ml = { 0, 0, 0 };
        encode_clip(&a, &lifting, &ml);
        CHECK(ml_mesh_create(ml.data, ml.size, NULL, &mesh) == ML_OK);
        decode_with(&ma, NULL, 0, 0, 0, a.V, a.T, a.T, &own);
        decode_with(&ma, mesh, 0, 0, 0, a.V, a.T, a.T, &shared);
        CHECK(same_decode(&own, &shared, a.V, a.ntri, a.T));
        decoded_free(&own); decoded_free(&shared);
        ml_mesh_destroy(mesh);
        free(ml.data);
    }
    free(ma.data); free(mb.data); free(mc.data); free(mrt.data);
    anim_free(&a); anim_free(&b); anim_free(&c);
}

/* Two decoders of two clips on one mesh, their pushes and pulls interleaved. */
static void test_two_decoders(void)
{
    static const clip_kind kind = { "lifting", ML_MODE_LIFTING, ML_REORDER_NONE, 3 };
    anim a, b;
    mem_out ma = { 0, 0, 0 }, mb = { 0, 0, 0 };
    ml_mesh *mesh = NULL;
    decoded own_a, own_b;
    ml_decoder *d[2];
    const mem_out *m[2];
    const decoded *ref[2];
    size_t pos[2] = { 0, 0 };
    uint32_t got[2] = { 0, 0 }, i, V;
    int32_t *g;
    int bad = 0;
    anim_make(&a, 12, 10, 48, 0.2);
    anim_make(&b, 12, 10, 48, 0.6);
    V = a.V;
    encode_clip(&a, &kind, &ma);
    encode_clip(&b, &kind, &mb);
    decode_with(&ma, NULL, 0, 0, 0, V, a.T, a.T, &own_a);
    decode_with(&mb, NULL, 0, 0, 0, V, b.T, b.T, &own_b);
    CHECK(ml_mesh_create(mb.data, mb.size, NULL, &mesh) == ML_OK);
    m[0] = &ma; m[1] = &mb; ref[0] = &own_a; ref[1] = &own_b;
    g = (int32_t *)malloc((size_t)V * 12);
    for (i = 0; i < 2; i++) {
        ml_decoder_config dc;
        ml_decoder_config_default(&dc);
        dc.mesh = mesh;
        CHECK(ml_decoder_create(&dc, &d[i]) == ML_OK);
    }
    while (pos[0] < ma.size || pos[1] < mb.size) {
        for (i = 0; i < 2; i++) {
            size_t want = m[i]->size - pos[i] > 97 ? 97 : m[i]->size - pos[i], used = 0;
            uint32_t idx;
            if (want) CHECK(ml_decoder_push(d[i], m[i]->data + pos[i], want, &used) == ML_OK);
            pos[i] += used;
            /* one frame a turn, so the other decoder's undo runs in between */
            if (ml_decoder_pull_frame_grid(d[i], g, &idx) == ML_OK) {
                if (idx != got[i] || memcmp(g, ref[i]->grid + (size_t)idx * V * 3, (size_t)V * 12) != 0) bad = 1;
                got[i]++;
            }
        }
    }
    for (i = 0; i < 2; i++) {
        uint32_t idx;
        ml_status s;
        CHECK(ml_decoder_finish(d[i]) == ML_OK);
        while ((s = ml_decoder_pull_frame_grid(d[i], g, &idx)) == ML_OK) {
            if (idx != got[i] || memcmp(g, ref[i]->grid + (size_t)idx * V * 3, (size_t)V * 12) != 0) bad = 1;
            got[i]++;
        }
        CHECK(s == ML_END && ml_decoder_uses_mesh(d[i]) == 1);
        ml_decoder_destroy(d[i]);
    }
    CHECK(!bad && got[0] == a.T && got[1] == b.T);
    free(g);
    decoded_free(&own_a); decoded_free(&own_b);
    ml_mesh_destroy(mesh);
    free(ma.data); free(mb.data);
    anim_free(&a); anim_free(&b);
}

/* Damage after CONN (resilient) and a seek by bytes: the same with the mesh. */
static void test_damage_and_seek(void)
{
    static const clip_kind kinds[2] = { { "lifting", ML_MODE_LIFTING, ML_REORDER_NONE, 2 },
                                        { "mixed", ML_MODE_MIXED, ML_REORDER_NONE, 2 } };
    int k;
    for (k = 0; k < 2; k++) {
        anim a;
        mem_out m = { 0, 0, 0 };
        ml_mesh *mesh = NULL;
        decoded own, shared;
        size_t at;
        anim_make(&a, 10, 8, 64, 0.3);
        encode_clip(&a, &kinds[k], &m);
        CHECK(ml_mesh_create(m.data, m.size, NULL, &mesh) == ML_OK);
        for (at = m.size / 3; at < m.size - 40; at += m.size / 4) {
            mem_out dm = { 0, 0, 0 };
            CHECK(mem_write(&dm, m.data, m.size) == 0);
            dm.data[at] ^= 0x5A;
            decode_with(&dm, NULL, 0, 0, 1, a.V, a.T, a.T, &own);
            decode_with(&dm, mesh, 333, 0, 1, a.V, a.T, a.T, &shared);
            CHECK_MSG(shared.uses_mesh == 1 && same_decode(&own, &shared, a.V, a.ntri, a.T),
                      "%s, byte %u damaged", kinds[k].name, (unsigned)at);
            CHECK(own.lost > 0 || own.status != ML_END);
            decoded_free(&own); decoded_free(&shared);
            free(dm.data);
        }
        {
            /* a seek to the middle of the stream: the frames from the segment found */
            ml_decoder *d[2];
            int32_t *g[2];
            uint32_t i, idx[2], n = 0;
            int bad = 0;
            for (i = 0; i < 2; i++) {
                ml_decoder_config dc;
                size_t used, conn_end = 0;
                ml_conn_info ci;
                ml_decoder_config_default(&dc);
                dc.mesh = i ? mesh : NULL;
                CHECK(ml_decoder_create(&dc, &d[i]) == ML_OK);
                /* up to the connectivity, then from the middle */
                while (ml_decoder_get_connectivity(d[i], &ci) != ML_OK && conn_end < m.size) {
                    CHECK(ml_decoder_push(d[i], m.data + conn_end, 1, &used) == ML_OK);
                    conn_end += used;
                }
                CHECK(ml_decoder_seek(d[i], m.size / 2) == ML_OK);
                CHECK(ml_decoder_push(d[i], m.data + m.size / 2, m.size - m.size / 2, &used) == ML_OK);
                CHECK(ml_decoder_finish(d[i]) == ML_OK);
                g[i] = (int32_t *)malloc((size_t)a.V * 12);
            }
            for (;;) {
                const ml_status s0 = ml_decoder_pull_frame_grid(d[0], g[0], &idx[0]);
                const ml_status s1 = ml_decoder_pull_frame_grid(d[1], g[1], &idx[1]);
                if (s0 != s1) { bad = 1; break; }
                if (s0 != ML_OK) break;
                if (idx[0] != idx[1] || memcmp(g[0], g[1], (size_t)a.V * 12) != 0) bad = 1;
                n++;
            }
            CHECK_MSG(!bad && n > 0 && n < a.T && ml_decoder_uses_mesh(d[1]) == 1, "%s: seek", kinds[k].name);
            for (i = 0; i < 2; i++) { ml_decoder_destroy(d[i]); free(g[i]); }
        }
        ml_mesh_destroy(mesh);
        free(m.data);
        anim_free(&a);
    }
}

static void test_create(void)
{
    static const clip_kind kind = { "basis", ML_MODE_BASIS, ML_REORDER_NONE, 3 };
    anim a;
    mem_out m = { 0, 0, 0 }, bad = { 0, 0, 0 };
    ml_mesh *mesh = (ml_mesh *)&m;   /* not NULL: create sets it */
    ml_decoder_config half;
    size_t conn_at, conn_end, k, total;
    int leaks = 0, fails = 0;
    anim_make(&a, 11, 9, 40, 0.2);
    encode_clip(&a, &kind, &m);
    /* the chunk after HEAD is CONN (section 2) */
    conn_at = 8 + 12 + ((size_t)m.data[8] | (size_t)m.data[9] << 8);
    CHECK(memcmp(m.data + conn_at + 4, "CONN", 4) == 0);
    conn_end = conn_at + 12 + ((size_t)m.data[conn_at] | (size_t)m.data[conn_at + 1] << 8 |
                               (size_t)m.data[conn_at + 2] << 16);
    CHECK(ml_mesh_create(m.data, m.size, NULL, NULL) == ML_ERR_INVALID_ARGUMENT);
    CHECK(ml_mesh_create(NULL, 10, NULL, &mesh) == ML_ERR_INVALID_ARGUMENT && mesh == NULL);
    ml_decoder_config_default(&half);
    half.allocator.alloc = fail_alloc;
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_ERR_INVALID_ARGUMENT && mesh == NULL);
    /* the limits apply */
    ml_decoder_config_default(&half);
    half.max_vertices = a.V - 1;
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_ERR_LIMIT && mesh == NULL);
    half.max_vertices = a.V;
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_OK && mesh != NULL);
    ml_mesh_destroy(mesh);
    half.max_frames = a.T - 1;   /* HEAD's frame count (found by fuzz_decode) */
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_ERR_LIMIT && mesh == NULL);
    ml_decoder_config_default(&half);
    half.max_triangles = a.ntri - 1;
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_ERR_LIMIT && mesh == NULL);
    ml_decoder_config_default(&half);
    half.max_chunk_bytes = (uint32_t)(conn_end - conn_at - 13);   /* the CONN payload's size - 1 */
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_ERR_LIMIT && mesh == NULL);
    ml_decoder_config_default(&half);
    half.max_memory_bytes = 20000;
    CHECK(ml_mesh_create(m.data, m.size, &half, &mesh) == ML_ERR_LIMIT && mesh == NULL);
    CHECK(ml_mesh_create(NULL, 0, NULL, &mesh) == ML_ERR_TRUNCATED && mesh == NULL);
    CHECK(ml_mesh_create(m.data, conn_at, NULL, &mesh) == ML_ERR_TRUNCATED && mesh == NULL);
    CHECK(ml_mesh_create(m.data, conn_end - 1, NULL, &mesh) == ML_ERR_TRUNCATED && mesh == NULL);
    /* exactly up to the end of CONN, and a stream damaged after it: only CONN is read */
    CHECK(ml_mesh_create(m.data, conn_end, NULL, &mesh) == ML_OK && mesh);
    ml_mesh_destroy(mesh);
    CHECK(mem_write(&bad, m.data, m.size) == 0);
    memset(bad.data + conn_end, 0xEE, bad.size - conn_end);
    CHECK(ml_mesh_create(bad.data, bad.size, NULL, &mesh) == ML_OK && mesh);
    ml_mesh_destroy(mesh);
    bad.data[conn_end - 7] ^= 1;
    CHECK(ml_mesh_create(bad.data, bad.size, NULL, &mesh) == ML_ERR_BAD_CRC && mesh == NULL);
    bad.data[0] ^= 1;
    CHECK(ml_mesh_create(bad.data, bad.size, NULL, &mesh) == ML_ERR_BAD_SIGNATURE && mesh == NULL);
    ml_mesh_destroy(NULL);
    CHECK(ml_mesh_memory(NULL) == 0);
    CHECK(ml_decoder_uses_mesh(NULL) == 0);
    /* every allocation failed in turn */
    {
        failing f = { 0, 0, 0 };
        ml_decoder_config fa;
        ml_decoder_config_default(&fa);
        fa.allocator.alloc = fail_alloc; fa.allocator.free = fail_free; fa.allocator.user = &f;
        CHECK(ml_mesh_create(m.data, m.size, &fa, &mesh) == ML_OK);
        total = f.calls;
        CHECK(f.live > 0);
        ml_mesh_destroy(mesh);
        CHECK(f.live == 0);
        for (k = 1; k <= total; k++) {
            ml_status s;
            f.calls = 0; f.fail_at = k; f.live = 0;
            s = ml_mesh_create(m.data, m.size, &fa, &mesh);
            if (s != ML_ERR_OUT_OF_MEMORY || mesh != NULL) fails++;
            if (f.live != 0) leaks++;
        }
        CHECK_MSG(fails == 0 && leaks == 0, "%d of %u failed allocations not reported, %d leaked",
                  fails, (unsigned)total, leaks);
    }
    free(m.data); free(bad.data);
    anim_free(&a);
}

int main(void)
{
    test_modes();
    test_mismatch();
    test_two_decoders();
    test_damage_and_seek();
    test_create();
    SC_USE_ALL();
    TEST_MAIN_END("test_mesh_share");
}
