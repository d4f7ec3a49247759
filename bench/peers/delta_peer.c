/* delta_peer: zstd -19 and xz -9 on frame-to-frame deltas of positions quantized
 * to 7..16 bits over the sequence's bounding box (7..9 so that KG 1% lies inside the
 * measured range). The stream is a small header (the grid), the triangle list
 * delta-coded and compressed with the same compressor, and the compressed deltas
 * (delta_layout.h); every byte is counted. Decoding (timed) decompresses both
 * parts, integrates the deltas and dequantizes to float32 xyz. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "compress.h"
#include "delta_layout.h"
#include "peer_common.h"
#include "quant.h"
#include "tri_code.h"

typedef struct coded { unsigned char *conn, *geom; size_t conn_n, geom_n, conn_raw_n; } coded;

static int encode(const peer_args *a, const peer_seq *s, const quant *q, comp_kind k, uint16_t *grid,
                  unsigned char *packed, coded *out)
{
    char name[64];
    unsigned char *raw;
    size_t n = (size_t)s->V * s->F;
    quant_points(q, s->xyz, n, grid);
    delta_pack(grid, s->V, s->F, packed);
    snprintf(name, sizeof name, "bits%d.raw", q->bits);
    peer_dump(a, name, packed, n * 6);
    out->conn_raw_n = tri_delta_code(s->tri, s->T, &raw);
    if (comp_compress(k, raw, out->conn_raw_n, &out->conn, &out->conn_n) != 0) return -1;
    free(raw);
    return comp_compress(k, packed, n * 6, &out->geom, &out->geom_n);
}

static int decode(const peer_seq *s, const quant *q, comp_kind k, const coded *c, unsigned char *raw_conn,
                  uint32_t *tri, unsigned char *packed, uint16_t *grid, float *dec)
{
    size_t i, n = (size_t)s->V * s->F;
    if (comp_decompress(k, c->conn, c->conn_n, raw_conn, c->conn_raw_n) != 0) return -1;
    if (tri_delta_decode(raw_conn, c->conn_raw_n, tri, s->T) != 0) return -1;
    if (comp_decompress(k, c->geom, c->geom_n, packed, n * 6) != 0) return -1;
    delta_unpack(packed, s->V, s->F, grid);
    for (i = 0; i < n * 3; i++) dec[i] = quant_value(q, (int)(i % 3), grid[i]);
    return 0;
}

int main(int argc, char **argv)
{
    peer_args a;
    peer_seq s;
    size_t n;
    uint16_t *grid;
    unsigned char *packed, *raw_conn;
    uint32_t *tri;
    float *dec;
    int bits, kk;

    if (peer_parse_args(argc, argv, &a, "delta_peer") != 0) return 2;
    peer_load(&a, &s);
    n = (size_t)s.V * s.F;
    grid = (uint16_t *)malloc(n * 3 * sizeof(uint16_t));
    packed = (unsigned char *)malloc(n * 6);
    raw_conn = (unsigned char *)malloc((size_t)s.T * 15 + 1);
    tri = (uint32_t *)malloc((size_t)s.T * 3 * sizeof(uint32_t) + 1);
    dec = (float *)malloc(n * 3 * sizeof(float));
    if (!grid || !packed || !raw_conn || !tri || !dec) { fprintf(stderr, "delta_peer: out of memory\n"); return 1; }

    for (kk = 0; kk < 2; kk++) {
        comp_kind k = kk ? COMP_XZ : COMP_ZSTD;
        for (bits = 7; bits <= 16; bits += a.quick ? 3 : 1) {
            quant q;
            coded c;
            peer_row row;
            int r;
            memset(&row, 0, sizeof row);
            quant_init(&q, &s, bits);
            row.enc_s = row.dec_s = 1e30;
            /* zstd -19 and xz -9 are slow: one encode gives their time (they dwarf the
             * noise); decoding is repeated */
            {
                double t0 = peer_now();
                if (encode(&a, &s, &q, k, grid, packed, &c) != 0) return 1;
                row.enc_s = peer_now() - t0;
            }
            for (r = 0; r < a.repeat; r++) {
                double t0 = peer_now();
                if (decode(&s, &q, k, &c, raw_conn, tri, packed, grid, dec) != 0) { fprintf(stderr, "delta_peer: decode failed\n"); return 1; }
                t0 = peer_now() - t0;
                if (t0 < row.dec_s) row.dec_s = t0;
            }
            if (memcmp(tri, s.tri, (size_t)s.T * 3 * sizeof(uint32_t)) != 0) { fprintf(stderr, "delta_peer: triangles differ\n"); return 1; }
            row.codec = k == COMP_ZSTD ? "zstd-delta" : "xz-delta";
            snprintf(row.params, sizeof row.params, "bits=%d %s conn=%zuB geom=%zuB", bits, comp_name(k), c.conn_n, c.geom_n);
            /* header: grid, and the two stream lengths */
            row.bytes = QUANT_HEADER_BYTES + 8 + c.conn_n + c.geom_n;
            row.err = peer_measure(&s, dec);
            row.copy_s = peer_memcpy_seconds(&s, a.repeat); /* next to the decode it is compared with */
            /* one compressed block: nothing can be emitted or shown before the end */
            row.enc_latency = row.dec_latency = s.F;
            peer_print_row(&a, &s, &row);
            free(c.conn); free(c.geom);
        }
    }
    free(grid); free(packed); free(raw_conn); free(tri); free(dec);
    peer_free(&s);
    return 0;
}
