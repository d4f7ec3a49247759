/* Decoder limits against hostile streams (spec/format.md section 13): the config's
 * limits have finite defaults and keep the config's size; a stream beyond
 * max_vertices, max_triangles, max_chunk_bytes, max_frames or max_memory_bytes
 * fails with ML_ERR_LIMIT, and the decoder's peak memory (as its allocator sees it)
 * never passes max_memory_bytes, however the header lies; the work bound rejects a
 * GOPD whose n_g * (V + T) is out of proportion to its bytes, and the encoder pads
 * the streams of degenerate meshes so they still decode. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "stream_craft.h"

typedef struct counter { size_t cur, peak; } counter;
static void *count_alloc(void *u, size_t n)
{
    counter *c = (counter *)u;
    size_t *p = (size_t *)malloc(n + 16);
    if (!p) return NULL;
    p[0] = n; c->cur += n;
    if (c->cur > c->peak) c->peak = c->cur;
    return (char *)p + 16;
}
static void count_free(void *u, void *ptr)
{
    counter *c = (counter *)u;
    size_t *p;
    if (!ptr) return;
    p = (size_t *)(void *)((char *)ptr - 16);
    c->cur -= p[0];
    free(p);
}

/* Decodes s with config dc (allocator replaced by a counter), pulling frames as
 * they come; returns the final status, the frames and the peak bytes (and, when
 * reported is not NULL, ml_decoder_peak_memory at the end). */
static ml_status run_reporting(ml_decoder_config dc, const unsigned char *s, size_t n, uint32_t *frames,
                               size_t *peak, uint64_t *reported)
{
    counter c = { 0, 0 };
    ml_decoder *d;
    ml_status st = ML_OK, fs;
    size_t pos = 0;
    uint32_t got = 0;
    int32_t *f = NULL;
    ml_stream_info info;
    dc.allocator.alloc = count_alloc; dc.allocator.free = count_free; dc.allocator.user = &c;
    if ((st = ml_decoder_create(&dc, &d)) != ML_OK) { *frames = 0; *peak = c.peak; return st; }
    while (pos < n) {
        size_t used;
        st = ml_decoder_push(d, s + pos, n - pos, &used);
        pos += used;
        if (st != ML_OK) break;
        if (!f && ml_decoder_get_info(d, &info) == ML_OK) f = (int32_t *)malloc((size_t)info.vertex_count * 12);
        while (f && ml_decoder_pull_frame_grid(d, f, NULL) == ML_OK) got++;
    }
    fs = ml_decoder_finish(d);
    if (st == ML_OK) st = fs;
    while (f && ml_decoder_pull_frame_grid(d, f, NULL) == ML_OK) got++;
    if (reported) *reported = ml_decoder_peak_memory(d);
    ml_decoder_destroy(d);
    CHECK(c.cur == 0);
    free(f);
    *frames = got;
    *peak = c.peak;
    return st;
}

static ml_status run(ml_decoder_config dc, const unsigned char *s, size_t n, uint32_t *frames, size_t *peak)
{
    return run_reporting(dc, s, n, frames, peak, NULL);
}

/* ml_decoder_peak_memory is what the allocator saw at most, and exactly what
 * max_memory_bytes must allow for the stream: the same decode passes at that limit
 * and fails one byte below it (lifting and basis mode). */
static void test_peak_memory(void)
{
    int mode;
    CHECK(ml_decoder_peak_memory(NULL) == 0);
    for (mode = 0; mode < 2; mode++) {
        anim a;
        ml_encoder_config c;
        ml_decoder_config dc;
        mem_out m = { 0, 0, 0 };
        uint64_t reported = 0, again = 0;
        size_t peak = 0;
        uint32_t frames = 0;
        ml_status st;
        anim_make(&a, 30, 20, 64, 0.2);
        ml_encoder_config_default(&c);
        c.mode = mode ? ML_MODE_BASIS : ML_MODE_LIFTING;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        ml_decoder_config_default(&dc);
        st = run_reporting(dc, m.data, m.size, &frames, &peak, &reported);
        CHECK_MSG(st == ML_OK && frames == 64 && reported == peak, "mode %d: status %d, reported %llu, allocator %zu",
                  mode, (int)st, (unsigned long long)reported, peak);
        dc.max_memory_bytes = reported;
        st = run_reporting(dc, m.data, m.size, &frames, &peak, &again);
        CHECK_MSG(st == ML_OK && frames == 64 && again == reported, "mode %d at its peak: status %d", mode, (int)st);
        dc.max_memory_bytes = reported - 1;
        st = run(dc, m.data, m.size, &frames, &peak);
        CHECK_MSG(st == ML_ERR_LIMIT && peak < reported, "mode %d a byte below: status %d", mode, (int)st);
        free(m.data);
        anim_free(&a);
    }
}

