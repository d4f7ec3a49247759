/* Building and taking apart meshlift streams byte by byte, for tests that need
 * streams no conforming encoder writes (hostile headers, broken rules) and for
 * tools/mkinvalid. Internal headers give the exact field layouts. */
#ifndef MESHLIFT_STREAM_CRAFT_H
#define MESHLIFT_STREAM_CRAFT_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#include "meshlift.h"
#include "bytes.h"
#include "chunk.h"
#include "header.h"

typedef struct sc_buf { unsigned char *data; size_t size, cap; } sc_buf;

static void sc_put(sc_buf *b, const void *p, size_t n)
{
    if (b->size + n > b->cap) {
        size_t cap = b->cap ? b->cap : 1024;
        while (cap < b->size + n) cap *= 2;
        b->data = (unsigned char *)realloc(b->data, cap);
        if (!b->data) abort();
        b->cap = cap;
    }
    if (n) memcpy(b->data + b->size, p, n);
    b->size += n;
}
static void sc_u8(sc_buf *b, uint32_t v) { unsigned char c = (unsigned char)v; sc_put(b, &c, 1); }
static void sc_u16(sc_buf *b, uint32_t v) { unsigned char t[2]; ml_put_u16(t, v); sc_put(b, t, 2); }
static void sc_u32(sc_buf *b, uint32_t v) { unsigned char t[4]; ml_put_u32(t, v); sc_put(b, t, 4); }
static void sc_varint(sc_buf *b, uint32_t v) { unsigned char t[5]; sc_put(b, t, ml_put_varint(t, v)); }
static void sc_free(sc_buf *b) { free(b->data); b->data = NULL; b->size = b->cap = 0; }

static void sc_signature(sc_buf *b) { sc_put(b, ml_signature, ML_SIGNATURE_SIZE); }

/* A chunk with its CRC (crc_xor != 0 damages it). */
static void sc_chunk_x(sc_buf *b, const char *type, const void *payload, size_t n, uint32_t crc_xor)
{
    uLong c = crc32(0L, Z_NULL, 0);
    c = crc32(c, (const Bytef *)type, 4);
    if (n) c = crc32(c, (const Bytef *)payload, (uInt)n);
    sc_u32(b, (uint32_t)n);
    sc_put(b, type, 4);
    sc_put(b, payload, n);
    sc_u32(b, (uint32_t)c ^ crc_xor);
}
static void sc_chunk(sc_buf *b, const char *type, const void *payload, size_t n) { sc_chunk_x(b, type, payload, n, 0); }

/* A HEAD payload from the fields (format version 2 unless info says otherwise). */
static void sc_head_info(ml_stream_info *info, uint32_t V, uint32_t T, uint32_t levels, uint32_t K)
{
    memset(info, 0, sizeof(*info));
    info->format_version = ML_FORMAT_VERSION;
    info->vertex_count = V;
    info->triangle_count = T;
    info->fps_num = 30;
    info->fps_den = 1;
    info->filter = ML_FILTER_4_2;
    info->levels = levels;
    info->segment_gops = K;
    info->grid_bits = 16;
    info->grid_step = 1.0f / 65534.0f;
}
static void sc_head(sc_buf *b, const ml_stream_info *info)
{
    uint8_t p[ML_HEAD_SIZE];
    ml_header_pack(info, p);
    sc_chunk(b, "HEAD", p, ML_HEAD_SIZE);
}

/* A CONN payload (method 0) for 3T indices, deflated. */
static void sc_conn_payload(sc_buf *out, const uint32_t *idx, uint32_t T)
{
    sc_buf raw = { NULL, 0, 0 };
    uint32_t i, prev = 0;
    uLongf zn;
    unsigned char *z;
    for (i = 0; i < 3 * T; i++) {
        int64_t d = (int64_t)idx[i] - (int64_t)prev;
        sc_varint(&raw, (uint32_t)(d >= 0 ? 2 * d : -2 * d - 1));
        prev = idx[i];
    }
    zn = compressBound((uLong)raw.size) + 16;
    z = (unsigned char *)malloc(zn);
    if (!z || compress2(z, &zn, raw.data ? raw.data : (const Bytef *)"", (uLong)raw.size, 9) != Z_OK) abort();
    sc_u8(out, 0);
    sc_u32(out, (uint32_t)raw.size);
    sc_put(out, z, zn);
    free(z);
    sc_free(&raw);
}
static void sc_conn(sc_buf *b, const uint32_t *idx, uint32_t T)
{
    sc_buf p = { NULL, 0, 0 };
    sc_conn_payload(&p, idx, T);
    sc_chunk(b, "CONN", p.data, p.size);
    sc_free(&p);
}

/* The chunks of a stream: offsets of each chunk's start (after the signature). */
typedef struct sc_chunks { size_t count, at[4096]; uint32_t len[4096]; char type[4096][5]; } sc_chunks;
static int sc_split(const unsigned char *s, size_t n, sc_chunks *c)
{
    size_t pos = ML_SIGNATURE_SIZE;
    c->count = 0;
    if (n < ML_SIGNATURE_SIZE) return 0;
    while (pos + ML_CHUNK_OVERHEAD <= n && c->count < 4096) {
        uint32_t len = ml_get_u32(s + pos);
        c->at[c->count] = pos;
        c->len[c->count] = len;
        memcpy(c->type[c->count], s + pos + 4, 4);
        c->type[c->count][4] = 0;
        c->count++;
        pos += ML_CHUNK_OVERHEAD + (size_t)len;
    }
    return pos == n;
}

/* The CRC of the chunk starting at `chunk` (its length field) made again after its
 * payload was edited in place. */
static void sc_fix_crc(unsigned char *chunk)
{
    const uint32_t len = ml_get_u32(chunk);
    ml_put_u32(chunk + 8 + len, (uint32_t)crc32(0L, chunk + 4, len + 4));
}

/* For users that need only some of the helpers (no unused-function warnings). */
#define SC_USE_ALL() ((void)sc_u8, (void)sc_u16, (void)sc_u32, (void)sc_varint, (void)sc_free, \
    (void)sc_signature, (void)sc_chunk_x, (void)sc_chunk, (void)sc_head_info, (void)sc_head, \
    (void)sc_conn_payload, (void)sc_conn, (void)sc_split, (void)sc_fix_crc)

#endif
