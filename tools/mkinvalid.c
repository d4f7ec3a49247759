/* Writes tests/vectors/invalid/: streams that every decoder must reject, one (or a
 * few) per rule of spec/format.md, made by breaking one thing in a real encode (or
 * by range coding a hand-made GOP), each with its CRCs recomputed unless the CRC is
 * the point. MANIFEST lists each file with the status the reference decoder must
 * give, the byte offset it must name (ml_decoder_error_offset), the spec section
 * and the rule. tests/test_invalid.c checks them all.
 * Usage, from the repository root: make && build/tools/mkinvalid [output folder]
 * (default tests/vectors/invalid). Deterministic: a run into an empty folder must
 * equal the committed set byte for byte (mkdir /tmp/inv && build/tools/mkinvalid
 * /tmp/inv && diff -r /tmp/inv tests/vectors/invalid). */
#include <stdio.h>
#include "../tests/codec_util.h"
#include "../tests/stream_craft.h"
#include "coef_coder.h"
#include "gop_codec.h"
#include "memory.h"
#include "range_coder.h"

static const char *outdir = "tests/vectors/invalid";
static FILE *manifest;
static int written;

static void emit(const char *name, const char *status, uint64_t offset, const char *section,
                 const char *rule, const sc_buf *s)
{
    char path[1024];
    FILE *f;
    snprintf(path, sizeof(path), "%s/%s.mlf", outdir, name);
    f = fopen(path, "wb");
    if (!f || (s->size && fwrite(s->data, 1, s->size, f) != s->size)) { perror(path); exit(1); }
    fclose(f);
    fprintf(manifest, "%-34s %-24s %8llu  %-3s %s\n", name, status, (unsigned long long)offset, section, rule);
    written++;
}

/* A base stream taken apart: its chunks' payloads, to be re-emitted with changes. */
typedef struct base {
    sc_buf s;
    sc_chunks c;
} base;

static void make_base(base *b, uint32_t gx, uint32_t gy, uint32_t frames, uint32_t levels, uint32_t K,
                      int lossless, uint32_t head_frames)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    anim_make(&a, gx, gy, frames, 0.3);
    ml_encoder_config_default(&c);
    c.levels = levels; c.segment_gops = K; c.lossless = lossless; c.frame_count = head_frames;
    c.triangle_list = 1;
    if (encode_anim(&a, c, &m) != ML_OK) { fprintf(stderr, "encode failed\n"); exit(1); }
    b->s.data = m.data; b->s.size = m.size; b->s.cap = m.cap;
    if (!sc_split(b->s.data, b->s.size, &b->c)) { fprintf(stderr, "split failed\n"); exit(1); }
    anim_free(&a);
}

static const unsigned char *payload(const base *b, size_t k) { return b->s.data + b->c.at[k] + 8; }
static size_t find(const base *b, const char *type, int nth)
{
    size_t k;
    for (k = 0; k < b->c.count; k++)
        if (strcmp(b->c.type[k], type) == 0 && nth-- == 0) return k;
    fprintf(stderr, "no chunk %s\n", type);
    exit(1);
}

/* Offset chunk k would start at if chunks 0..k-1 were written unchanged. */
static uint64_t at(const base *b, size_t k) { return b->c.at[k]; }

/* Writes chunks [from, to) of b unchanged. */
static void copy_chunks(sc_buf *o, const base *b, size_t from, size_t to)
{
    size_t k;
    for (k = from; k < to && k < b->c.count; k++) sc_put(o, b->s.data + b->c.at[k], ML_CHUNK_OVERHEAD + b->c.len[k]);
}