static void test_config(void)
{
    ml_decoder_config dc;
    ml_decoder *d = NULL;
    /* the new fields (held_segments, mesh) came out of the reserved bytes and the
     * padding: same size, same ABI */
    CHECK(sizeof(ml_decoder_config) == (sizeof(void *) == 8 ? 120u : sizeof(ml_decoder_config)));
    ml_decoder_config_default(&dc);
    CHECK(dc.max_vertices == 1u << 22 && dc.max_triangles == 1u << 23 && dc.max_chunk_bytes == 1u << 28);
    CHECK(dc.max_frames == 0xFFFFFFFFu && dc.max_memory_bytes == (uint64_t)1 << 30);
    dc.max_memory_bytes = 64;   /* below the decoder's own state */
    CHECK(ml_decoder_create(&dc, &d) == ML_ERR_LIMIT && d == NULL);
    dc.max_memory_bytes = 0;    /* 0: the default */
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    ml_decoder_destroy(d);
    {
        /* the reserved bytes left must be zero (a later field's meaning) */
        size_t i;
        for (i = 0; i < sizeof(dc.reserved); i++) {
            ml_decoder_config_default(&dc);
            dc.reserved[i] = 1;
            d = (ml_decoder *)&dc;
            CHECK(ml_decoder_create(&dc, &d) == ML_ERR_INVALID_ARGUMENT && d == NULL);
        }
    }
    {
        /* the encoder's mesh came out of its reserved bytes: same size; the bytes
         * left on either side of it must be zero */
        ml_encoder_config ec;
        ml_encoder *e = NULL;
        const uint32_t tri[3] = { 0, 1, 2 };
        size_t i;
        CHECK(sizeof(ml_encoder_config) == (sizeof(void *) == 8 ? 176u : sizeof(ml_encoder_config)));
        for (i = 0; i < sizeof(ec.reserved) + sizeof(ec.reserved_end); i++) {
            ml_encoder_config_default(&ec);
            ec.write = NULL;
            ec.analysis_only = 1;
            if (i < sizeof(ec.reserved)) ec.reserved[i] = 1;
            else ec.reserved_end[i - sizeof(ec.reserved)] = 1;
            CHECK(ml_encoder_create(&ec, 3, tri, 1, &e) == ML_ERR_INVALID_ARGUMENT);
        }
        ml_encoder_config_default(&ec);
        ec.analysis_only = 1;
        CHECK(ml_encoder_create(&ec, 3, tri, 1, &e) == ML_OK);
        ml_encoder_destroy(e);
    }
}

/* A static one-vertex animation at the origin: every array is all zero, so its
 * GOPD chunks are a few bytes whatever V a header claims. */
static void degenerate(uint32_t levels, uint32_t K, uint32_t frames, sc_buf *out)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    uint32_t i;
    anim_make(&a, 1, 1, frames, 0.0);
    for (i = 0; i < 3 * frames; i++) a.xyz[i] = 0.0f;
    ml_encoder_config_default(&c);
    c.levels = levels; c.segment_gops = K; c.lossless = 1;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    out->data = m.data; out->size = m.size; out->cap = m.cap;
    anim_free(&a);
}

/* The stream s with HEAD's vertex and triangle counts replaced, CONN replaced by
 * `conn` (NULL: kept), every fill chunk dropped and, when pad, one fill chunk
 * before each GOPD as long as the work bound needs. */
