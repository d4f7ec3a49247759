/* Shared by the fuzz harnesses (fuzz/fuzz_*.c): small decoder limits, a counting
 * allocator that can fail at a chosen call, and decoding a buffer in pieces into a
 * list of frame digests so two decodes can be compared exactly.
 *
 * Every harness defines its entry point with FUZZ_ENTRY(name): LLVMFuzzerTestOneInput
 * for libFuzzer (and AFL++'s libFuzzer driver, or fuzz/standalone_main.c), or
 * fuzz_entry_<name> when FUZZ_REPLAY is defined, so tests/test_fuzz_replay.c can
 * include every harness in one program and run the corpora through them without a
 * fuzzing engine. Everything here is static: one translation unit may include
 * several harnesses. Invariant violations call abort(), which the fuzzer reports. */
#ifndef MESHLIFT_FUZZ_COMMON_H
#define MESHLIFT_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include "meshlift.h"

#ifdef FUZZ_REPLAY
#define FUZZ_ENTRY(name) int fuzz_entry_##name(const uint8_t *data, size_t size)
#else
#define FUZZ_ENTRY(name) int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
#endif

/* Limits of the harnesses' decoders: small, so hostile headers hit them fast. */
#define FUZZ_MAX_VERTICES 4096u
#define FUZZ_MAX_TRIANGLES 8192u
#define FUZZ_MAX_CHUNK (1u << 20)
#define FUZZ_MAX_FRAMES (1u << 16)
#define FUZZ_MAX_MEMORY (48u << 20)

#define FUZZ_CHECK(cond) do { if (!(cond)) { \
    fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #cond); abort(); } } while (0)

/* The input in a heap block of exactly its size, so ASan catches a read one past. */
static uint8_t *fuzz_copy(const uint8_t *data, size_t size)
{
    uint8_t *p = (uint8_t *)malloc(size ? size : 1);
    FUZZ_CHECK(p != NULL);
    if (size) memcpy(p, data, size);
    return p;
}

/* Rewrites the CRC of every whole chunk of buf to match its type and payload, so
 * mutations reach the chunk parsers instead of stopping at the CRC check (the
 * harnesses decode both the input as it is and this repaired copy). Returns
 * nonzero if a CRC changed. */
static int fuzz_fix_crcs(uint8_t *buf, size_t size)
{
    size_t pos = 8;
    int changed = 0;
    while (pos + 12 <= size) {
        uint32_t len = (uint32_t)buf[pos] | ((uint32_t)buf[pos + 1] << 8) | ((uint32_t)buf[pos + 2] << 16) |
                       ((uint32_t)buf[pos + 3] << 24);
        uLong c;
        uint8_t *q;
        if (len > size - pos - 12) break;
        c = crc32(crc32(0L, Z_NULL, 0), buf + pos + 4, (uInt)(4 + len));
        q = buf + pos + 8 + len;
        if (q[0] != (uint8_t)c || q[1] != (uint8_t)(c >> 8) || q[2] != (uint8_t)(c >> 16) || q[3] != (uint8_t)(c >> 24)) {
            q[0] = (uint8_t)c; q[1] = (uint8_t)(c >> 8); q[2] = (uint8_t)(c >> 16); q[3] = (uint8_t)(c >> 24);
            changed = 1;
        }
        pos += 12 + (size_t)len;
    }
    return changed;
}

/* Counting allocator: live bytes and blocks, peak, and an optional failure at the
 * fail_at-th call (1-based; 0 = never) or at every call from then on (sticky). */
typedef struct fuzz_alloc {
    size_t live, peak, blocks, calls, fail_at;
    int sticky, failed;
} fuzz_alloc;

static void *fuzz_alloc_fn(void *user, size_t n)
{
    fuzz_alloc *c = (fuzz_alloc *)user;
    size_t *p;
    c->calls++;
    if (c->fail_at && (c->calls == c->fail_at || (c->sticky && c->calls > c->fail_at))) {
        c->failed = 1;
        return NULL;
    }
    if (n > ((size_t)-1) - 16) return NULL;
    p = (size_t *)malloc(n + 16);
    if (!p) return NULL;
    p[0] = n;
    c->live += n;
    c->blocks++;
    if (c->live > c->peak) c->peak = c->live;
    return (char *)p + 16;
}