/* The stream with chunk k's payload byte i set to v (CRC recomputed). */
static void set_byte(sc_buf *o, const base *b, size_t k, size_t i, unsigned v)
{
    unsigned char *p = (unsigned char *)malloc(b->c.len[k] + 1);
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, b, 0, k);
    memcpy(p, payload(b, k), b->c.len[k]);
    p[i] = (unsigned char)v;
    sc_chunk(o, b->c.type[k], p, b->c.len[k]);
    copy_chunks(o, b, k + 1, b->c.count);
    free(p);
}
static void set_u32(sc_buf *o, const base *b, size_t k, size_t i, uint32_t v)
{
    unsigned char *p = (unsigned char *)malloc(b->c.len[k] + 1);
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, b, 0, k);
    memcpy(p, payload(b, k), b->c.len[k]);
    ml_put_u32(p + i, v);
    sc_chunk(o, b->c.type[k], p, b->c.len[k]);
    copy_chunks(o, b, k + 1, b->c.count);
    free(p);
}
/* The stream with chunk k's payload replaced. */
static void replace(sc_buf *o, const base *b, size_t k, const void *p, size_t n)
{
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, b, 0, k);
    sc_chunk(o, b->c.type[k], p, n);
    copy_chunks(o, b, k + 1, b->c.count);
}
/* The stream with a chunk inserted before chunk k. */
static void insert(sc_buf *o, const base *b, size_t k, const char *type, const void *p, size_t n)
{
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, b, 0, k);
    sc_chunk(o, type, p, n);
    copy_chunks(o, b, k, b->c.count);
}
/* The stream without chunk k. */
static void drop(sc_buf *o, const base *b, size_t k)
{
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, b, 0, k);
    copy_chunks(o, b, k + 1, b->c.count);
}

/* A CONN payload with a raw (already zigzagged) varint byte string, deflated. */
static void conn_raw(sc_buf *o, const unsigned char *raw, size_t n, uint32_t raw_size)
{
    uLongf zn = compressBound((uLong)n) + 16;
    unsigned char *z = (unsigned char *)malloc(zn);
    if (!z || compress2(z, &zn, raw, (uLong)n, 9) != Z_OK) exit(1);
    o->size = 0;
    sc_u8(o, 0);
    sc_u32(o, raw_size);
    sc_put(o, z, zn);
    free(z);
}

/* A hand-coded GOPD for a stream of levels 0 (one LF frame per GOP): header with the
 * given step, then coded data from `code` (which drives the range encoder). */
typedef void (*code_fn)(ml_range_encoder *e, ml_coef_model *m, uint32_t V);
static void gop_coded(sc_buf *o, uint32_t index, uint32_t flags, uint32_t step, uint32_t V, code_fn code)
{
    const ml_allocator def = ml_allocator_resolve(NULL);
    ml_buffer buf;
    ml_range_encoder e;
    ml_coef_model m[3];
    int ax;
    o->size = 0;
    sc_u32(o, index); sc_u8(o, flags); sc_u8(o, 0); sc_u16(o, 1);
    for (ax = 0; ax < 3; ax++) { sc_varint(o, step); sc_u8(o, 0); }
    ml_buffer_init(&buf, &def);
    for (ax = 0; ax < 3; ax++) ml_coef_model_init(&m[ax]);
    ml_renc_init(&e, &buf);
    code(&e, m, V);
    ml_renc_flush(&e);
    sc_put(o, buf.data, buf.size);
    ml_buffer_free(&buf);
}
/* x: the first value's prefix runs to 30 ones */
static void code_prefix30(ml_range_encoder *e, ml_coef_model *m, uint32_t V)
{
    int i;
    (void)V;
    ml_renc_bit(e, &m[0].all_zero, 1);
    ml_renc_bit(e, &m[0].zero[0], 1);
    ml_renc_bit(e, &m[0].sign[0], 0);
    ml_renc_bit(e, &m[0].gt1[0], 1);
    for (i = 0; i < 30; i++) ml_renc_bit(e, &m[0].prefix[0][i], 1);
}
/* x: the first value's magnitude is exactly 2^30 */
static void code_mag30(ml_range_encoder *e, ml_coef_model *m, uint32_t V)
{
    int i;
    (void)V;
    ml_renc_bit(e, &m[0].all_zero, 1);
    ml_renc_bit(e, &m[0].zero[0], 1);
    ml_renc_bit(e, &m[0].sign[0], 0);
    ml_renc_bit(e, &m[0].gt1[0], 1);
    for (i = 0; i < 29; i++) ml_renc_bit(e, &m[0].prefix[0][i], 1);
    ml_renc_bit(e, &m[0].prefix[0][29], 0);
    ml_renc_bypass(e, (1u << 29) - 1u, 29);
}
/* x: vertex 0 = 65, the rest 0 (with step 2^24, beyond the dequantization limit 64) */
static void code_65(ml_range_encoder *e, ml_coef_model *m, uint32_t V)
{
    int32_t v[64] = { 0 };
    uint32_t i;
    for (i = 0; i < V; i++) v[i] = i == 0 ? 65 : 0;
    ml_coef_encode(e, &m[0], v, 1, V);
    for (i = 0; i < V; i++) v[i] = 0;
    ml_coef_encode(e, &m[1], v, 1, V);
    ml_coef_encode(e, &m[2], v, 1, V);
}
/* x: residuals 2^30 - 2 twice: with no neighbours the LF predicts from the previous
 * vertex, so vertex 1 reconstructs to 2^31 - 4 */