static void rewrite(const sc_buf *s, uint32_t V, uint32_t T, const sc_buf *conn, int pad, sc_buf *out)
{
    sc_chunks *c = (sc_chunks *)malloc(sizeof(sc_chunks));
    size_t k;
    CHECK(sc_split(s->data, s->size, c));
    out->size = 0;
    sc_signature(out);
    for (k = 0; k < c->count; k++) {
        const unsigned char *p = s->data + c->at[k] + 8;
        if (strcmp(c->type[k], "HEAD") == 0) {
            unsigned char h[ML_HEAD_SIZE];
            memcpy(h, p, ML_HEAD_SIZE);
            ml_put_u32(h + 4, V);
            ml_put_u32(h + 8, T);
            sc_chunk(out, "HEAD", h, ML_HEAD_SIZE);
        } else if (strcmp(c->type[k], "CONN") == 0 && conn) {
            sc_chunk(out, "CONN", conn->data, conn->size);
        } else if (strcmp(c->type[k], "fill") == 0) {
            continue;
        } else {
            if (strcmp(c->type[k], "GOPD") == 0 && pad) {
                uint32_t ng = ml_get_u16(p + 6);
                uint64_t need = ((uint64_t)ng * ((uint64_t)V + T) + ML_WORK_PER_BYTE - 1) / ML_WORK_PER_BYTE;
                uint64_t have = (uint64_t)c->len[k] + ML_CHUNK_OVERHEAD;
                if (need > have) {
                    size_t fill = need - have > ML_CHUNK_OVERHEAD ? (size_t)(need - have - ML_CHUNK_OVERHEAD) : 0;
                    unsigned char *z = (unsigned char *)calloc(fill + 1, 1);
                    sc_chunk(out, "fill", z, fill);
                    free(z);
                }
            }
            sc_put(out, s->data + c->at[k], ML_CHUNK_OVERHEAD + c->len[k]);
        }
    }
    free(c);
}

static void test_memory_limit(void)
{
    const uint64_t limits[] = { 1u << 20, 8u << 20, 64u << 20 };
    sc_buf deg = { NULL, 0, 0 }, s = { NULL, 0, 0 };
    size_t li, peak;
    uint32_t frames;
    ml_status st;
    degenerate(8, 0, 300, &deg);
    for (li = 0; li < 3; li++) {
        ml_decoder_config dc;
        ml_decoder_config_default(&dc);
        dc.max_memory_bytes = limits[li];
        /* 1. four million vertices, 8 levels, all-zero GOPs (padded to the work
         *    bound): the transform window cannot be had */
        rewrite(&deg, 1u << 22, 0, NULL, 1, &s);
        st = run(dc, s.data, s.size, &frames, &peak);
        CHECK_MSG(st == ML_ERR_LIMIT && peak <= limits[li], "huge V: status %d peak %zu limit %llu",
                  (int)st, peak, (unsigned long long)limits[li]);
        /* 2. the same without the padding: refused by the work bound, before any
         *    allocation for the GOP (under the smaller limits the mesh's neighbour
         *    lists, 4 bytes a vertex, are already too much) */
        rewrite(&deg, 1u << 22, 0, NULL, 0, &s);
        st = run(dc, s.data, s.size, &frames, &peak);
        CHECK_MSG((limits[li] < (64u << 20) ? st == ML_ERR_LIMIT : st == ML_ERR_CORRUPT) && peak <= limits[li],
                  "unpadded: status %d peak %zu", (int)st, peak);
        /* 3. a CONN for eight million triangles that says its list inflates to
         *    120 MB: the triangle array and the inflate buffer are over the limit */
        {
            sc_buf conn = { NULL, 0, 0 };
            unsigned char z[64];
            uLongf zn = sizeof(z);
            CHECK(compress2(z, &zn, (const Bytef *)"\0\0\0", 3, 9) == Z_OK);
            sc_u8(&conn, 0);
            sc_u32(&conn, 15u * (1u << 23) / 3u);
            sc_put(&conn, z, zn);
            rewrite(&deg, 1u << 22, 1u << 23, &conn, 1, &s);
            st = run(dc, s.data, s.size, &frames, &peak);
            CHECK_MSG((st == ML_ERR_LIMIT || st == ML_ERR_CORRUPT) && peak <= limits[li],
                      "huge T: status %d peak %zu", (int)st, peak);
            sc_free(&conn);
        }
        /* 4. a chunk that says 2^27 bytes and brings 16 MB of them: its buffer
         *    grows only with the bytes, and stops at the limit */
        {
            size_t n = 16u << 20;
            unsigned char *big = (unsigned char *)calloc(n + 64, 1);
            sc_buf h = { NULL, 0, 0 };
            sc_chunks *c = (sc_chunks *)malloc(sizeof(sc_chunks));
            CHECK(sc_split(deg.data, deg.size, c));
            memcpy(big, deg.data, c->at[1]);                 /* signature and HEAD */
            ml_put_u32(big + c->at[1], 1u << 27);
            memcpy(big + c->at[1] + 4, "note", 4);
            st = run(dc, big, n, &frames, &peak);
            CHECK_MSG((limits[li] < n ? st == ML_ERR_LIMIT : st == ML_ERR_TRUNCATED) && peak <= limits[li],
                      "big chunk: status %d peak %zu", (int)st, peak);
            free(c); free(big); sc_free(&h);
        }
    }
    /* a real animation decodes under a modest limit, and fails cleanly under a tiny one */
    {
        anim a;
        ml_encoder_config c;
        ml_decoder_config dc;
        mem_out m = { 0, 0, 0 };
        anim_make(&a, 30, 20, 64, 0.2);
        ml_encoder_config_default(&c);
        c.segment_gops = 0;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        ml_decoder_config_default(&dc);
        dc.max_memory_bytes = 4u << 20;
        st = run(dc, m.data, m.size, &frames, &peak);
        CHECK_MSG(st == ML_OK && frames == 64 && peak <= dc.max_memory_bytes, "4 MB: status %d peak %zu", (int)st, peak);
        dc.max_memory_bytes = 64u << 10;
        st = run(dc, m.data, m.size, &frames, &peak);
        CHECK_MSG(st == ML_ERR_LIMIT && peak <= dc.max_memory_bytes, "64 KB: status %d peak %zu", (int)st, peak);
        free(m.data);
        anim_free(&a);
    }
    sc_free(&deg);
    sc_free(&s);
}

