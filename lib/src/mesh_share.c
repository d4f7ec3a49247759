#include "mesh_share.h"

#include <string.h>
#include "bytes.h"
#include "chunk.h"
#include "connectivity.h"
#include "memory.h"

uint32_t ml_conn_rules(uint32_t format_version, uint32_t head_flags, const uint8_t *conn, uint32_t conn_size)
{
    if (format_version < 2) return 1;
    /* no permutation part: a traversal-order stream, or the triangle list */
    if ((head_flags & ML_HEAD_FLAG_TRAVERSAL) || conn_size == 0 || conn[0] != ML_CONN_VALENCE) return 2;
    if (format_version < 4) return 3;
    if (format_version < 7) return 4;
    /* version 9 added method 2 only: its method 1 is version 8's, which with flag
     * bit 1 clear is version 7's */
    if (format_version == 9) return head_flags & ML_HEAD_FLAG_TRIANGLES_CODED ? 8 : 7;
    return format_version;   /* 7, 8 (and any later one: its own until said otherwise) */
}

uint64_t ml_conn_hash(const uint8_t *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325u;   /* FNV-1a's offset basis and prime */
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 0x100000001b3u;
    }
    return h;
}

void ml_conn_external_payload(const uint8_t *conn, uint32_t conn_size, uint8_t out[ML_CONN_EXTERNAL_SIZE])
{
    const uint64_t h = ml_conn_hash(conn, conn_size);
    out[0] = ML_CONN_EXTERNAL;
    ml_put_u32(out + 1, conn_size);
    ml_put_u32(out + 5, (uint32_t)h);
    ml_put_u32(out + 9, (uint32_t)(h >> 32));
}

ml_conn_name ml_conn_external_name(const uint8_t *external)
{
    ml_conn_name name;
    name.payload_bytes = ml_get_u32(external + 1);
    name.hash = (uint64_t)ml_get_u32(external + 5) | ((uint64_t)ml_get_u32(external + 9) << 32);
    name.external = 1;
    return name;
}

int ml_mesh_matches_external(const ml_mesh *m, const ml_stream_info *info, uint32_t head_flags,
                             const ml_conn_name *named)
{
    /* the named payload decoded by this stream's rules must be the mesh's: its
     * rules are the mesh's payload's under this version and these flags */
    return m->conn_rules == ml_conn_rules(info->format_version, head_flags, m->conn, m->conn_size) &&
           m->vertex_count == info->vertex_count && m->triangle_count == info->triangle_count &&
           m->head_flags == head_flags && m->conn_size == named->payload_bytes && m->conn_hash == named->hash;
}

int ml_mesh_matches(const ml_mesh *m, const ml_stream_info *info, uint32_t head_flags,
                    const uint8_t *conn, uint32_t conn_size)
{
    return m->conn_rules == ml_conn_rules(info->format_version, head_flags, conn, conn_size) &&
           m->vertex_count == info->vertex_count &&
           m->triangle_count == info->triangle_count && m->head_flags == head_flags &&
           m->conn_size == conn_size && (conn_size == 0 || memcmp(m->conn, conn, conn_size) == 0);
}

/* The end of the stream's first CONN chunk by the chunk lengths (not checked here:
 * the decoder checks the bytes), or size when it is not within them. */
static size_t conn_end(const uint8_t *p, size_t size, size_t *payload_at, uint32_t *payload_size)
{
    uint64_t at = ML_SIGNATURE_SIZE;
    while (at + 8 <= size) {
        const uint32_t n = ml_get_u32(p + at);
        const uint64_t end = at + ML_CHUNK_OVERHEAD + n;
        if (memcmp(p + at + 4, "CONN", 4) == 0) {
            if (end > size) return size;
            *payload_at = (size_t)at + 8;
            *payload_size = n;
            return (size_t)end;
        }
        at = end;
    }
    return size;
}

ml_status ml_mesh_create(const void *data, size_t size, const ml_decoder_config *config, ml_mesh **out)
{
    const uint8_t *p = (const uint8_t *)data;
    ml_decoder_config c;
    ml_decoder *d = NULL;
    ml_mesh *m = NULL;
    ml_allocator base;
    ml_conn_info info;
    size_t used = 0, payload_at = 0, end;
    uint32_t payload_size = 0;
    ml_status s;
    if (out) *out = NULL;
    if (!out || (!data && size > 0)) return ML_ERR_INVALID_ARGUMENT;
    ml_decoder_config_default(&c);
    if (config) {
        /* the allocator and the limits; no callback, damage or mesh of its own */
        c.allocator = config->allocator;
        c.max_vertices = config->max_vertices;
        c.max_triangles = config->max_triangles;
        c.max_chunk_bytes = config->max_chunk_bytes;
        c.max_frames = config->max_frames;   /* HEAD's frame count is checked too */
        c.max_memory_bytes = config->max_memory_bytes;
    }
    if ((s = ml_decoder_create(&c, &d)) != ML_OK) return s;
    base = ml_allocator_resolve(&c.allocator);
    /* the bytes up to the end of CONN only: a whole stream's segments are not
     * decoded (the decoder's own limits still apply to what is read) */
    end = conn_end(p, size, &payload_at, &payload_size);
    s = end ? ml_decoder_push(d, p, end, &used) : ML_OK;
    if (s == ML_OK && ml_decoder_get_connectivity(d, &info) != ML_OK) s = ML_ERR_TRUNCATED;
    if (s == ML_OK && payload_at == 0) s = ML_ERR_CORRUPT;   /* cannot happen: CONN was read */
    if (s == ML_OK) {
        m = (ml_mesh *)ml_alloc_zeroed(&base, 1, sizeof(*m));
        s = m ? ML_OK : ML_ERR_OUT_OF_MEMORY;
    }
    if (s == ML_OK) {
        m->base = base;
        m->conn = (uint8_t *)ml_alloc_array(&base, payload_size, 1);
        s = m->conn ? ML_OK : ML_ERR_OUT_OF_MEMORY;
    }
    if (s == ML_OK) {
        if (payload_size) memcpy(m->conn, p + payload_at, payload_size);
        m->conn_size = payload_size;
        s = ml_decoder_give_mesh(d, m);
    }
    ml_decoder_destroy(d);
    if (s != ML_OK) {
        ml_mesh_destroy(m);
        return s;
    }
    *out = m;
    return ML_OK;
}

ml_status ml_mesh_get_name(const ml_mesh *m, ml_conn_name *name)
{
    if (!m || !name) return ML_ERR_INVALID_ARGUMENT;
    name->payload_bytes = m->conn_size;
    name->hash = m->conn_hash;
    name->external = 0;
    return ML_OK;
}

uint64_t ml_mesh_memory(const ml_mesh *m)
{
    return m ? m->meter.used + sizeof(*m) + m->conn_size : 0;
}

void ml_mesh_destroy(ml_mesh *m)
{
    ml_allocator blocks, base;
    if (!m) return;
    blocks = ml_mem_meter_allocator(&m->meter);
    ml_free(&blocks, m->triangles);
    ml_free(&blocks, m->from_coded);
    ml_adjacency_free(&m->adj, &blocks);
    ml_predict_plan_free(&m->layout, &blocks);
    base = m->base;
    ml_free(&base, m->conn);
    ml_free(&base, m);
}