static void fuzz_free_fn(void *user, void *ptr)
{
    fuzz_alloc *c = (fuzz_alloc *)user;
    size_t *p;
    if (!ptr) return;
    p = (size_t *)(void *)((char *)ptr - 16);
    FUZZ_CHECK(c->blocks > 0 && c->live >= p[0]);
    c->live -= p[0];
    c->blocks--;
    free(p);
}

static void fuzz_decoder_config(ml_decoder_config *dc, fuzz_alloc *counter)
{
    ml_decoder_config_default(dc);
    dc->max_vertices = FUZZ_MAX_VERTICES;
    dc->max_triangles = FUZZ_MAX_TRIANGLES;
    dc->max_chunk_bytes = FUZZ_MAX_CHUNK;
    dc->max_frames = FUZZ_MAX_FRAMES;
    dc->max_memory_bytes = FUZZ_MAX_MEMORY;
    if (counter) {
        dc->allocator.alloc = fuzz_alloc_fn;
        dc->allocator.free = fuzz_free_fn;
        dc->allocator.user = counter;
    }
}

static uint64_t fuzz_hash(uint64_t h, const void *data, size_t n)
{
    const uint8_t *p = (const uint8_t *)data;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ull; }
    return h;
}

/* What one decode produced: a digest per frame, the final status, the error offset. */
typedef struct fuzz_result {
    uint64_t *digest;
    uint32_t frames, cap;
    ml_status status;
    uint64_t error_offset;
    int have_info;
    ml_stream_info info;
    int resilient;             /* indices may jump over frames lost to damage */
    uint32_t next_index;       /* the least index the next frame may have */
    uint32_t frames_lost, damages;
    int uses_mesh;             /* the connectivity came from dc->mesh */
} fuzz_result;

static void fuzz_result_free(fuzz_result *r) { free(r->digest); memset(r, 0, sizeof(*r)); }

/* Pulls every frame that is ready. Frame indices must be consecutive from 0.
 * as_float: pull floats (else grid integers). Returns the last pull status. */
static ml_status fuzz_pull_all(ml_decoder *d, fuzz_result *r, uint32_t V, int as_float,
                               int32_t *grid, float *xyz)
{
    for (;;) {
        uint32_t idx = 0xFFFFFFFFu;
        ml_status s = as_float ? ml_decoder_pull_frame(d, xyz, &idx) : ml_decoder_pull_frame_grid(d, grid, &idx);
        uint64_t h = 1469598103934665603ull;
        if (s != ML_OK) return s;
        if (r->resilient) FUZZ_CHECK(idx >= r->next_index);
        else FUZZ_CHECK(idx == r->frames);
        r->next_index = idx + 1;
        h = fuzz_hash(h, &idx, sizeof(idx));
        h = as_float ? fuzz_hash(h, xyz, (size_t)V * 3 * sizeof(float))
                     : fuzz_hash(h, grid, (size_t)V * 3 * sizeof(int32_t));
        if (r->frames == r->cap) {
            uint32_t cap = r->cap ? 2 * r->cap : 64;
            uint64_t *p = (uint64_t *)realloc(r->digest, (size_t)cap * sizeof(uint64_t));
            FUZZ_CHECK(p != NULL);
            r->digest = p;
            r->cap = cap;
        }
        r->digest[r->frames++] = h;
    }
}

/* Decodes buf[0..size) with config dc, pushing pieces whose sizes cycle through
 * pieces[0..npieces) (each piece 1..256 bytes; npieces 0: the whole buffer at once).
 * Checks the API's promises along the way (push takes fewer bytes only while frames
 * wait; statuses are consistent) and fills *r. */