static void test_count_limits(void)
{
    anim a;
    ml_encoder_config c;
    ml_decoder_config dc;
    mem_out m = { 0, 0, 0 };
    uint32_t frames;
    size_t peak;
    anim_make(&a, 5, 4, 40, 0.3);
    ml_encoder_config_default(&c);
    c.segment_gops = 1;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    ml_decoder_config_default(&dc);
    dc.max_vertices = 19;
    CHECK(run(dc, m.data, m.size, &frames, &peak) == ML_ERR_LIMIT && frames == 0);
    ml_decoder_config_default(&dc);
    dc.max_triangles = 23;
    CHECK(run(dc, m.data, m.size, &frames, &peak) == ML_ERR_LIMIT && frames == 0);
    ml_decoder_config_default(&dc);
    dc.max_chunk_bytes = 40;
    CHECK(run(dc, m.data, m.size, &frames, &peak) == ML_ERR_LIMIT && frames == 0);
    /* frames: the GOPs' sum (HEAD says 0 here); every frame of the GOPs within
     * the limit is delivered first */
    ml_decoder_config_default(&dc);
    dc.max_frames = 39;
    CHECK(run(dc, m.data, m.size, &frames, &peak) == ML_ERR_LIMIT && frames == 32);
    dc.max_frames = 40;
    CHECK(run(dc, m.data, m.size, &frames, &peak) == ML_OK && frames == 40);
    free(m.data);
    m.data = NULL; m.size = m.cap = 0;
    /* ... and HEAD's frame_count, at once */
    c.frame_count = 40;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    dc.max_frames = 39;
    CHECK(run(dc, m.data, m.size, &frames, &peak) == ML_ERR_LIMIT && frames == 0);
    free(m.data);
    anim_free(&a);
}

static int saw_fill;
static void on_chunk(void *user, const char type[4], uint64_t offset, uint32_t size)
{
    (void)user; (void)offset; (void)size;
    if (memcmp(type, "fill", 4) == 0) saw_fill++;
}

