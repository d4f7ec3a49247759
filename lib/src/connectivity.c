#include "connectivity.h"

#include <string.h>
#include <zlib.h>
#include "bytes.h"
#include "conn_mesh.h"
#include "conn_perm.h"
#include "range_coder.h"

/* ------------------------------------------------------------------ method 0 */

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

static ml_status list_decode(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                             uint32_t triangle_count, uint32_t *tri, const ml_allocator *a)
{
    ml_reader r;
    uint32_t raw_size, prev = 0;
    uint64_t i, n = 3 * (uint64_t)triangle_count;
    uint8_t *raw;
    z_stream zs;
    int zr;
    ml_status st = ML_OK;
    ml_reader_init(&r, payload, size);
    ml_read_u8(&r);
    raw_size = ml_read_u32(&r);
    if (r.failed) return ML_ERR_CORRUPT;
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

/* ------------------------------------------------------------------ method 1 */

void ml_conn_coded_free(ml_conn_coded *res, const ml_allocator *a)
{
    ml_free(a, res->order);
    ml_free(a, res->tri);
    res->order = res->tri = NULL;
}

void ml_conn_decoded_free(ml_conn_decoded *res, const ml_allocator *a)
{
    ml_free(a, res->perm);
    ml_free(a, res->coded_tri);
    res->perm = res->coded_tri = NULL;
    if (res->have_earlier) ml_adjacency_free(&res->earlier, a);
    res->have_earlier = 0;
}

void ml_conn_describe(ml_conn_info *info, uint32_t method, uint32_t head_flags, uint32_t payload_bytes,
                      uint32_t permutation_bytes)
{
    const int valence = method == ML_CONN_VALENCE;
    info->method = valence ? ML_CONN_METHOD_VALENCE : ML_CONN_METHOD_TRIANGLE_LIST;
    info->traversal_order = valence && (head_flags & ML_HEAD_FLAG_TRAVERSAL) != 0;
    info->triangles_reordered = valence && (head_flags & (ML_HEAD_FLAG_TRAVERSAL | ML_HEAD_FLAG_TRIANGLES_CODED)) != 0;
    info->has_permutation = valence && !info->traversal_order;
    info->payload_bytes = payload_bytes;
    info->permutation_bytes = permutation_bytes;
}

/* A range-coded part must start with the encoder's zero byte and be read exactly. */
static int part_start(ml_range_decoder *d, const uint8_t *p, size_t n)
{
    if (n < 1 || p[0] != 0) return 0;
    ml_rdec_init(d, p, n);
    return 1;
}
static int part_end(const ml_range_decoder *d) { return d->pos == d->size && d->overrun == 0; }

/* Method 1 of the mesh, or ML_ERR_UNSUPPORTED when the valence coder cannot take
 * it (res->verdict says why) or its output fails the encoder's own check. */
static ml_status valence_encode(const uint32_t *tri, uint32_t T, uint32_t V, int reorder, uint32_t version,
                                int vertex_model, ml_buffer *out, ml_conn_coded *res, const ml_allocator *a)
{
    ml_hmesh m;
    ml_hmesh_verdict verdict;
    ml_buffer conn, perm_part;
    ml_range_encoder e;
    ml_range_decoder d;
    uint32_t *tri_he = NULL, *check = NULL, *perm = NULL, *perm2 = NULL, k, c, used;
    ml_status st;
    ml_buffer_init(&conn, a);
    ml_buffer_init(&perm_part, a);
    if ((st = ml_hmesh_build(&m, tri, T, V, &verdict, a)) != ML_OK) return st;
    if (verdict != ML_HMESH_OK) { res->verdict = (int)verdict; return ML_ERR_UNSUPPORTED; }
    res->order = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    res->tri = (uint32_t *)ml_alloc_array(a, 3 * (size_t)T, sizeof(uint32_t));
    tri_he = (uint32_t *)ml_alloc_array(a, T, sizeof(uint32_t));
    check = (uint32_t *)ml_alloc_array(a, 3 * (size_t)T, sizeof(uint32_t));
    if (!res->order || !res->tri || !tri_he || !check) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
    ml_renc_init(&e, &conn);
    if ((st = ml_valence_encode(&m, &e, res->order, tri_he, &res->stats, a)) != ML_OK) goto done;
    ml_renc_flush(&e);
    if (conn.failed) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
    for (k = 0; k < T; k++)
        for (c = 0; c < 3; c++)
            res->tri[3 * k + c] = res->order[tri[tri_he[k] - tri_he[k] % 3 + (tri_he[k] % 3 + c) % 3]];
    /* the encoder's own check: the part decodes to what it should */
    if (!part_start(&d, conn.data, conn.size)) { st = ML_ERR_UNSUPPORTED; goto done; }
    st = ml_valence_decode(&d, V, T, check, &used, a);
    if (st == ML_OK && (!part_end(&d) || memcmp(check, res->tri, 3 * (size_t)T * sizeof(uint32_t)) != 0))
        st = ML_ERR_UNSUPPORTED;
    if (st != ML_OK) { if (st == ML_ERR_CORRUPT) st = ML_ERR_UNSUPPORTED; goto done; }
    if (reorder != ML_REORDER_ALL) {
        perm = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
        perm2 = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
        if (!perm || !perm2) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
        for (k = 0; k < V; k++) perm[res->order[k]] = k;
        ml_renc_init(&e, &perm_part);
        if ((st = ml_perm_encode(&e, V, T, res->tri, perm, tri, tri_he, version, vertex_model,
                                 reorder != ML_REORDER_TRIANGLES, a)) != ML_OK)
            goto done;
        ml_renc_flush(&e);
        if (perm_part.failed) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
        if (!part_start(&d, perm_part.data, perm_part.size)) { st = ML_ERR_UNSUPPORTED; goto done; }
        st = ml_perm_decode(&d, V, T, res->tri, perm2, check, version, reorder != ML_REORDER_TRIANGLES, NULL, NULL,
                            a);
        if (st == ML_OK && (!part_end(&d) || memcmp(perm, perm2, (size_t)V * sizeof(uint32_t)) != 0))
            st = ML_ERR_UNSUPPORTED;
        /* the triangles as given, or (vertex part only) the coded ones renumbered */
        for (k = 0; st == ML_OK && k < T; k++)
            for (c = 0; c < 3; c++)
                if (check[3 * k + c] != (reorder == ML_REORDER_TRIANGLES ? perm[res->tri[3 * k + c]] : tri[3 * k + c]))
                    st = ML_ERR_UNSUPPORTED;
        if (st != ML_OK) { if (st == ML_ERR_CORRUPT) st = ML_ERR_UNSUPPORTED; goto done; }
    }
    if (conn.size > 0xFFFFFFF0u || perm_part.size > 0xFFFFFFF0u - conn.size) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
    ml_buffer_append_u8(out, ML_CONN_VALENCE);
    ml_buffer_append_varint(out, (uint32_t)conn.size);
    ml_buffer_append(out, conn.data, conn.size);
    ml_buffer_append(out, perm_part.data, perm_part.size);
    if (out->failed) { st = ML_ERR_OUT_OF_MEMORY; goto done; }
    res->method = ML_CONN_VALENCE;
    res->head_flags = reorder == ML_REORDER_ALL ? ML_HEAD_FLAG_TRAVERSAL
                    : reorder == ML_REORDER_TRIANGLES ? ML_HEAD_FLAG_TRIANGLES_CODED : 0;
    res->perm_bytes = (uint32_t)perm_part.size;
done:
    ml_hmesh_free(&m, a);
    ml_buffer_free(&conn);
    ml_buffer_free(&perm_part);
    ml_free(a, tri_he);
    ml_free(a, check);
    ml_free(a, perm);
    ml_free(a, perm2);
    if (st != ML_OK) ml_conn_coded_free(res, a);
    return st;
}

ml_status ml_conn_encode_mesh(const uint32_t *tri, uint32_t triangle_count, uint32_t vertex_count,
                              int force_list, int reorder, ml_buffer *out, ml_conn_coded *res,
                              const ml_allocator *a)
{
    return ml_conn_encode_mesh_version(tri, triangle_count, vertex_count, force_list, reorder, ML_FORMAT_VERSION,
                                       -1, out, res, a);
}

ml_status ml_conn_encode_mesh_version(const uint32_t *tri, uint32_t triangle_count, uint32_t vertex_count,
                                      int force_list, int reorder, uint32_t version, int vertex_model,
                                      ml_buffer *out, ml_conn_coded *res, const ml_allocator *a)
{
    ml_status st;
    size_t start = out->size;
    memset(res, 0, sizeof(*res));
    /* (a mesh without triangles has nothing for the valence coder) */
    if (!force_list && triangle_count > 0) {
        st = valence_encode(tri, triangle_count, vertex_count, reorder, version, vertex_model, out, res, a);
        if (st != ML_ERR_UNSUPPORTED) return st;
        out->size = start;
        memset(&res->stats, 0, sizeof(res->stats));
    }
    res->method = ML_CONN_TRIANGLE_LIST;
    return ml_conn_encode(tri, triangle_count, out, a);
}

static ml_status valence_decode(const uint8_t *payload, uint32_t size, uint32_t V, uint32_t T,
                                uint32_t head_flags, uint32_t version, uint32_t *tri, ml_conn_decoded *res,
                                const ml_allocator *a)
{
    ml_reader r;
    ml_range_decoder d;
    uint32_t conn_size, used;
    const uint8_t *rest;
    size_t rest_size;
    ml_status st;
    ml_reader_init(&r, payload, size);
    ml_read_u8(&r);
    conn_size = ml_read_varint(&r);
    if (r.failed || conn_size > size - r.pos) return ML_ERR_CORRUPT;
    rest = payload + r.pos + conn_size;
    rest_size = size - r.pos - conn_size;
    if (!part_start(&d, payload + r.pos, conn_size)) return ML_ERR_CORRUPT;
    if (head_flags & ML_HEAD_FLAG_TRAVERSAL) {
        if (rest_size != 0) return ML_ERR_CORRUPT;
        st = ml_valence_decode(&d, V, T, tri, &used, a);
        if (st == ML_OK && !part_end(&d)) st = ML_ERR_CORRUPT;
        return st;
    }
    res->coded_tri = (uint32_t *)ml_alloc_array(a, 3 * (size_t)T, sizeof(uint32_t));
    res->perm = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    if (!res->coded_tri || !res->perm) return ML_ERR_OUT_OF_MEMORY;
    st = ml_valence_decode(&d, V, T, res->coded_tri, &used, a);
    if (st == ML_OK && !part_end(&d)) st = ML_ERR_CORRUPT;
    if (st != ML_OK) return st;
    if (!part_start(&d, rest, rest_size)) return ML_ERR_CORRUPT;
    st = ml_perm_decode(&d, V, T, res->coded_tri, res->perm, tri, version, !(head_flags & ML_HEAD_FLAG_TRIANGLES_CODED),
                        &res->earlier, &res->have_earlier, a);
    if (st == ML_OK && !part_end(&d)) st = ML_ERR_CORRUPT;
    res->perm_bytes = (uint32_t)rest_size;
    return st;
}

ml_status ml_conn_decode_full(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                              uint32_t triangle_count, uint32_t head_flags, uint32_t *tri,
                              ml_conn_decoded *res, const ml_allocator *a)
{
    return ml_conn_decode_version(payload, size, vertex_count, triangle_count, head_flags, ML_FORMAT_VERSION,
                                  tri, res, a);
}

ml_status ml_conn_decode_version(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                                 uint32_t triangle_count, uint32_t head_flags, uint32_t version, uint32_t *tri,
                                 ml_conn_decoded *res, const ml_allocator *a)
{
    ml_status st;
    memset(res, 0, sizeof(*res));
    if (size < 1) return ML_ERR_CORRUPT;
    res->method = payload[0];
    if (payload[0] == ML_CONN_TRIANGLE_LIST) {
        if (head_flags & (ML_HEAD_FLAG_TRAVERSAL | ML_HEAD_FLAG_TRIANGLES_CODED)) return ML_ERR_CORRUPT;
        return list_decode(payload, size, vertex_count, triangle_count, tri, a);
    }
    if (payload[0] != ML_CONN_VALENCE) return ML_ERR_UNSUPPORTED;
    st = valence_decode(payload, size, vertex_count, triangle_count, head_flags, version, tri, res, a);
    if (st != ML_OK) ml_conn_decoded_free(res, a);
    return st;
}

ml_status ml_conn_decode(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                         uint32_t triangle_count, uint32_t *tri, const ml_allocator *a)
{
    ml_conn_decoded res;
    ml_status st = ml_conn_decode_full(payload, size, vertex_count, triangle_count, 0, tri, &res, a);
    ml_conn_decoded_free(&res, a);
    return st;
}

ml_status ml_encoder_vertex_order(uint32_t vertex_count, const uint32_t *triangles, uint32_t triangle_count,
                                  int triangle_list, const ml_allocator *allocator, uint32_t *order)
{
    ml_allocator a;
    ml_buffer scratch;
    ml_conn_coded res;
    ml_status st;
    uint64_t i;
    if (!order || vertex_count == 0 || (triangle_count && !triangles)) return ML_ERR_INVALID_ARGUMENT;
    if (allocator && (allocator->alloc == NULL) != (allocator->free == NULL)) return ML_ERR_INVALID_ARGUMENT;
    for (i = 0; i < 3 * (uint64_t)triangle_count; i++)
        if (triangles[i] >= vertex_count) return ML_ERR_INVALID_ARGUMENT;
    a = ml_allocator_resolve(allocator);
    ml_buffer_init(&scratch, &a);
    st = ml_conn_encode_mesh(triangles, triangle_count, vertex_count, triangle_list != 0, 1, &scratch, &res, &a);
    if (st == ML_OK) {
        for (i = 0; i < vertex_count; i++) order[i] = res.order ? res.order[i] : (uint32_t)i;
        ml_conn_coded_free(&res, &a);
    }
    ml_buffer_free(&scratch);
    return st;
}