static void fuzz_decode(const ml_decoder_config *dc, const uint8_t *buf, size_t size,
                        const uint8_t *pieces, size_t npieces, int as_float, fuzz_result *r)
{
    ml_decoder *d = NULL;
    ml_status s = ML_OK, ps;
    size_t pos = 0, pi = 0;
    uint32_t V = 0;
    int stalled = 0;
    int32_t *grid = NULL;
    float *xyz = NULL;
    memset(r, 0, sizeof(*r));
    r->resilient = dc->resilient;
    r->status = ml_decoder_create(dc, &d);
    if (r->status != ML_OK) { FUZZ_CHECK(d == NULL); return; }
    while (pos < size) {
        size_t want = size - pos, used = 0;
        if (npieces) {
            size_t p = (size_t)pieces[pi++ % npieces] + 1;
            if (p < want) want = p;
        }
        s = ml_decoder_push(d, buf + pos, want, &used);
        FUZZ_CHECK(used <= want);
        pos += used;
        if (s != ML_OK) break;
        if (!grid && ml_decoder_get_info(d, &r->info) == ML_OK) {
            r->have_info = 1;
            V = r->info.vertex_count;
            FUZZ_CHECK(V >= 1 && V <= dc->max_vertices);
            grid = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t));
            xyz = (float *)malloc((size_t)V * 3 * sizeof(float));
            FUZZ_CHECK(grid && xyz);
        }
        if (grid) {
            ps = fuzz_pull_all(d, r, V, as_float, grid, xyz);
            FUZZ_CHECK(ps == ML_NEED_INPUT || ps < 0 || ps == ML_END);
        }
        /* push leaves bytes only while frames wait: after pulling them all, the
         * next push takes at least one byte (or fails) */
        if (used == 0) {
            FUZZ_CHECK(grid != NULL);
            FUZZ_CHECK(++stalled < 2);
        } else {
            stalled = 0;
        }
    }
    if (s == ML_OK) s = ml_decoder_finish(d);
    else FUZZ_CHECK(ml_decoder_finish(d) == s);
    /* after finish, every frame the decoder can still give, then its final word */
    if (!grid && ml_decoder_get_info(d, &r->info) == ML_OK) {
        r->have_info = 1;
        V = r->info.vertex_count;
        grid = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t));
        xyz = (float *)malloc((size_t)V * 3 * sizeof(float));
        FUZZ_CHECK(grid && xyz);
    }
    if (grid) {
        ps = fuzz_pull_all(d, r, V, as_float, grid, xyz);
        if (s == ML_OK && r->resilient && ps < 0) s = ps;  /* held input decoded after finish */
        else if (s == ML_OK) FUZZ_CHECK(ps == ML_END);
        else FUZZ_CHECK(ps == s);
    }
    r->frames_lost = ml_decoder_frames_lost(d);
    r->damages = ml_decoder_damage_count(d);
    if (!r->resilient) FUZZ_CHECK(r->frames_lost == 0 && r->damages == 0);
    r->status = s;
    r->error_offset = ml_decoder_error_offset(d);
    FUZZ_CHECK(s == ML_OK || s < 0);
    FUZZ_CHECK(r->error_offset <= size);
    if (s == ML_OK) FUZZ_CHECK(pos == size);
    {   /* the triangles, when there, are in range */
        const uint32_t *tri;
        uint32_t nt, i;
        if (ml_decoder_get_triangles(d, &tri, &nt) == ML_OK)
            for (i = 0; i < 3 * nt; i++) FUZZ_CHECK(tri[i] < V);
    }
    r->uses_mesh = ml_decoder_uses_mesh(d);
    if (!dc->mesh) FUZZ_CHECK(!r->uses_mesh);
    {   /* a connectivity read has a name; a stream stopped for its mesh names it; a
         * mesh's own name is what a stream using it goes by, unless it only names it */
        ml_conn_info ci;
        ml_conn_name name;
        const ml_status ns = ml_decoder_get_conn_name(d, &name);
        FUZZ_CHECK(ns == ML_OK || ns == ML_NEED_INPUT);
        if (ml_decoder_get_connectivity(d, &ci) == ML_OK)
            FUZZ_CHECK(ns == ML_OK && !name.external == (ci.method != ML_CONN_METHOD_EXTERNAL));
        if (s == ML_ERR_NEED_MESH) FUZZ_CHECK(ns == ML_OK && name.external);
        if (r->uses_mesh) {
            ml_conn_name mn;
            FUZZ_CHECK(ml_mesh_get_name(dc->mesh, &mn) == ML_OK && ns == ML_OK &&
                       mn.payload_bytes == name.payload_bytes && mn.hash == name.hash);
        }
    }
    ml_decoder_destroy(d);
    free(grid);
    free(xyz);
}

#endif