/* The encoder pads degenerate streams to the work bound, and they decode. */
static void test_work_bound(void)
{
    anim a;
    ml_encoder_config c;
    ml_decoder_config dc;
    ml_decoder *d;
    mem_out m = { 0, 0, 0 };
    float *f;
    size_t pos = 0, used;
    uint32_t n = 0, i;
    sc_buf s = { NULL, 0, 0 }, src;
    anim_make(&a, 100, 100, 300, 0.0);
    for (i = 0; i < 3 * a.V * a.T; i++) a.xyz[i] = a.xyz[i % (3 * a.V)];   /* static */
    ml_encoder_config_default(&c);
    c.levels = 8; c.segment_gops = 0; c.quality = 5;
    c.triangle_list = 1;  /* the grid's row order, where the prediction leaves least */
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    ml_decoder_config_default(&dc);
    dc.on_chunk = on_chunk;
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    f = (float *)malloc((size_t)a.V * 12);
    while (pos < m.size) {
        CHECK(ml_decoder_push(d, m.data + pos, m.size - pos, &used) == ML_OK);
        pos += used;
        while (ml_decoder_pull_frame(d, f, NULL) == ML_OK) n++;
    }
    CHECK(ml_decoder_finish(d) == ML_OK && n == a.T);
    CHECK_MSG(saw_fill > 0, "a static 10000-vertex mesh at 8 levels needs padding");
    ml_decoder_destroy(d);
    /* without the fill chunks the first GOP breaks the bound */
    src.data = m.data; src.size = m.size; src.cap = m.cap;
    rewrite(&src, a.V, a.ntri, NULL, 0, &s);
    CHECK(decode_buf(s.data, s.size, 0, 0, NULL, NULL, 0, &n, a.V) == ML_ERR_CORRUPT);
    /* ordinary content never needs it */
    free(m.data);
    m.data = NULL; m.size = m.cap = 0;
    anim_free(&a);
    anim_make(&a, 20, 20, 64, 0.2);
    saw_fill = 0;
    c.levels = 4; c.quality = 50;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    CHECK(decode_buf(m.data, m.size, 0, 0, NULL, NULL, 0, &n, a.V) == ML_OK && n == a.T);
    free(f); free(m.data); sc_free(&s);
    anim_free(&a);
}

/* Decodes s in pieces of `piece` bytes (0: whole) under a memory limit. */
static ml_status run_pieces(const unsigned char *s, size_t n, size_t piece, uint64_t limit, uint64_t *offset,
                            uint32_t *frames, uint64_t *digest)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status st = ML_OK;
    size_t pos = 0;
    int32_t *g = NULL;
    ml_stream_info info;
    uint64_t h = 1469598103934665603ull;
    uint32_t k = 0;
    ml_decoder_config_default(&dc);
    dc.max_memory_bytes = limit;
    if (ml_decoder_create(&dc, &d) != ML_OK) return ML_ERR_INVALID_ARGUMENT;
    while (pos < n && st == ML_OK) {
        size_t used, want = piece && n - pos > piece ? piece : n - pos;
        st = ml_decoder_push(d, s + pos, want, &used);
        pos += used;
        if (!g && ml_decoder_get_info(d, &info) == ML_OK) g = (int32_t *)malloc((size_t)info.vertex_count * 12);
        while (g && ml_decoder_pull_frame_grid(d, g, NULL) == ML_OK) {
            size_t i;
            for (i = 0; i < (size_t)info.vertex_count * 3; i++) h = (h ^ (uint32_t)g[i]) * 1099511628211ull;
            k++;
        }
    }
    if (st == ML_OK) st = ml_decoder_finish(d);
    *offset = ml_decoder_error_offset(d);
    *frames = k;
    *digest = h;
    ml_decoder_destroy(d);
    free(g);
    return st;
}

/* However the input is split, a stream fails a memory limit the same way: same
 * status, same offset, same frames before it. (The chunk buffer once grew by
 * different steps when its bytes came in small pieces, so a limit near the
 * decoder's needs gave ML_ERR_LIMIT for one split and not for another.) */
static void test_limit_any_pieces(void)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    uint64_t limit;
    int same = 1, limited = 0;
    sc_buf s = { NULL, 0, 0 };
    sc_chunks *ch = (sc_chunks *)malloc(sizeof(sc_chunks));
    unsigned char *note = (unsigned char *)calloc(20000, 1);
    anim_make(&a, 12, 9, 40, 0.3);
    ml_encoder_config_default(&c);
    c.segment_gops = 2;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    /* a 20000-byte ancillary chunk after HEAD: the chunk buffer's growth is then
     * the decoder's peak */
    CHECK(sc_split(m.data, m.size, ch));
    sc_put(&s, m.data, ch->at[1]);
    sc_chunk(&s, "note", note, 20000);
    sc_put(&s, m.data + ch->at[1], m.size - ch->at[1]);
    free(m.data);
    m.data = s.data; m.size = s.size;
    free(ch);
    free(note);
    for (limit = 8192; limit < (1u << 19); limit = limit * 33 / 32) {
        uint64_t off[3], dig[3];
        uint32_t fr[3];
        ml_status st[3];
        const size_t pieces[3] = { 0, 1, 7 };
        int p;
        for (p = 0; p < 3; p++) st[p] = run_pieces(m.data, m.size, pieces[p], limit, &off[p], &fr[p], &dig[p]);
        if (st[0] == ML_ERR_LIMIT) limited++;
        for (p = 1; p < 3; p++)
            if (st[p] != st[0] || off[p] != off[0] || fr[p] != fr[0] || dig[p] != dig[0]) {
                same = 0;
                fprintf(stderr, "  limit %llu: whole %d at %llu (%u frames), pieces of %zu: %d at %llu (%u frames)\n",
                        (unsigned long long)limit, (int)st[0], (unsigned long long)off[0], fr[0], pieces[p],
                        (int)st[p], (unsigned long long)off[p], fr[p]);
            }
    }
    CHECK_MSG(same, "a memory limit fails a stream the same way whatever the pieces");
    CHECK(limited > 3);
    free(m.data);
    anim_free(&a);
}

