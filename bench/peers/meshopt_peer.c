/* meshopt_peer: meshoptimizer's vertex codec as glTF's EXT_meshopt_compression uses
 * it, on positions quantized to 7..16 bits over the sequence's bounding box.
 *
 * The mesh is prepared the way gltfpack prepares it: triangles reordered for the
 * vertex cache, vertices reordered for fetch locality (this order is what makes the
 * vertex codec's byte deltas small), the index buffer coded once with
 * meshopt_encodeIndexBuffer. Vertices are 4 x uint16 (x, y, z, 0): the codec needs a
 * stride that is a multiple of 4. Four variants, every byte counted:
 *   meshopt-frame       each frame's vertex buffer coded on its own
 *   meshopt-delta       frame 0, then frame-to-frame deltas (mod 2^16, zigzagged)
 *   ...+zstd            the whole stream (index buffer and all frames) through zstd -19
 * Decoding (timed) runs ZSTD_decompress, meshopt_decodeIndexBuffer and
 * meshopt_decodeVertexBuffer per frame, integrates deltas and dequantizes to float32
 * xyz in the codec's vertex order; the harness puts the vertices back in the original
 * order afterwards, untimed, to measure the error (a renderer would use the
 * reordered buffers with the decoded index buffer as they are).
 * meshoptimizer 0.18 writes vertex codec version 0 only, so no version is set. */
#include <meshoptimizer.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "compress.h"
#include "delta_layout.h"
#include "peer_common.h"
#include "quant.h"

typedef struct prep {
    uint32_t *remap;     /* original vertex -> codec order */
    uint32_t *idx;       /* triangles in codec order, 3 * T */
} prep;

static void prepare(const peer_seq *s, prep *p)
{
    size_t n = (size_t)s->T * 3, used;
    uint32_t i, next;
    p->idx = (uint32_t *)malloc(n * sizeof(uint32_t) + 4);
    p->remap = (uint32_t *)malloc((size_t)s->V * sizeof(uint32_t));
    meshopt_optimizeVertexCache(p->idx, s->tri, n, s->V);
    used = meshopt_optimizeVertexFetchRemap(p->remap, p->idx, n, s->V);
    /* vertices no triangle uses still belong to the animation: keep them, at the end */
    next = (uint32_t)used;
    for (i = 0; i < s->V; i++)
        if (p->remap[i] == ~0u) p->remap[i] = next++;
    meshopt_remapIndexBuffer(p->idx, p->idx, n, p->remap);
}

/* The index codec keeps the triangle order but may rotate a triangle's corners
 * (same orientation), so compare up to rotation. */
static int same_triangles(const uint32_t *a, const uint32_t *b, uint32_t T)
{
    uint32_t t;
    for (t = 0; t < T; t++, a += 3, b += 3) {
        int r, ok = 0;
        for (r = 0; r < 3 && !ok; r++)
            ok = a[0] == b[r] && a[1] == b[(r + 1) % 3] && a[2] == b[(r + 2) % 3];
        if (!ok) return 0;
    }
    return 1;
}

/* The stream: [u32 index bytes][index buffer] then per frame [u32 bytes][vertex
 * buffer]; with zstd, all of it compressed as one block. */
typedef struct stream { unsigned char *data; size_t size, raw_size, index_size; } stream;

static void put32(unsigned char *p, uint32_t v) { p[0] = (unsigned char)v; p[1] = (unsigned char)(v >> 8); p[2] = (unsigned char)(v >> 16); p[3] = (unsigned char)(v >> 24); }
static uint32_t get32(const unsigned char *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24; }

static int encode(const peer_args *a, const peer_seq *s, const prep *p, const quant *q, int delta, int zstd,
                  uint16_t *grid, uint16_t *verts, stream *out)
{
    size_t n = (size_t)s->T * 3, vb = meshopt_encodeVertexBufferBound(s->V, 8);
    size_t ib = meshopt_encodeIndexBufferBound(n, s->V), cap = 4 + ib + (size_t)s->F * (4 + vb), pos = 0, k;
    unsigned char *raw = (unsigned char *)malloc(cap);
    uint32_t t, i;
    if (!raw) return -1;
    quant_points(q, s->xyz, (size_t)s->V * s->F, grid);
    k = meshopt_encodeIndexBuffer(raw + 4, ib, p->idx, n);
    put32(raw, (uint32_t)k);
    out->index_size = k;
    pos = 4 + k;
    for (t = 0; t < s->F; t++) {
        const uint16_t *cur = grid + (size_t)t * s->V * 3, *prev = cur - (size_t)s->V * 3;
        for (i = 0; i < s->V; i++) {
            uint16_t *v = verts + 4 * (size_t)p->remap[i];
            int c;
            for (c = 0; c < 3; c++)
                v[c] = delta && t ? zigzag16((uint16_t)(cur[3 * i + c] - prev[3 * i + c])) : cur[3 * i + c];
            v[3] = 0;
        }
        k = meshopt_encodeVertexBuffer(raw + pos + 4, vb, verts, s->V, 8);
        if (!k) { free(raw); return -1; }
        if (t == 0 && !delta && !zstd) { /* frame 0's vertices, raw and coded, for checks */
            char name[64];
            snprintf(name, sizeof name, "bits%d-frame0.u16x4", q->bits);
            peer_dump(a, name, verts, (size_t)s->V * 8);
            snprintf(name, sizeof name, "bits%d-frame0.meshopt", q->bits);
            peer_dump(a, name, raw + pos + 4, k);
        }
        put32(raw + pos, (uint32_t)k);
        pos += 4 + k;
    }
    out->raw_size = pos;
    if (!zstd) { out->data = raw; out->size = pos; return 0; }
    k = comp_compress(COMP_ZSTD, raw, pos, &out->data, &out->size);
    free(raw);
    return (int)k;
}