static void code_pred_overflow(ml_range_encoder *e, ml_coef_model *m, uint32_t V)
{
    int32_t v[64] = { 0 };
    uint32_t i;
    for (i = 0; i < V; i++) v[i] = i < 2 ? (1 << 30) - 2 : 0;
    ml_coef_encode(e, &m[0], v, 1, V);
    for (i = 0; i < V; i++) v[i] = 0;
    ml_coef_encode(e, &m[1], v, 1, V);
    ml_coef_encode(e, &m[2], v, 1, V);
}

int main(int argc, char **argv)
{
    base A, L0, D;
    sc_buf o = { NULL, 0, 0 }, p = { NULL, 0, 0 };
    size_t head, conn, gop0, gop1, tail, k;
    char path[1024];
    if (argc > 1) outdir = argv[1];
    snprintf(path, sizeof(path), "%s/MANIFEST", outdir);
    manifest = fopen(path, "w");
    if (!manifest) { perror(path); return 1; }
    fprintf(manifest, "# Invalid streams (tools/mkinvalid): file, status, error offset, spec section, rule.\n");
    /* A: 12 vertices, 20 frames, 2 levels (G = 4), segments of 2 GOPs, HEAD frame_count 20 */
    make_base(&A, 4, 3, 20, 2, 2, 0, 20);
    head = find(&A, "HEAD", 0); conn = find(&A, "CONN", 0);
    gop0 = find(&A, "GOPD", 0); gop1 = find(&A, "GOPD", 1); tail = find(&A, "TAIL", 0);

    /* ---- section 2: signature and container */
    o.size = 0; sc_put(&o, A.s.data, A.s.size); o.data[0] = 0x89;
    emit("sig_first_byte", "ML_ERR_BAD_SIGNATURE", 0, "2", "the stream starts with the 8-byte signature", &o);
    o.size = 0; sc_put(&o, A.s.data, 4); sc_put(&o, "\n", 1); sc_put(&o, A.s.data + 6, A.s.size - 6);
    emit("sig_newline_translated", "ML_ERR_BAD_SIGNATURE", 0, "2", "CR LF turned into LF breaks the signature", &o);
    o.size = 0;
    emit("empty", "ML_ERR_TRUNCATED", 0, "13", "an empty input is truncated before the signature", &o);
    o.size = 0; sc_put(&o, A.s.data, 5);
    emit("sig_partial", "ML_ERR_TRUNCATED", 0, "13", "input ends inside the signature", &o);
    o.size = 0; sc_signature(&o);
    emit("sig_only", "ML_ERR_TRUNCATED", 8, "13", "input ends before HEAD", &o);
    o.size = 0; sc_put(&o, A.s.data, A.s.size); o.data[at(&A, head) + 8 + 48] ^= 0x01;
    emit("crc_head", "ML_ERR_BAD_CRC", at(&A, head), "2", "HEAD's CRC does not match", &o);
    o.size = 0; sc_put(&o, A.s.data, A.s.size); o.data[at(&A, gop1) + 8 + A.c.len[gop1] / 2] ^= 0x40;
    emit("crc_gopd_payload", "ML_ERR_BAD_CRC", at(&A, gop1), "2", "a GOPD payload byte flipped: CRC mismatch", &o);
    o.size = 0; sc_put(&o, A.s.data, A.s.size); o.data[at(&A, conn) + 5] ^= 0x20;   /* type "CONN" -> "CoNN" */
    emit("crc_type_flipped", "ML_ERR_BAD_CRC", at(&A, conn), "2", "the CRC covers the type: a changed type byte fails it", &o);
    o.size = 0; sc_signature(&o); copy_chunks(&o, &A, 0, conn); sc_chunk(&o, "CO-N", "x", 1);
    emit("type_byte_invalid", "ML_ERR_CORRUPT", at(&A, conn), "2", "a type byte that is not a letter or digit", &o);
    insert(&o, &A, conn, "XTRA", "data", 4);
    emit("unknown_critical", "ML_ERR_UNSUPPORTED", at(&A, conn), "2", "an unknown critical chunk", &o);
    o.size = 0; sc_signature(&o); sc_chunk(&o, "note", "hi", 2); copy_chunks(&o, &A, 0, A.c.count);
    emit("ancillary_before_head", "ML_ERR_CORRUPT", 8, "2", "HEAD first (ancillary chunks only after it)", &o);
    o.size = 0; sc_signature(&o); copy_chunks(&o, &A, conn, conn + 1); copy_chunks(&o, &A, head, head + 1);
    copy_chunks(&o, &A, gop0, A.c.count);
    emit("conn_before_head", "ML_ERR_CORRUPT", 8, "2", "the first chunk must be HEAD", &o);
    insert(&o, &A, conn, "HEAD", payload(&A, head), A.c.len[head]);
    emit("head_repeated", "ML_ERR_CORRUPT", at(&A, conn), "2", "exactly one HEAD", &o);
    drop(&o, &A, conn);
    emit("conn_missing", "ML_ERR_CORRUPT", at(&A, conn), "2", "CONN before any GOPD", &o);
    insert(&o, &A, gop0, "CONN", payload(&A, conn), A.c.len[conn]);
    emit("conn_repeated", "ML_ERR_CORRUPT", at(&A, gop0), "2", "exactly one CONN", &o);
    insert(&o, &A, gop1, "CONN", payload(&A, conn), A.c.len[conn]);
    emit("conn_after_gopd", "ML_ERR_CORRUPT", at(&A, gop1), "2", "CONN before any GOPD", &o);
    o.size = 0; sc_signature(&o); copy_chunks(&o, &A, 0, conn); copy_chunks(&o, &A, tail, tail + 1);
    emit("tail_before_conn", "ML_ERR_CORRUPT", at(&A, conn), "2", "TAIL after CONN", &o);
    o.size = 0; sc_signature(&o); copy_chunks(&o, &A, 0, conn); sc_u32(&o, 0xFFFFFFFFu); sc_put(&o, "CONN", 4);
    emit("chunk_length_over_limit", "ML_ERR_LIMIT", at(&A, conn), "13", "a payload length beyond the decoder's chunk limit (2^28)", &o);
    o.size = 0; sc_put(&o, A.s.data, A.s.size); sc_u8(&o, 0);
    emit("trailing_byte", "ML_ERR_TRAILING_DATA", A.s.size, "2", "no byte may follow TAIL", &o);
    o.size = 0; sc_put(&o, A.s.data, A.s.size); sc_chunk(&o, "note", "x", 1);
    emit("trailing_chunk", "ML_ERR_TRAILING_DATA", A.s.size, "2", "no chunk (even ancillary) may follow TAIL", &o);
    o.size = 0; sc_put(&o, A.s.data, A.s.size); sc_put(&o, A.s.data + at(&A, tail), ML_CHUNK_OVERHEAD + 8);
    emit("tail_repeated", "ML_ERR_TRAILING_DATA", A.s.size, "2", "TAIL is last", &o);

    /* ---- section 3: HEAD fields */
    set_byte(&o, &A, head, 0, 0);
    emit("head_version_0", "ML_ERR_CORRUPT", at(&A, head), "3", "format_version 1, 2 or 3", &o);
    set_byte(&o, &A, head, 0, 4);
    emit("head_version_4", "ML_ERR_UNSUPPORTED", at(&A, head), "3", "a newer format_version is refused as unsupported", &o);
    set_byte(&o, &A, head, 3, 0x80);
    emit("head_flags", "ML_ERR_CORRUPT", at(&A, head), "3", "flags 0 (an undefined flag bit set)", &o);
    set_byte(&o, &A, head, 27, 1);
    emit("head_reserved", "ML_ERR_CORRUPT", at(&A, head), "3", "reserved byte 0", &o);
    set_u32(&o, &A, head, 4, 0);
    emit("head_vertex_count_0", "ML_ERR_CORRUPT", at(&A, head), "3", "vertex_count >= 1", &o);
    set_u32(&o, &A, head, 12, 0);
    emit("head_fps_num_0", "ML_ERR_CORRUPT", at(&A, head), "3", "fps_num >= 1", &o);
    set_u32(&o, &A, head, 16, 0);
    emit("head_fps_den_0", "ML_ERR_CORRUPT", at(&A, head), "3", "fps_den >= 1", &o);
    set_byte(&o, &A, head, 24, 4);
    emit("head_filter_4", "ML_ERR_CORRUPT", at(&A, head), "3", "filter 0..3", &o);
    set_byte(&o, &A, head, 25, 9);
    emit("head_levels_9", "ML_ERR_CORRUPT", at(&A, head), "3", "levels 0..8", &o);
    set_byte(&o, &A, head, 26, 3);
    emit("head_grid_bits_3", "ML_ERR_CORRUPT", at(&A, head), "3", "grid_bits 4..20", &o);
    set_byte(&o, &A, head, 26, 21);
    emit("head_grid_bits_21", "ML_ERR_CORRUPT", at(&A, head), "3", "grid_bits 4..20", &o);
    set_u32(&o, &A, head, 36, 0x7FC00000u);
    emit("head_origin_nan", "ML_ERR_CORRUPT", at(&A, head), "3", "origin finite", &o);
    set_u32(&o, &A, head, 44, 0x7F800000u);
    emit("head_step_inf", "ML_ERR_CORRUPT", at(&A, head), "3", "step finite", &o);
    set_u32(&o, &A, head, 44, 0);
    emit("head_step_0", "ML_ERR_CORRUPT", at(&A, head), "3", "step > 0", &o);
    set_u32(&o, &A, head, 44, 0xBF800000u);
    emit("head_step_negative", "ML_ERR_CORRUPT", at(&A, head), "3", "step > 0", &o);
    replace(&o, &A, head, payload(&A, head), 47);
    emit("head_size_47", "ML_ERR_CORRUPT", at(&A, head), "3", "HEAD is 48 bytes", &o);
    set_u32(&o, &A, head, 4, (1u << 22) + 1);
    emit("head_vertices_over_limit", "ML_ERR_LIMIT", at(&A, head), "13", "V beyond the decoder's vertex limit (default 2^22)", &o);
    set_u32(&o, &A, head, 8, (1u << 23) + 1);
    emit("head_triangles_over_limit", "ML_ERR_LIMIT", at(&A, head), "13", "T beyond the decoder's triangle limit (default 2^23)", &o);

    /* ---- section 4: CONN */
    {
        unsigned char c0[16];
        memcpy(c0, payload(&A, conn), 5);
        c0[0] = 200;
        p.size = 0; sc_put(&p, c0, 1); sc_put(&p, payload(&A, conn) + 1, A.c.len[conn] - 1);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_method_unknown", "ML_ERR_UNSUPPORTED", at(&A, conn), "4", "an unknown CONN method is refused as unsupported", &o);
        replace(&o, &A, conn, payload(&A, conn), 4);
        emit("conn_payload_short", "ML_ERR_CORRUPT", at(&A, conn), "4", "method and raw_size present", &o);
    }
    {
        /* 12 triangles over 12 vertices: indices from the grid, one changed */
        const uint32_t V = 12, T = 12;
        uint32_t idx[36], i, x, y, n = 0;
        unsigned char raw[256];
        size_t rn;
        for (y = 0; y + 1 < 3; y++)
            for (x = 0; x + 1 < 4; x++) {
                uint32_t q = y * 4 + x;
                idx[n++] = q; idx[n++] = q + 1; idx[n++] = q + 4;
                idx[n++] = q + 1; idx[n++] = q + 5; idx[n++] = q + 4;
            }
        idx[7] = V;
        p.size = 0; sc_conn_payload(&p, idx, T);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_index_out_of_range", "ML_ERR_CORRUPT", at(&A, conn), "4", "every index in [0, V)", &o);
        /* a first delta of -1: index -1 */
        raw[0] = 1;
        for (i = 1; i < 36; i++) raw[i] = 0;
        conn_raw(&p, raw, 36, 36);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_index_negative", "ML_ERR_CORRUPT", at(&A, conn), "4", "every index in [0, V) (a negative one)", &o);
        for (i = 0; i < 36; i++) raw[i] = 0;
        conn_raw(&p, raw, 35, 35);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_raw_size_below_3T", "ML_ERR_CORRUPT", at(&A, conn), "4", "3T <= raw_size", &o);
        conn_raw(&p, raw, 36, 15 * 12 + 1);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_raw_size_above_15T", "ML_ERR_CORRUPT", at(&A, conn), "4", "raw_size <= 15T", &o);
        conn_raw(&p, raw, 36, 37);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_raw_size_mismatch", "ML_ERR_CORRUPT", at(&A, conn), "4", "the data inflates to exactly raw_size bytes", &o);
        raw[36] = 0;
        conn_raw(&p, raw, 37, 37);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_extra_varint", "ML_ERR_CORRUPT", at(&A, conn), "4", "the 3T varints fill raw_size exactly", &o);
        conn_raw(&p, raw, 36, 36);
        sc_u8(&p, 0);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_bytes_after_zlib", "ML_ERR_CORRUPT", at(&A, conn), "4", "the zlib stream ends exactly at the payload's end", &o);
        p.size = 0; sc_u8(&p, 0); sc_u32(&p, 36); sc_put(&p, "\x78\xDA garbage", 10);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_bad_zlib", "ML_ERR_CORRUPT", at(&A, conn), "4", "data is a zlib stream", &o);
        /* a 6-byte varint, and a 5-byte one with value bits beyond 2^32 */
        rn = 0;
        for (i = 0; i < 5; i++) raw[rn++] = 0x80;
        raw[rn++] = 0;
        for (i = 1; i < 36; i++) raw[rn++] = 0;
        conn_raw(&p, raw, rn, (uint32_t)rn);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_varint_6_bytes", "ML_ERR_CORRUPT", at(&A, conn), "1", "a varint has at most 5 bytes", &o);
        rn = 0;
        for (i = 0; i < 4; i++) raw[rn++] = 0x80;
        raw[rn++] = 0x10;
        for (i = 1; i < 36; i++) raw[rn++] = 0;
        conn_raw(&p, raw, rn, (uint32_t)rn);
        replace(&o, &A, conn, p.data, p.size);
        emit("conn_varint_over_2_32", "ML_ERR_CORRUPT", at(&A, conn), "1", "a varint's value is below 2^32", &o);
    }

    /* ---- section 5: GOPD */
    set_u32(&o, &A, gop0, 0, 1);
    emit("gop_index_first_not_0", "ML_ERR_CORRUPT", at(&A, gop0), "5", "gop_index 0 for the first GOPD", &o);
    set_u32(&o, &A, gop1, 0, 0);
    emit("gop_index_repeated", "ML_ERR_CORRUPT", at(&A, gop1), "5", "gop_index +1 for each next GOPD", &o);
    set_u32(&o, &A, gop1, 0, 2);
    emit("gop_index_skipped", "ML_ERR_CORRUPT", at(&A, gop1), "5", "gop_index +1 for each next GOPD", &o);
    set_byte(&o, &A, gop0, 4, 2);
    emit("gop_flags_reserved_bit", "ML_ERR_CORRUPT", at(&A, gop0), "5", "flags bits 1..7 zero", &o);
    set_byte(&o, &A, gop0, 5, 1);
    emit("gop_reserved", "ML_ERR_CORRUPT", at(&A, gop0), "5", "reserved byte 0", &o);
    set_byte(&o, &A, gop0, 6, 0);
    emit("gop_frame_count_0", "ML_ERR_CORRUPT", at(&A, gop0), "5", "frame_count 1..G", &o);
    set_byte(&o, &A, gop0, 6, 5);
    emit("gop_frame_count_over_G", "ML_ERR_CORRUPT", at(&A, gop0), "5", "frame_count 1..G", &o);
    set_byte(&o, &A, gop0, 6, 3);
    emit("gop_partial_not_last", "ML_ERR_CORRUPT", at(&A, gop0), "5", "frame_count = G unless last of segment", &o);
    set_byte(&o, &A, gop1, 4, 0);
    emit("gop_last_flag_missing_at_K", "ML_ERR_CORRUPT", at(&A, gop1), "5", "the GOP of local index K-1 has the last-of-segment flag", &o);
    set_byte(&o, &A, gop0, 4, 1);
    emit("gop_after_early_segment_end", "ML_ERR_CORRUPT", at(&A, gop1), "5", "after a segment ends before K GOPs only TAIL may follow", &o);
    {
        /* step table: the first step (a 1-byte varint at 8) made 0, or 2^24 + 1 (needs more bytes) */
        const unsigned char *g = payload(&A, gop0);
        size_t n = A.c.len[gop0], sl;
        ml_reader r;
        ml_reader_init(&r, g + 8, n - 8);
        (void)ml_read_varint(&r);
        sl = r.pos;   /* length of the first step's varint */
        p.size = 0; sc_put(&p, g, 8); sc_u8(&p, 0); sc_put(&p, g + 8 + sl, n - 8 - sl);
        replace(&o, &A, gop0, p.data, p.size);
        emit("gop_step_0", "ML_ERR_CORRUPT", at(&A, gop0), "5", "step 1..2^24", &o);
        p.size = 0; sc_put(&p, g, 8); sc_varint(&p, (1u << 24) + 1); sc_put(&p, g + 8 + sl, n - 8 - sl);
        replace(&o, &A, gop0, p.data, p.size);
        emit("gop_step_over_2_24", "ML_ERR_CORRUPT", at(&A, gop0), "5", "step 1..2^24", &o);
        p.size = 0; sc_put(&p, g, 8 + sl); sc_u8(&p, 16); sc_put(&p, g + 8 + sl + 1, n - 9 - sl);
        replace(&o, &A, gop0, p.data, p.size);
        emit("gop_bias_16", "ML_ERR_CORRUPT", at(&A, gop0), "5", "bias 0..15", &o);
        replace(&o, &A, gop0, g, 8 + sl);
        emit("gop_ends_in_step_table", "ML_ERR_CORRUPT", at(&A, gop0), "5", "the step table is complete", &o);
    }
    {
        /* coded data: its first byte (after 3 bands x 3 axes x (step, bias)) */
        const unsigned char *g = payload(&A, gop0);
        size_t n = A.c.len[gop0], start;
        ml_gop_header h;
        uint32_t off;
        if (ml_gop_parse_header(g, (uint32_t)n, 2, &h, &off) != ML_OK) exit(1);
        start = off;
        set_byte(&o, &A, gop0, start, 1);
        emit("gop_first_coded_byte", "ML_ERR_CORRUPT", at(&A, gop0), "8", "the coded data's first byte is 0", &o);
        p.size = 0; sc_put(&p, g, n); sc_u8(&p, 0);
        replace(&o, &A, gop0, p.data, p.size);
        emit("gop_coded_data_longer", "ML_ERR_CORRUPT", at(&A, gop0), "8", "the coded data is consumed exactly (a byte too many)", &o);
        replace(&o, &A, gop0, g, n - 1);
        emit("gop_coded_data_shorter", "ML_ERR_CORRUPT", at(&A, gop0), "8", "the coded data is consumed exactly (read past its end)", &o);
    }

    /* ---- section 6: TAIL */
    set_u32(&o, &A, tail, 0, 19);
    emit("tail_frame_count", "ML_ERR_CORRUPT", at(&A, tail), "6", "frame_count = the sum of n_g", &o);
    set_u32(&o, &A, tail, 4, 4);
    emit("tail_gop_count", "ML_ERR_CORRUPT", at(&A, tail), "6", "gop_count = the number of GOPD chunks", &o);
    replace(&o, &A, tail, payload(&A, tail), 7);
    emit("tail_size_7", "ML_ERR_CORRUPT", at(&A, tail), "6", "TAIL is 8 bytes", &o);
    {
        /* HEAD says 21 frames; the GOPs and TAIL say 20 */
        base H;
        make_base(&H, 4, 3, 20, 2, 2, 0, 21 - 1);
        set_u32(&o, &H, find(&H, "HEAD", 0), 20, 21);
        emit("tail_head_frame_count", "ML_ERR_CORRUPT", at(&H, find(&H, "TAIL", 0)), "6", "frame_count = HEAD's when that is not 0", &o);
        free(H.s.data);
    }
    {
        /* stream cut after GOP 2 (not last of its segment), TAIL made to match */
        unsigned char t[8];
        size_t g2 = find(&A, "GOPD", 2);
        ml_put_u32(t, 12); ml_put_u32(t + 4, 3);
        o.size = 0; sc_signature(&o); copy_chunks(&o, &A, 0, g2 + 1); sc_chunk(&o, "TAIL", t, 8);
        emit("tail_after_open_segment", "ML_ERR_CORRUPT", at(&A, g2) + ML_CHUNK_OVERHEAD + A.c.len[g2], "6",
             "the last GOPD has the last-of-segment flag", &o);
    }

    /* ---- section 9 and 10: coefficients (a hand-coded GOP of levels 0, V = 2, no triangles) */
    {
        uint32_t steps[] = { 1, 1 << 24, 1, 1 };
        code_fn fns[] = { code_prefix30, code_65, code_mag30, code_pred_overflow };
        const char *names[] = { "coef_prefix_30", "coef_dequant_limit", "coef_magnitude_2_30", "coef_prediction_over_2_30" };
        const char *rules[] = { "an Exp-Golomb prefix of 30 ones", "|q| > floor((2^30 - offset) / s)",
                                "a magnitude m >= 2^30", "a reconstructed |q_v| > 2^30" };
        const char *secs[] = { "9", "10", "9", "9" };
        unsigned i;
        make_base(&L0, 2, 1, 3, 0, 0, 1, 0);
        for (i = 0; i < 4; i++) {
            size_t g = find(&L0, "GOPD", 0);
            gop_coded(&p, 0, 0, steps[i], 2, fns[i]);
            replace(&o, &L0, g, p.data, p.size);
            emit(names[i], "ML_ERR_CORRUPT", at(&L0, g), secs[i], rules[i], &o);
        }
    }

    /* ---- section 13: work bound, truncation */
    {
        /* one vertex at rest over 256 frames, 8 levels: tiny all-zero GOPs; HEAD then
         * claims 3000 vertices: 256 * 3000 > 8192 * the GOPD's bytes */
        size_t g, h;
        make_base(&D, 1, 1, 256, 8, 0, 1, 0);
        h = find(&D, "HEAD", 0);
        g = find(&D, "GOPD", 0);
        set_u32(&o, &D, h, 4, 3000);
        emit("work_bound", "ML_ERR_CORRUPT", at(&D, g), "13", "n_g * (V + T) <= 8192 * B (GOPD and the ancillary chunks before it)", &o);
    }
    /* truncated at every chunk boundary of A, and inside a chunk's header, payload and CRC */
    for (k = 0; k <= A.c.count; k++) {
        char name[64];
        size_t cut = k < A.c.count ? A.c.at[k] : A.s.size;
        if (k == A.c.count) continue;   /* the whole stream is valid */
        o.size = 0; sc_put(&o, A.s.data, cut);
        snprintf(name, sizeof(name), "trunc_before_chunk_%02u_%s", (unsigned)k, A.c.type[k]);
        emit(name, "ML_ERR_TRUNCATED", cut, "13", "input ends between chunks, before TAIL", &o);
    }
    o.size = 0; sc_put(&o, A.s.data, at(&A, gop1) + 5);
    emit("trunc_in_chunk_header", "ML_ERR_TRUNCATED", at(&A, gop1), "13", "input ends inside a chunk's length and type", &o);
    o.size = 0; sc_put(&o, A.s.data, at(&A, gop1) + 8 + A.c.len[gop1] / 2);
    emit("trunc_in_payload", "ML_ERR_TRUNCATED", at(&A, gop1), "13", "input ends inside a chunk's payload", &o);
    o.size = 0; sc_put(&o, A.s.data, at(&A, tail) + ML_CHUNK_OVERHEAD + 8 - 1);
    emit("trunc_in_crc", "ML_ERR_TRUNCATED", at(&A, tail), "13", "input ends inside TAIL's CRC", &o);

    fclose(manifest);
    fprintf(stderr, "mkinvalid: %d streams in %s\n", written, outdir);
    SC_USE_ALL();
    (void)set_u32; (void)decode_buf;
    free(A.s.data); free(L0.s.data); free(D.s.data);
    sc_free(&o); sc_free(&p);
    return 0;
}
