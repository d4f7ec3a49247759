#include "connectivity.h"

#include <string.h>
#include <zlib.h>
#include "bytes.h"

static void *z_alloc(void *opaque, uInt items, uInt size)
{
    return ml_alloc_array((const ml_allocator *)opaque, items, size);
}
static void z_free(void *opaque, void *p) { ml_free((const ml_allocator *)opaque, p); }

ml_status ml_conn_encode(const uint32_t *tri, uint32_t triangle_count, ml_buffer *out,
                         const ml_allocator *a)
{
    ml_buffer raw;
    z_stream zs;
    uint64_t i, n = 3 * (uint64_t)triangle_count;
    uint32_t prev = 0;
    size_t start;
    int zr;
    ml_buffer_init(&raw, a);
    for (i = 0; i < n; i++) {
        int64_t d = (int64_t)tri[i] - (int64_t)prev;
        uint32_t zz = (uint32_t)(d >= 0 ? 2 * d : -2 * d - 1);
        ml_buffer_append_varint(&raw, zz);
        prev = tri[i];
    }
    if (raw.failed || raw.size > 0xFFFFFFFFu) { ml_buffer_free(&raw); return ML_ERR_OUT_OF_MEMORY; }
    ml_buffer_append_u8(out, ML_CONN_TRIANGLE_LIST);
    ml_buffer_append_u32(out, (uint32_t)raw.size);
    memset(&zs, 0, sizeof(zs));
    zs.zalloc = z_alloc;
    zs.zfree = z_free;
    zs.opaque = (voidpf)a;
    if (deflateInit(&zs, 9) != Z_OK) { ml_buffer_free(&raw); return ML_ERR_OUT_OF_MEMORY; }
    start = out->size;
    if (!ml_buffer_reserve(out, deflateBound(&zs, (uLong)raw.size))) {
        deflateEnd(&zs); ml_buffer_free(&raw); return ML_ERR_OUT_OF_MEMORY;
    }
    zs.next_in = raw.data;
    zs.avail_in = (uInt)raw.size;
    zs.next_out = out->data + start;
    zs.avail_out = (uInt)(out->capacity - start);
    zr = deflate(&zs, Z_FINISH);
    out->size = start + (size_t)zs.total_out;
    deflateEnd(&zs);
    ml_buffer_free(&raw);
    return zr == Z_STREAM_END ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

ml_status ml_conn_decode(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                         uint32_t triangle_count, uint32_t *tri, const ml_allocator *a)
{
    ml_reader r;
    uint32_t raw_size, method, prev = 0;
    uint64_t i, n = 3 * (uint64_t)triangle_count;
    uint8_t *raw;
    z_stream zs;
    int zr;
    ml_status st = ML_OK;
    ml_reader_init(&r, payload, size);
    method = ml_read_u8(&r);
    raw_size = ml_read_u32(&r);
    if (r.failed) return ML_ERR_CORRUPT;
    if (method != ML_CONN_TRIANGLE_LIST) return ML_ERR_UNSUPPORTED;
    /* every index takes 1..5 bytes: reject sizes no valid list can have before
     * allocating anything */
    if (raw_size < n || raw_size > 5 * n) return ML_ERR_CORRUPT;
    raw = (uint8_t *)ml_alloc_array(a, raw_size, 1);
    if (!raw) return ML_ERR_OUT_OF_MEMORY;
    memset(&zs, 0, sizeof(zs));
    zs.zalloc = z_alloc;
    zs.zfree = z_free;
    zs.opaque = (voidpf)a;
    if (inflateInit(&zs) != Z_OK) { ml_free(a, raw); return ML_ERR_OUT_OF_MEMORY; }
    zs.next_in = (Bytef *)(payload + r.pos);
    zs.avail_in = (uInt)(size - r.pos);
    zs.next_out = raw;
    zs.avail_out = (uInt)raw_size;
    zr = inflate(&zs, Z_FINISH);
    if (zr == Z_MEM_ERROR) st = ML_ERR_OUT_OF_MEMORY;
    else if (zr != Z_STREAM_END || zs.total_out != raw_size || zs.avail_in != 0) st = ML_ERR_CORRUPT;
    inflateEnd(&zs);
    if (st == ML_OK) {
        ml_reader_init(&r, raw, raw_size);
        for (i = 0; i < n; i++) {
            uint32_t zz = ml_read_varint(&r);
            int64_t v = (int64_t)prev + ((zz & 1) ? -(int64_t)(zz >> 1) - 1 : (int64_t)(zz >> 1));
            if (r.failed || v < 0 || v >= (int64_t)vertex_count) { st = ML_ERR_CORRUPT; break; }
            tri[i] = prev = (uint32_t)v;
        }
        if (st == ML_OK && r.pos != raw_size) st = ML_ERR_CORRUPT;
    }
    ml_free(a, raw);
    return st;
}