/* Every allocation of a decode and of an encode, failed in turn: the call reports
 * ML_ERR_OUT_OF_MEMORY and nothing leaks. */
static void test_allocation_failures(void)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    size_t total = 0, dec_total = 0, k;
    int dec_ok = 1, enc_ok = 1;
    anim_make(&a, 5, 4, 37, 0.3);
    ml_encoder_config_default(&c);
    c.segment_gops = 2;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    for (k = 0;; k++) {
        failing f = { 0, k, 0 };
        ml_decoder_config dc;
        ml_status st;
        ml_decoder_config_default(&dc);
        dc.allocator.alloc = fail_alloc; dc.allocator.free = fail_free; dc.allocator.user = &f;
        {
            ml_decoder *d;
            size_t pos = 0, used;
            int32_t *g = (int32_t *)malloc((size_t)a.V * 12);
            st = ml_decoder_create(&dc, &d);
            if (st == ML_OK) {
                while (pos < m.size && st == ML_OK) {
                    st = ml_decoder_push(d, m.data + pos, m.size - pos, &used);
                    pos += used;
                    while (ml_decoder_pull_frame_grid(d, g, NULL) == ML_OK) {}
                }
                if (st == ML_OK) st = ml_decoder_finish(d);
                ml_decoder_destroy(d);
            }
            free(g);
        }
        if (k == 0) { CHECK(st == ML_OK); total = dec_total = f.calls; continue; }
        if (st != ML_ERR_OUT_OF_MEMORY || f.live != 0) {
            dec_ok = 0;
            fprintf(stderr, "  decoder allocation %zu of %zu failed: status %d, %zu blocks left\n", k, total, (int)st, f.live);
        }
        if (k == total) break;
    }
    CHECK_MSG(dec_ok, "every failed decoder allocation gives ML_ERR_OUT_OF_MEMORY and frees all");
    {
        int target;
        /* the default quality target, and a KG target (its error measurement too) */
        for (target = 0; target < 2; target++) {
            if (target == 1) { c.target = ML_TARGET_KG_ERROR; c.target_value = 0.5; }
            for (k = 0;; k++) {
                failing f = { 0, k, 0 };
                mem_out o = { 0, 0, 0 };
                ml_status st;
                c.allocator.alloc = fail_alloc; c.allocator.free = fail_free; c.allocator.user = &f;
                st = encode_anim(&a, c, &o);
                free(o.data);
                if (k == 0) { CHECK(st == ML_OK); total = f.calls; continue; }
                if (st != ML_ERR_OUT_OF_MEMORY || f.live != 0) {
                    enc_ok = 0;
                    fprintf(stderr, "  encoder allocation %zu of %zu failed: status %d, %zu blocks left\n", k, total, (int)st, f.live);
                }
                if (k == total) break;
            }
            fprintf(stderr, "  allocation failures: each of the encode's %zu calls (target %d)\n", total, (int)c.target);
        }
    }
    CHECK_MSG(enc_ok, "every failed encoder allocation gives ML_ERR_OUT_OF_MEMORY and frees all");
    fprintf(stderr, "  allocation failures: each of the decode's %zu calls\n", dec_total);
    free(m.data);
    anim_free(&a);
}

int main(void)
{
    SC_USE_ALL();
    test_peak_memory();
    test_config();
    test_memory_limit();
    test_count_limits();
    test_work_bound();
    test_allocation_failures();
    test_limit_any_pieces();
    TEST_MAIN_END("test_limits");
}