/* dec receives float xyz in codec order; acc (V * 3) holds the running grid
 * coordinates while deltas are integrated. */
static int decode(const peer_seq *s, const quant *q, int delta, int zstd, const stream *st,
                  unsigned char *scratch, uint32_t *idx, uint16_t *verts, uint16_t *acc, float *dec)
{
    const unsigned char *raw = st->data;
    size_t pos, k, n = (size_t)s->T * 3;
    uint32_t t, i;
    if (zstd) {
        if (comp_decompress(COMP_ZSTD, st->data, st->size, scratch, st->raw_size) != 0) return -1;
        raw = scratch;
    }
    k = get32(raw);
    if (meshopt_decodeIndexBuffer(idx, n, 4, raw + 4, k) != 0) return -1;
    pos = 4 + k;
    for (t = 0; t < s->F; t++) {
        float *out = dec + (size_t)t * s->V * 3;
        k = get32(raw + pos);
        if (meshopt_decodeVertexBuffer(verts, s->V, 8, raw + pos + 4, k) != 0) return -1;
        pos += 4 + k;
        for (i = 0; i < s->V; i++) {
            const uint16_t *v = verts + 4 * (size_t)i;
            uint16_t *a = acc + 3 * (size_t)i;
            int c;
            for (c = 0; c < 3; c++) {
                a[c] = delta && t ? (uint16_t)(a[c] + unzigzag16(v[c])) : v[c];
                out[3 * i + c] = quant_value(q, c, a[c]);
            }
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    peer_args a;
    peer_seq s;
    prep p;
    size_t n;
    uint16_t *grid, *verts, *acc;
    uint32_t *idx;
    unsigned char *scratch;
    float *dec, *orig_order;
    int bits, mode;

    if (peer_parse_args(argc, argv, &a, "meshopt_peer") != 0) return 2;
    peer_load(&a, &s);
    n = (size_t)s.V * s.F;
    prepare(&s, &p);
    grid = (uint16_t *)malloc(n * 3 * sizeof(uint16_t));
    verts = (uint16_t *)malloc((size_t)s.V * 4 * sizeof(uint16_t));
    acc = (uint16_t *)malloc((size_t)s.V * 3 * sizeof(uint16_t));
    idx = (uint32_t *)malloc((size_t)s.T * 3 * sizeof(uint32_t) + 4);
    scratch = (unsigned char *)malloc(4 + meshopt_encodeIndexBufferBound((size_t)s.T * 3, s.V) +
                                      (size_t)s.F * (4 + meshopt_encodeVertexBufferBound(s.V, 8)));
    dec = (float *)malloc(n * 3 * sizeof(float));
    orig_order = (float *)malloc(n * 3 * sizeof(float));
    if (!grid || !verts || !acc || !idx || !scratch || !dec || !orig_order) { fprintf(stderr, "meshopt_peer: out of memory\n"); return 1; }

    for (mode = 0; mode < 4; mode++) {
        int delta = mode & 1, zstd = mode >> 1;
        for (bits = 7; bits <= 16; bits += a.quick ? 3 : 1) {
            quant q;
            stream st;
            peer_row row;
            uint32_t t, i;
            int r, enc_runs = zstd ? 1 : a.repeat;
            memset(&row, 0, sizeof row);
            quant_init(&q, &s, bits);
            row.enc_s = row.dec_s = 1e30;
            /* zstd -19 is slow: one encode gives its time; decoding is repeated */
            for (r = 0; r < enc_runs; r++) {
                double t0 = peer_now();
                if (encode(&a, &s, &p, &q, delta, zstd, grid, verts, &st) != 0) { fprintf(stderr, "meshopt_peer: encode failed\n"); return 1; }
                t0 = peer_now() - t0;
                if (t0 < row.enc_s) row.enc_s = t0;
                if (r + 1 < enc_runs) free(st.data);
            }
            for (r = 0; r < a.repeat; r++) {
                double t0 = peer_now();
                if (decode(&s, &q, delta, zstd, &st, scratch, idx, verts, acc, dec) != 0) { fprintf(stderr, "meshopt_peer: decode failed\n"); return 1; }
                t0 = peer_now() - t0;
                if (t0 < row.dec_s) row.dec_s = t0;
            }
            if (!same_triangles(idx, p.idx, s.T)) { fprintf(stderr, "meshopt_peer: index buffer differs\n"); return 1; }
            for (t = 0; t < s.F; t++)
                for (i = 0; i < s.V; i++)
                    memcpy(orig_order + ((size_t)t * s.V + i) * 3, dec + ((size_t)t * s.V + p.remap[i]) * 3, 3 * sizeof(float));
            row.codec = mode == 0 ? "meshopt-frame" : mode == 1 ? "meshopt-delta" : mode == 2 ? "meshopt-frame+zstd" : "meshopt-delta+zstd";
            snprintf(row.params, sizeof row.params, "bits=%d index=%zuB", bits, st.index_size);
            row.bytes = QUANT_HEADER_BYTES + st.size;
            row.err = peer_measure(&s, orig_order);
            row.copy_s = peer_memcpy_seconds(&s, a.repeat); /* next to the decode it is compared with */
            /* per frame without zstd (a frame can be shown as soon as it arrives);
             * one zstd block must be complete first */
            row.enc_latency = row.dec_latency = zstd ? s.F : 1;
            peer_print_row(&a, &s, &row);
            free(st.data);
        }
    }
    free(grid); free(verts); free(acc); free(idx); free(scratch); free(dec); free(orig_order);
    free(p.remap); free(p.idx);
    peer_free(&s);
    return 0;
}
