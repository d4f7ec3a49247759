/* Writes tests/vectors/invalid/: streams that every decoder must reject, one (or a
 * few) per rule of spec/format.md, made by breaking one thing in a real encode (or
 * by range coding a hand-made GOP or basis segment inside a real encode's HEAD and
 * CONN), each with its CRCs recomputed unless the CRC is the point. MANIFEST
 * lists each file with the status the reference decoder must give, the byte
 * offset it must name (ml_decoder_error_offset), the spec section and the rule.
 * tests/test_invalid.c checks them all.
 * Usage, from the repository root: make && build/tools/mkinvalid [output folder]
 * (default tests/vectors/invalid). Deterministic: a run into an empty folder must
 * equal the committed set byte for byte (mkdir /tmp/inv && build/tools/mkinvalid
 * /tmp/inv && diff -r /tmp/inv tests/vectors/invalid). */
#include <stdio.h>
#include "../tests/codec_util.h"
#include "../tests/stream_craft.h"
#include "bytes.h"
#include "coef_coder.h"
#include "conn_perm.h"
#include "connectivity.h"
#include "encoder_internal.h"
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

/* A version 9 stream: a clip whose CONN (method 2) names the CONN payload of
 * another clip of the same mesh (valence coded, in the input order). */
static void make_named_base(base *b)
{
    anim a, c;
    ml_encoder_config cfg;
    mem_out m = { 0, 0, 0 }, first = { 0, 0, 0 };
    ml_mesh *mesh = NULL;
    anim_make(&a, 6, 5, 8, 0.3);
    anim_make(&c, 6, 5, 12, 0.5);
    ml_encoder_config_default(&cfg);
    cfg.levels = 2; cfg.segment_gops = 2; cfg.frame_count = 0;
    if (encode_anim(&a, cfg, &first) != ML_OK || ml_mesh_create(first.data, first.size, NULL, &mesh) != ML_OK) {
        fprintf(stderr, "mesh failed\n");
        exit(1);
    }
    cfg.mesh = mesh;
    if (encode_anim(&c, cfg, &m) != ML_OK) { fprintf(stderr, "named encode failed\n"); exit(1); }
    ml_mesh_destroy(mesh);
    b->s.data = m.data; b->s.size = m.size; b->s.cap = m.cap;
    if (!sc_split(b->s.data, b->s.size, &b->c)) { fprintf(stderr, "split failed\n"); exit(1); }
    free(first.data);
    anim_free(&a); anim_free(&c);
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

/* ---- the basis mode (section 14) */

/* A basis-mode encode (format version 3, HEAD mode 1), taken apart. */
static void make_basis_base(base *b, uint32_t gx, uint32_t gy, uint32_t frames, uint32_t head_frames)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    anim_make(&a, gx, gy, frames, 0.3);
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_BASIS; c.frame_count = head_frames;
    c.triangle_list = 1;   /* CONN method 0 with 0 triangles stays valid for any V */
    /* a version 4 stream: the BSEG layout of versions 3 to 5, which these vectors
     * edit (version 6's form fields have vectors of their own, bseg6_*) */
    if (encode_anim_tools(&a, c, ML_ENCODER_BSEG_V5, &m) != ML_OK) { fprintf(stderr, "basis encode failed\n"); exit(1); }
    b->s.data = m.data; b->s.size = m.size; b->s.cap = m.cap;
    if (!sc_split(b->s.data, b->s.size, &b->c)) { fprintf(stderr, "split failed\n"); exit(1); }
    anim_free(&a);
}

/* ---- the mixed mode (section 14.6) */
/* A mixed-mode encode (format version 5, HEAD mode 2) of 20 frames, levels 2 (G = 4)
 * and K = 2, its segments alternating: a lifting segment (GOPD 0, GOPD 1), a basis
 * segment (BSEG 2, frames 8..15), a short lifting segment closed early (GOPD 3,
 * frames 16..19). */
/* Appends chunk k of b, a BSEG, with its gop_index and first_frame replaced;
 * returns the offset it starts at. */
static uint64_t put_bseg(sc_buf *o, const base *b, size_t k, uint32_t gop_index, uint32_t first_frame)
{
    const uint64_t at = o->size;
    unsigned char *p = (unsigned char *)malloc(b->c.len[k] + 1);
    if (!p) exit(1);
    memcpy(p, payload(b, k), b->c.len[k]);
    ml_put_u32(p, gop_index);
    ml_put_u32(p + 4, first_frame);
    sc_chunk(o, "BSEG", p, b->c.len[k]);
    free(p);
    return at;
}

static void make_mixed_base(base *b)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    ml_status s;
    anim_make(&a, 4, 3, 20, 0.3);
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_MIXED; c.levels = 2; c.segment_gops = 2; c.frame_count = 20;
    c.triangle_list = 1;
    s = encode_anim_tools(&a, c, ML_ENCODER_MIXED_ALTERNATE | ML_ENCODER_BSEG_V5, &m);   /* version 5 */
    if (s != ML_OK) { fprintf(stderr, "mixed encode failed\n"); exit(1); }
    b->s.data = m.data; b->s.size = m.size; b->s.cap = m.cap;
    if (!sc_split(b->s.data, b->s.size, &b->c)) { fprintf(stderr, "split failed\n"); exit(1); }
    anim_free(&a);
}

/* Section 14.3.1 (version 6): the form fields of a real basis-mode encode (12
 * vertices, 40 frames: one segment in the 16-bit form, h the smallest that keeps
 * every |W| <= 32767), each broken once. */
static void form16_vectors(sc_buf *o)
{
    base B;
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    size_t b0;
    const unsigned char *p;
    uint32_t k, j, E = 0, h, u;
    ml_reader r;
    anim_make(&a, 4, 3, 40, 0.3);
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_BASIS; c.frame_count = 40; c.triangle_list = 1; c.quality = 30;
    if (encode_anim(&a, c, &m) != ML_OK) { fprintf(stderr, "basis encode failed\n"); exit(1); }
    B.s.data = m.data; B.s.size = m.size; B.s.cap = m.cap;
    if (!sc_split(B.s.data, B.s.size, &B.c)) { fprintf(stderr, "split failed\n"); exit(1); }
    anim_free(&a);
    b0 = find(&B, "BSEG", 0);
    p = payload(&B, b0);
    k = ml_get_u16(p + 10);
    if (ml_get_u16(payload(&B, find(&B, "HEAD", 0))) != 6 || p[12] != 1 || k < 1) {
        fprintf(stderr, "form16_vectors: expected a version 6 stream in form 1 (version %u form %u k %u)\n", (unsigned)ml_get_u16(payload(&B, find(&B, "HEAD", 0))), (unsigned)p[12], (unsigned)k);
        exit(1);
    }
    h = p[13] & 31u; u = p[13] >> 5;
    ml_reader_init(&r, p, B.c.len[b0]);
    r.pos = 14;
    for (j = 0; j < k; j++) {
        const uint32_t e = (ml_read_u16(&r) >> 4) & 31u;
        (void)ml_read_varint(&r); (void)ml_read_u8(&r);
        if (e > E) E = e;
    }
    set_byte(o, &B, b0, 12, 2);
    emit("bseg6_form_2", "ML_ERR_CORRUPT", at(&B, b0), "14.1", "form 0 or 1", o);
    set_byte(o, &B, b0, 12, 0);
    emit("bseg6_form_0_shifts", "ML_ERR_CORRUPT", at(&B, b0), "14.1", "form_shifts 0 with form 0", o);
    set_byte(o, &B, b0, 13, h | (5u << 5));
    emit("bseg6_u_5", "ML_ERR_CORRUPT", at(&B, b0), "14.1", "u 0..4", o);
    if (h > 0) {
        set_byte(o, &B, b0, 13, (h - 1) | (u << 5));
        emit("bseg6_w_over", "ML_ERR_CORRUPT", at(&B, b0), "14.3.1", "every |W_j[i]| <= 32767 (h one below the encoder's)", o);
    }
    if (E + u <= 31) {
        set_byte(o, &B, b0, 13, (E + u) | (u << 5));
        emit("bseg6_g_0", "ML_ERR_CORRUPT", at(&B, b0), "14.3.1", "1 <= G = E + u - h <= 31 (G = 0)", o);
    }
    free(B.s.data);
}

/* Section 14.6's rules, each broken once in the mixed base stream. */
static void mixed_vectors(sc_buf *o)
{
    base M;
    size_t head, g0, g1, bseg, g3, tail;
    unsigned char t8[8];
    make_mixed_base(&M);
    head = find(&M, "HEAD", 0); g0 = find(&M, "GOPD", 0); g1 = find(&M, "GOPD", 1);
    bseg = find(&M, "BSEG", 0); g3 = find(&M, "GOPD", 2); tail = find(&M, "TAIL", 0);
    if (g0 + 1 != g1 || g1 + 1 != bseg || bseg + 1 != g3 || g3 + 1 != tail) { fprintf(stderr, "mixed base layout\n"); exit(1); }

    set_u32(o, &M, head, 28, 0);
    emit("mixed_segment_gops_0", "ML_ERR_CORRUPT", at(&M, head), "14.6", "segment_gops K >= 1 in the mixed mode", o);
    set_byte(o, &M, head, 0, 4);
    emit("mixed_mode_in_version_4", "ML_ERR_UNSUPPORTED", at(&M, head), "3", "mode 2 exists from version 5: a version 4 decoder does not know it", o);
    set_byte(o, &M, g0, 4, payload(&M, g0)[4] & ~16u);
    emit("mixed_gop_start_flag_missing", "ML_ERR_CORRUPT", at(&M, g0), "14.6", "the first GOPD of a lifting segment has flag bit 4 set", o);
    set_byte(o, &M, g1, 4, payload(&M, g1)[4] | 16u);
    emit("mixed_gop_start_flag_inside", "ML_ERR_CORRUPT", at(&M, g1), "14.6", "flag bit 4 only on a lifting segment's first GOPD", o);
    set_u32(o, &M, g1, 8, ml_get_u32(payload(&M, g1) + 8) + 1);
    emit("mixed_gop_first_frame", "ML_ERR_CORRUPT", at(&M, g1), "14.6", "a GOPD's first_frame equals the frames before it", o);
    set_u32(o, &M, g3, 0, 2);
    emit("mixed_gop_index_gopd_only", "ML_ERR_CORRUPT", at(&M, g3), "14.6", "gop_index counts GOPD and BSEG chunks together", o);
    set_u32(o, &M, bseg, 4, ml_get_u32(payload(&M, bseg) + 4) - 1);
    emit("mixed_bseg_first_frame", "ML_ERR_CORRUPT", at(&M, bseg), "14.6", "a BSEG's first_frame counts the GOPD frames before it", o);
    set_u32(o, &M, bseg, 0, 0);
    emit("mixed_bseg_index_bseg_only", "ML_ERR_CORRUPT", at(&M, bseg), "14.6", "gop_index counts GOPD and BSEG chunks together", o);
    /* the lifting segment's second GOP left out: the BSEG (renumbered to fit) comes
     * while the segment is open */
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, &M, 0, g1);
    {
        const uint64_t bseg_at = put_bseg(o, &M, bseg, 1, 4);
        copy_chunks(o, &M, g3, M.c.count);
        emit("mixed_bseg_inside_lifting", "ML_ERR_CORRUPT", bseg_at, "14.6", "a BSEG only when no lifting segment is open", o);
    }
    /* TAIL right after a lifting segment's first GOP */
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, &M, 0, g1);
    {
        const uint64_t tail_at = o->size;
        ml_put_u32(t8, 4); ml_put_u32(t8 + 4, 1);
        sc_chunk(o, "TAIL", t8, 8);
        emit("mixed_tail_lifting_open", "ML_ERR_CORRUPT", tail_at, "14.6", "no lifting segment open at TAIL", o);
    }
    set_u32(o, &M, tail, 4, 3);
    emit("mixed_tail_gop_count_gopd_only", "ML_ERR_CORRUPT", at(&M, tail), "14.6", "TAIL gop_count counts GOPD and BSEG chunks", o);
    /* a BSEG after the stream's short lifting segment (closed early) */
    o->size = 0;
    sc_signature(o);
    copy_chunks(o, &M, 0, tail);
    {
        const uint64_t bseg_at = put_bseg(o, &M, bseg, 4, 20);
        ml_put_u32(t8, 28); ml_put_u32(t8 + 4, 5);
        sc_chunk(o, "TAIL", t8, 8);
        emit("mixed_bseg_after_early_end", "ML_ERR_CORRUPT", bseg_at, "14.6", "after a lifting segment that ends early only TAIL may follow", o);
    }
    /* a mixed-mode GOPD too short for its first_frame field */
    replace(o, &M, g0, payload(&M, g0), 10);
    emit("mixed_gop_no_first_frame", "ML_ERR_CORRUPT", at(&M, g0), "14.6", "a mixed-mode GOPD holds first_frame after frame_count", o);
    free(M.s.data);
}

/* A hand-made BSEG payload: the fixed fields, the vector table and the coded data
 * (mean, basis, coefficients, each array range coded with a fresh model, in the
 * order the decoder reads them), so that one rule at a time can be put at or past
 * its edge while everything else stays consistent. Arrays start all zero. */
#define HS_MAXK 8
typedef struct hseg {
    uint32_t gop, first, S, k, V;
    uint32_t packed[HS_MAXK], step[HS_MAXK], bias[HS_MAXK];
    int32_t *mean;    /* 3S temporal differences, axis blocks x, y, z */
    int32_t *basis;   /* k x 3S differences, restarting at each axis block */
    int32_t *coef;    /* k x V spatial prediction residuals */
} hseg;

static void hseg_init(hseg *h, uint32_t S, uint32_t k, uint32_t V)
{
    uint32_t j;
    memset(h, 0, sizeof(*h));
    h->S = S; h->k = k; h->V = V;
    for (j = 0; j < HS_MAXK; j++) { h->packed[j] = 0; h->step[j] = 1; h->bias[j] = 0; }
    h->mean = (int32_t *)calloc(3 * (size_t)S, sizeof(int32_t));
    h->basis = (int32_t *)calloc((size_t)k * 3 * S + 1, sizeof(int32_t));
    h->coef = (int32_t *)calloc((size_t)k * V + 1, sizeof(int32_t));
    if (!h->mean || !h->basis || !h->coef || k > HS_MAXK) exit(1);
}
static void hseg_free(hseg *h) { free(h->mean); free(h->basis); free(h->coef); }

static void hseg_payload(sc_buf *o, const hseg *h)
{
    const ml_allocator def = ml_allocator_resolve(NULL);
    ml_buffer buf;
    ml_range_encoder e;
    ml_coef_model m;
    uint32_t j, a;
    o->size = 0;
    sc_u32(o, h->gop); sc_u32(o, h->first); sc_u16(o, h->S); sc_u16(o, h->k);
    for (j = 0; j < h->k; j++) { sc_u16(o, h->packed[j]); sc_varint(o, h->step[j]); sc_u8(o, h->bias[j]); }
    ml_buffer_init(&buf, &def);
    ml_renc_init(&e, &buf);
    for (a = 0; a < 3; a++) { ml_coef_model_init(&m); ml_coef_encode(&e, &m, h->mean + (size_t)a * h->S, 1, h->S); }
    for (j = 0; j < h->k; j++) { ml_coef_model_init(&m); ml_coef_encode(&e, &m, h->basis + (size_t)j * 3 * h->S, 1, 3 * h->S); }
    for (j = 0; j < h->k; j++) { ml_coef_model_init(&m); ml_coef_encode(&e, &m, h->coef + (size_t)j * h->V, 1, h->V); }
    ml_renc_flush(&e);
    sc_put(o, buf.data, buf.size);
    ml_buffer_free(&buf);
}

/* packed_j: b_j - 4 in bits 0..3, e_j in bits 4..8 */
static uint32_t packed_of(uint32_t b, uint32_t e) { return (b - 4) | (e << 4); }

/* A basis-mode stream around one hand-made BSEG payload p of S frames: base b's
 * HEAD with vertex_count V and frame_count 0, its CONN (method 0, no triangles),
 * a fill chunk of fill payload bytes when fill >= 0, the BSEG, and a TAIL that
 * matches (S frames, 1 segment). Returns the BSEG chunk's offset. */
static uint64_t hstream(sc_buf *o, const base *b, uint32_t V, const sc_buf *p, uint32_t S, long fill)
{
    const size_t head = find(b, "HEAD", 0), conn = find(b, "CONN", 0);
    unsigned char h[ML_HEAD_SIZE], t[8];
    uint64_t at;
    memcpy(h, payload(b, head), ML_HEAD_SIZE);
    ml_put_u32(h + 4, V);
    ml_put_u32(h + 20, 0);
    o->size = 0;
    sc_signature(o);
    sc_chunk(o, "HEAD", h, ML_HEAD_SIZE);
    copy_chunks(o, b, conn, conn + 1);
    if (fill >= 0) {
        unsigned char *z = (unsigned char *)calloc((size_t)fill + 1, 1);
        sc_chunk(o, ML_FILL_TYPE, z, (size_t)fill);
        free(z);
    }
    at = o->size;
    sc_chunk(o, "BSEG", p->data, p->size);
    ml_put_u32(t, S); ml_put_u32(t + 4, 1);
    sc_chunk(o, "TAIL", t, 8);
    return at;
}

/* p with n bytes at i replaced by the m bytes of r. */
static void splice(sc_buf *p, size_t i, size_t n, const void *r, size_t m)
{
    sc_buf q = { NULL, 0, 0 };
    sc_put(&q, p->data, i);
    sc_put(&q, r, m);
    sc_put(&q, p->data + i + n, p->size - i - n);
    p->size = 0;
    sc_put(p, q.data, q.size);
    sc_free(&q);
}

/* A hand-made segment's stream, emitted: status CORRUPT unless given. */
static void emit_h(const char *name, const char *status, const char *rule, const base *b, uint32_t V,
                   const hseg *h, long fill, sc_buf *o, sc_buf *p)
{
    uint64_t at;
    hseg_payload(p, h);
    at = hstream(o, b, V, p, h->S, fill);
    emit(name, status, at, "14", rule, o);
}

/* Section 4.4 (versions 4 and 7): a list position one past the list's end. The base is a
 * real encode of a grid whose triangles are shuffled within blocks of 24 (so the
 * permutation part uses its candidate and near lists); its permutation part is
 * coded again up to the broken position (ml_perm_encode_broken) behind the same
 * connectivity part. */
static void perm_list_vectors(sc_buf *o)
{
    static const struct { int what; const char *name, *rule; } cases[] = {
        { ML_PERM_BREAK_CANDIDATE, "conn_perm_candidate_past_end", "a candidate-list position below the list's length" },
        { ML_PERM_BREAK_NEAR, "conn_perm_near_past_end", "a near-list position below the list's length" },
        { ML_PERM_BREAK_WALK, "conn_perm_walk_recent_past_end", "a recent-list position (version 7's walk) below the list's length" },
        { ML_PERM_BREAK_RANKS, "conn_perm_ranks_near_past_end", "a near-list position (version 7's ranks) below the list's length" },
    };
    ml_allocator al = ml_allocator_resolve(NULL);
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    base B;
    ml_conn_decoded cd;
    ml_reader r;
    uint32_t *shuffled, *out, *tri_he, k, j, t, conn_size;
    size_t conn, i;
    anim_make(&a, 9, 8, 4, 0.3);
    shuffled = (uint32_t *)malloc(3 * (size_t)a.ntri * sizeof(uint32_t));
    out = (uint32_t *)malloc(3 * (size_t)a.ntri * sizeof(uint32_t));
    tri_he = (uint32_t *)malloc((size_t)a.ntri * sizeof(uint32_t));
    for (k = 0; k < a.ntri; k++) {
        uint32_t to = k / 24 * 24 + 24 <= a.ntri ? k / 24 * 24 + k * 7 % 24 : k;
        for (j = 0; j < 3; j++) shuffled[3 * to + j] = a.tri[3 * k + (j + k) % 3];
    }
    memcpy(a.tri, shuffled, 3 * (size_t)a.ntri * sizeof(uint32_t));
    ml_encoder_config_default(&c);
    c.levels = 1; c.segment_gops = 0; c.lossless = 1; c.frame_count = a.T;
    if (encode_anim(&a, c, &m) != ML_OK) { fprintf(stderr, "encode failed\n"); exit(1); }
    B.s.data = m.data; B.s.size = m.size; B.s.cap = m.cap;
    if (!sc_split(B.s.data, B.s.size, &B.c)) { fprintf(stderr, "split failed\n"); exit(1); }
    conn = find(&B, "CONN", 0);
    if (payload(&B, conn)[0] != ML_CONN_VALENCE ||
        ml_conn_decode_full(payload(&B, conn), (uint32_t)B.c.len[conn], a.V, a.ntri, 0, out, &cd, &al) != ML_OK ||
        !cd.perm) {
        fprintf(stderr, "mkinvalid: the permutation base is not valence coded\n");
        exit(1);
    }
    /* tri_he: which input triangle (from which corner) each coded triangle is */
    for (k = 0; k < a.ntri; k++) {
        tri_he[k] = 0xFFFFFFFFu;
        for (t = 0; t < a.ntri && tri_he[k] == 0xFFFFFFFFu; t++)
            for (j = 0; j < 3; j++)
                if (a.tri[3 * t + j] == cd.perm[cd.coded_tri[3 * k]] &&
                    a.tri[3 * t + (j + 1) % 3] == cd.perm[cd.coded_tri[3 * k + 1]] &&
                    a.tri[3 * t + (j + 2) % 3] == cd.perm[cd.coded_tri[3 * k + 2]]) tri_he[k] = 3 * t + j;
    }
    ml_reader_init(&r, payload(&B, conn), B.c.len[conn]);
    ml_read_u8(&r);
    conn_size = ml_read_varint(&r);
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        ml_buffer part;
        ml_range_encoder e;
        sc_buf pl = { NULL, 0, 0 };
        ml_buffer_init(&part, &al);
        ml_renc_init(&e, &part);
        if (ml_perm_encode_broken(&e, a.V, a.ntri, cd.coded_tri, cd.perm, a.tri, tri_he, cases[i].what, &al) != ML_OK) {
            fprintf(stderr, "mkinvalid: %s: no such position in the base\n", cases[i].name);
            exit(1);
        }
        ml_renc_flush(&e);
        sc_put(&pl, payload(&B, conn), r.pos + conn_size);
        sc_put(&pl, part.data, part.size);
        replace(o, &B, conn, pl.data, pl.size);
        emit(cases[i].name, "ML_ERR_CORRUPT", at(&B, conn), "4.4", cases[i].rule, o);
        sc_free(&pl);
        ml_buffer_free(&part);
    }
    /* HEAD flag bit 1 (version 8: the vertex part alone), each rule broken once on
     * the same base (version 7, the whole permutation part) */
    {
        static const struct { unsigned version, flags; const char *name, *status, *rule; int at_conn; } flag_cases[] = {
            { 7, 2, "head_flag_triangles_before_version_8", "ML_ERR_CORRUPT", "flag bit 1 from version 8 only", 0 },
            { 8, 3, "head_flags_traversal_and_triangles", "ML_ERR_CORRUPT", "flag bit 1 only with bit 0 clear", 0 },
            { 8, 2, "conn_perm_triangle_part_after_vertex_only", "ML_ERR_CORRUPT",
              "with flag bit 1 the permutation part ends after its vertex part", 1 },
        };
        const size_t head = find(&B, "HEAD", 0);
        for (i = 0; i < sizeof(flag_cases) / sizeof(flag_cases[0]); i++) {
            sc_buf pl = { NULL, 0, 0 };
            sc_put(&pl, payload(&B, head), B.c.len[head]);
            pl.data[0] = (unsigned char)flag_cases[i].version; pl.data[1] = 0;
            pl.data[2] = (unsigned char)flag_cases[i].flags; pl.data[3] = 0;
            replace(o, &B, head, pl.data, pl.size);
            emit(flag_cases[i].name, flag_cases[i].status, at(&B, flag_cases[i].at_conn ? conn : head),
                 flag_cases[i].at_conn ? "4.4" : "3", flag_cases[i].rule, o);
            sc_free(&pl);
        }
    }
    ml_conn_decoded_free(&cd, &al);
    free(shuffled); free(out); free(tri_he); free(m.data);
    anim_free(&a);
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
    emit("head_version_0", "ML_ERR_CORRUPT", at(&A, head), "3", "format_version 1 to 4", &o);
    set_byte(&o, &A, head, 0, 10);
    emit("head_version_10", "ML_ERR_UNSUPPORTED", at(&A, head), "3", "a newer format_version is refused as unsupported", &o);
    {
        /* CONN method 2 (version 9): a clip naming another clip's CONN payload */
        base N;
        size_t nconn, nhead;
        sc_buf pl = { NULL, 0, 0 };
        make_named_base(&N);
        nhead = find(&N, "HEAD", 0); nconn = find(&N, "CONN", 0);
        set_byte(&o, &N, nhead, 0, 8);
        emit("conn_named_before_version_9", "ML_ERR_UNSUPPORTED", at(&N, nconn), "4", "CONN method 2 exists from version 9", &o);
        sc_put(&pl, payload(&N, nconn), N.c.len[nconn]);
        sc_u8(&pl, 0);
        replace(&o, &N, nconn, pl.data, pl.size);
        emit("conn_named_size_14", "ML_ERR_CORRUPT", at(&N, nconn), "4.5", "a method 2 payload is 13 bytes", &o);
        o.size = 0; sc_put(&o, N.s.data, N.s.size);
        emit("conn_named_without_mesh", "ML_ERR_NEED_MESH", at(&N, nconn), "4.5",
             "a method 2 stream decodes only with the payload it names", &o);
        sc_free(&pl);
        free(N.s.data);
    }
    set_byte(&o, &A, head, 3, 0x80);
    emit("head_flags", "ML_ERR_CORRUPT", at(&A, head), "3", "flags 0 (an undefined flag bit set)", &o);
    {
        /* byte 27 is the mode from version 3 on: reserved (0) in a version 2 HEAD */
        sc_buf pl = { NULL, 0, 0 };
        sc_put(&pl, payload(&A, head), A.c.len[head]);
        pl.data[0] = 2; pl.data[1] = 0; pl.data[27] = 1;
        replace(&o, &A, head, pl.data, pl.size);
        sc_free(&pl);
    }
    emit("head_reserved", "ML_ERR_CORRUPT", at(&A, head), "3", "reserved byte 27 is 0 before version 3", &o);
    {
        /* flag bit 1 says the permutation part has its vertices only: a triangle
         * list (method 0) has no permutation part */
        sc_buf pl = { NULL, 0, 0 };
        sc_put(&pl, payload(&A, head), A.c.len[head]);
        pl.data[0] = 8; pl.data[1] = 0; pl.data[2] = 2;
        replace(&o, &A, head, pl.data, pl.size);
        sc_free(&pl);
    }
    emit("conn_list_with_head_flag_triangles", "ML_ERR_CORRUPT", at(&A, conn), "4.1",
         "HEAD flag bit 1 needs CONN method 1", &o);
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

    perm_list_vectors(&o);

    /* ---- section 5: GOPD */
    set_u32(&o, &A, gop0, 0, 1);
    emit("gop_index_first_not_0", "ML_ERR_CORRUPT", at(&A, gop0), "5", "gop_index 0 for the first GOPD", &o);
    set_u32(&o, &A, gop1, 0, 0);
    emit("gop_index_repeated", "ML_ERR_CORRUPT", at(&A, gop1), "5", "gop_index +1 for each next GOPD", &o);
    set_u32(&o, &A, gop1, 0, 2);
    emit("gop_index_skipped", "ML_ERR_CORRUPT", at(&A, gop1), "5", "gop_index +1 for each next GOPD", &o);
    set_byte(&o, &A, gop0, 4, payload(&A, gop0)[4] | 0x10);
    emit("gop_flags_reserved_bit", "ML_ERR_CORRUPT", at(&A, gop0), "5", "flags bits 4..7 zero", &o);
    set_byte(&o, &A, gop0, 4, payload(&A, gop0)[4] | 2);
    emit("gop_lf_temporal_first_gop", "ML_ERR_CORRUPT", at(&A, gop0), "5",
         "no LF temporal flag in a segment's first GOP (nothing to predict from)", &o);
    {
        /* version 2 knows no LF temporal flag: HEAD says 2, the second GOP sets one */
        sc_buf h2 = { NULL, 0, 0 };
        set_u32(&h2, &A, head, 0, (payload(&A, head)[2] | (uint32_t)payload(&A, head)[3] << 8) << 16 | 2);
        o.size = 0;
        sc_put(&o, h2.data, at(&A, gop1));
        {
            unsigned char *g = A.s.data + at(&A, gop1);
            sc_buf pl = { NULL, 0, 0 };
            sc_put(&pl, g + 8, A.c.len[gop1]);
            pl.data[4] = (unsigned char)(pl.data[4] | 2);
            sc_chunk(&o, "GOPD", pl.data, pl.size);
            sc_free(&pl);
        }
        sc_put(&o, h2.data + at(&A, gop1) + ML_CHUNK_OVERHEAD + A.c.len[gop1],
               h2.size - at(&A, gop1) - ML_CHUNK_OVERHEAD - A.c.len[gop1]);
        emit("gop_lf_temporal_version2", "ML_ERR_CORRUPT", at(&A, gop1), "5",
             "LF temporal flags (GOPD flags bits 1..3) only from version 3", &o);
        sc_free(&h2);
    }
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

    /* ---- section 14: the basis mode. BA: a real basis-mode encode (12 vertices,
     * 260 frames, HEAD frame_count 0: segments of 256 and 4 frames) edited one rule
     * at a time; then hand-made segments over the HEAD and CONN of a real encode
     * with no triangles (H), where any vertex_count is consistent with CONN. */
    {
        base BA, H;
        size_t bh, bc, b0, b1, bt, tab0;
        uint32_t k0, j;
        hseg h;
        make_basis_base(&BA, 4, 3, 260, 0);
        bh = find(&BA, "HEAD", 0); bc = find(&BA, "CONN", 0);
        b0 = find(&BA, "BSEG", 0); b1 = find(&BA, "BSEG", 1); bt = find(&BA, "TAIL", 0);
        if (ml_get_u16(payload(&BA, b0) + 8) != 256 || ml_get_u16(payload(&BA, b1) + 8) != 4 || b0 != bc + 1) {
            fprintf(stderr, "unexpected basis segments\n");
            exit(1);
        }
        k0 = ml_get_u16(payload(&BA, b0) + 10);
        if (k0 < 1) { fprintf(stderr, "the first segment has no vector\n"); exit(1); }
        {
            /* where BSEG 0's vector table ends: its coded data's first byte */
            ml_reader r;
            ml_reader_init(&r, payload(&BA, b0), BA.c.len[b0]);
            r.pos = 12;
            for (j = 0; j < k0; j++) { (void)ml_read_u16(&r); (void)ml_read_varint(&r); (void)ml_read_u8(&r); }
            tab0 = r.pos;
        }

        /* HEAD in the basis mode (sections 3 and 14) */
        set_byte(&o, &BA, bh, 27, 2);
        emit("basis_head_mode_2", "ML_ERR_UNSUPPORTED", at(&BA, bh), "3", "mode 0 or 1 (a larger one is refused as unsupported)", &o);
        set_byte(&o, &BA, bh, 0, 2);
        emit("basis_head_version_2", "ML_ERR_CORRUPT", at(&BA, bh), "3", "mode byte 0 in versions 1 and 2 (a basis-mode HEAD marked version 2)", &o);
        set_byte(&o, &BA, bh, 0, 1);
        emit("basis_head_version_1", "ML_ERR_CORRUPT", at(&BA, bh), "3", "mode byte 0 in versions 1 and 2 (a basis-mode HEAD marked version 1)", &o);
        set_byte(&o, &BA, bh, 24, 4);
        emit("basis_head_filter_4", "ML_ERR_CORRUPT", at(&BA, bh), "3", "basis mode: filter still 0..3", &o);
        set_byte(&o, &BA, bh, 25, 9);
        emit("basis_head_levels_9", "ML_ERR_CORRUPT", at(&BA, bh), "3", "basis mode: levels still 0..8", &o);
        set_byte(&o, &BA, bh, 26, 21);
        emit("basis_head_grid_bits_21", "ML_ERR_CORRUPT", at(&BA, bh), "3", "basis mode: grid_bits still 4..20", &o);

        /* chunk order and kind */
        set_byte(&o, &BA, bh, 27, 0);
        emit("bseg_in_lifting_mode", "ML_ERR_CORRUPT", at(&BA, b0), "3", "no BSEG in the lifting mode (version 3, mode 0)", &o);
        {
            unsigned char hv[ML_HEAD_SIZE];
            memcpy(hv, payload(&BA, bh), ML_HEAD_SIZE);
            hv[0] = 2; hv[1] = 0; hv[27] = 0;
            replace(&o, &BA, bh, hv, ML_HEAD_SIZE);
            emit("bseg_in_version_2", "ML_ERR_UNSUPPORTED", at(&BA, b0), "2", "BSEG is unknown before version 3: an unknown critical chunk", &o);
        }
        insert(&o, &BA, b0, "GOPD", payload(&A, gop0), A.c.len[gop0]);
        emit("gopd_in_basis_mode", "ML_ERR_CORRUPT", at(&BA, b0), "3", "no GOPD in the basis mode", &o);
        insert(&o, &BA, b1, "GOPD", payload(&A, gop1), A.c.len[gop1]);
        emit("gopd_after_bseg", "ML_ERR_CORRUPT", at(&BA, b1), "3", "no GOPD in the basis mode (after a BSEG)", &o);
        o.size = 0; sc_signature(&o); copy_chunks(&o, &BA, bh, bh + 1); copy_chunks(&o, &BA, b0, b0 + 1);
        copy_chunks(&o, &BA, bc, bc + 1); copy_chunks(&o, &BA, b1, BA.c.count);
        emit("bseg_before_conn", "ML_ERR_CORRUPT", at(&BA, bc), "2", "CONN before any BSEG", &o);
        insert(&o, &BA, b1, "CONN", payload(&BA, bc), BA.c.len[bc]);
        emit("conn_after_bseg", "ML_ERR_CORRUPT", at(&BA, b1), "2", "CONN before any BSEG (exactly one)", &o);
        o.size = 0; sc_put(&o, BA.s.data, BA.s.size); copy_chunks(&o, &BA, b1, b1 + 1);
        emit("bseg_after_tail", "ML_ERR_TRAILING_DATA", BA.s.size, "2", "no chunk may follow TAIL (a BSEG)", &o);
        o.size = 0; sc_put(&o, BA.s.data, BA.s.size); o.data[at(&BA, b1) + 8 + 13] ^= 0x08;
        emit("bseg_crc", "ML_ERR_BAD_CRC", at(&BA, b1), "2", "a BSEG payload byte flipped: CRC mismatch", &o);

        /* the fixed fields (14.1) */
        replace(&o, &BA, b0, payload(&BA, b0), 11);
        emit("bseg_payload_11", "ML_ERR_CORRUPT", at(&BA, b0), "14", "the 12 fixed bytes are present", &o);
        set_u32(&o, &BA, b0, 0, 1);
        emit("bseg_gop_index_first_1", "ML_ERR_CORRUPT", at(&BA, b0), "14", "gop_index 0 for the first BSEG", &o);
        set_u32(&o, &BA, b1, 0, 0);
        emit("bseg_gop_index_repeated", "ML_ERR_CORRUPT", at(&BA, b1), "14", "gop_index +1 for each next BSEG", &o);
        set_u32(&o, &BA, b1, 0, 2);
        emit("bseg_gop_index_skipped", "ML_ERR_CORRUPT", at(&BA, b1), "14", "gop_index +1 for each next BSEG", &o);
        set_u32(&o, &BA, b0, 4, 1);
        emit("bseg_first_frame_first_1", "ML_ERR_CORRUPT", at(&BA, b0), "14", "first_frame 0 for the first BSEG", &o);
        set_u32(&o, &BA, b1, 4, 255);
        emit("bseg_first_frame_overlap", "ML_ERR_CORRUPT", at(&BA, b1), "14", "first_frame = the sum of the earlier S (one less)", &o);
        set_u32(&o, &BA, b1, 4, 257);
        emit("bseg_first_frame_gap", "ML_ERR_CORRUPT", at(&BA, b1), "14", "first_frame = the sum of the earlier S (one more)", &o);
        {
            unsigned char *q = (unsigned char *)malloc(BA.c.len[b0]);
            memcpy(q, payload(&BA, b0), BA.c.len[b0]);
            ml_put_u16(q + 8, 0);
            replace(&o, &BA, b0, q, BA.c.len[b0]);
            emit("bseg_frames_0", "ML_ERR_CORRUPT", at(&BA, b0), "14", "frame_count S 1..1024 (0)", &o);
            memcpy(q, payload(&BA, b1), BA.c.len[b1]);
            ml_put_u16(q + 10, 3 * 4 + 1);
            replace(&o, &BA, b1, q, BA.c.len[b1]);
            emit("bseg_vectors_over_3S_real", "ML_ERR_CORRUPT", at(&BA, b1), "14", "vector_count k <= 3S (S = 4, k = 13)", &o);
            memcpy(q, payload(&BA, b0), BA.c.len[b0]);
            q[13] |= 0x80;
            replace(&o, &BA, b0, q, BA.c.len[b0]);
            emit("bseg_packed_bit_15", "ML_ERR_CORRUPT", at(&BA, b0), "14", "packed bits 9..15 zero (bit 15)", &o);
            memcpy(q, payload(&BA, b0), BA.c.len[b0]);
            q[12] = (unsigned char)((q[12] & 0xF0) | 13);
            replace(&o, &BA, b0, q, BA.c.len[b0]);
            emit("bseg_precision_17_real", "ML_ERR_CORRUPT", at(&BA, b0), "14", "b_j 4..16 (vector 0 of a real segment made 17)", &o);
            free(q);
        }
        set_byte(&o, &BA, b0, tab0, 1);
        emit("bseg_first_coded_byte", "ML_ERR_CORRUPT", at(&BA, b0), "14", "the coded data's first byte is 0", &o);
        p.size = 0; sc_put(&p, payload(&BA, b0), BA.c.len[b0]); sc_u8(&p, 0);
        replace(&o, &BA, b0, p.data, p.size);
        emit("bseg_coded_data_longer", "ML_ERR_CORRUPT", at(&BA, b0), "14", "the coded data is consumed exactly (a byte too many)", &o);
        replace(&o, &BA, b0, payload(&BA, b0), BA.c.len[b0] - 1);
        emit("bseg_coded_data_shorter", "ML_ERR_CORRUPT", at(&BA, b0), "14", "the coded data is consumed exactly (read past its end)", &o);
        replace(&o, &BA, b0, payload(&BA, b0), tab0);
        emit("bseg_no_coded_data", "ML_ERR_CORRUPT", at(&BA, b0), "14", "the coded data is present (its first byte 0)", &o);

        /* TAIL in the basis mode (sections 6 and 14.4) */
        set_u32(&o, &BA, bt, 0, 259);
        emit("basis_tail_frame_count", "ML_ERR_CORRUPT", at(&BA, bt), "14", "TAIL frame_count = the sum of S", &o);
        set_u32(&o, &BA, bt, 4, 3);
        emit("basis_tail_gop_count", "ML_ERR_CORRUPT", at(&BA, bt), "14", "TAIL gop_count = the number of BSEG chunks", &o);
        set_u32(&o, &BA, bh, 20, 261);
        emit("basis_tail_head_frame_count", "ML_ERR_CORRUPT", at(&BA, bt), "6", "TAIL frame_count = HEAD's when that is not 0", &o);
        drop(&o, &BA, b1);
        emit("basis_bseg_missing", "ML_ERR_CORRUPT", at(&BA, b1), "14", "TAIL counts every BSEG (the second one left out)", &o);

        /* truncation inside the second segment: the first one's 256 frames come first */
        o.size = 0; sc_put(&o, BA.s.data, at(&BA, b1));
        emit("basis_trunc_before_bseg", "ML_ERR_TRUNCATED", at(&BA, b1), "14", "input ends between BSEG chunks, before TAIL", &o);
        o.size = 0; sc_put(&o, BA.s.data, at(&BA, b1) + 6);
        emit("basis_trunc_in_bseg_header", "ML_ERR_TRUNCATED", at(&BA, b1), "14", "input ends inside a BSEG's length and type", &o);
        o.size = 0; sc_put(&o, BA.s.data, at(&BA, b1) + 8 + BA.c.len[b1] / 2);
        emit("basis_trunc_in_bseg", "ML_ERR_TRUNCATED", at(&BA, b1), "14", "input ends inside a BSEG's payload", &o);

        /* hand-made segments over H (2 vertices, no triangles) */
        make_basis_base(&H, 2, 1, 4, 0);
        hseg_init(&h, 1025, 0, 2);
        emit_h("bseg_frames_1025", "ML_ERR_CORRUPT", "frame_count S 1..1024 (1025)", &H, 2, &h, -1, &o, &p);
        hseg_free(&h);
        hseg_init(&h, 1, 4, 2);
        emit_h("bseg_vectors_over_3S", "ML_ERR_CORRUPT", "vector_count k 0..3S (S = 1, k = 4)", &H, 2, &h, -1, &o, &p);
        hseg_free(&h);
        hseg_init(&h, 1, 1, 2);
        h.packed[0] = packed_of(17, 0);
        emit_h("bseg_precision_17", "ML_ERR_CORRUPT", "b_j 4..16 (17)", &H, 2, &h, -1, &o, &p);
        h.packed[0] = packed_of(4, 0) | 0x200;
        emit_h("bseg_packed_bit_9", "ML_ERR_CORRUPT", "packed bits 9..15 zero (bit 9: an exponent of 32 in 6 bits)", &H, 2, &h, -1, &o, &p);
        h.packed[0] = packed_of(4, 0);
        h.step[0] = 0;
        emit_h("bseg_step_0", "ML_ERR_CORRUPT", "step_j 1..2^24 (0)", &H, 2, &h, -1, &o, &p);
        h.step[0] = (1u << 24) + 1;
        emit_h("bseg_step_over_2_24", "ML_ERR_CORRUPT", "step_j 1..2^24 (2^24 + 1)", &H, 2, &h, -1, &o, &p);
        h.step[0] = 1;
        h.bias[0] = 16;
        emit_h("bseg_bias_16", "ML_ERR_CORRUPT", "bias_j 0..15 (16)", &H, 2, &h, -1, &o, &p);
        h.bias[0] = 0;
        {
            /* step 1 as a 6-byte varint; step 2^24 with the payload cut after it */
            static const unsigned char six[6] = { 0x81, 0x80, 0x80, 0x80, 0x80, 0x00 };
            uint64_t off;
            hseg_payload(&p, &h);
            splice(&p, 14, 1, six, 6);
            off = hstream(&o, &H, 2, &p, 1, -1);
            emit("bseg_step_varint_6_bytes", "ML_ERR_CORRUPT", off, "1", "a varint has at most 5 bytes (step_j)", &o);
            h.step[0] = 1u << 24;
            hseg_payload(&p, &h);
            p.size = 12 + 2 + 4;   /* >= 12 + 4k + 1, but the bias and the coded data are missing */
            off = hstream(&o, &H, 2, &p, 1, -1);
            emit("bseg_table_entry_cut", "ML_ERR_CORRUPT", off, "14", "the vector table is complete (a 7-byte entry cut after its step)", &o);
            h.step[0] = 1;
        }
        hseg_free(&h);
        {
            /* k = 3 (4-byte entries), the payload cut after the third entry's packed field */
            uint64_t off;
            hseg_init(&h, 1, 3, 2);
            hseg_payload(&p, &h);
            p.size = 12 + 2 * 4 + 2;
            off = hstream(&o, &H, 2, &p, 1, -1);
            emit("bseg_table_past_payload", "ML_ERR_CORRUPT", off, "14", "the k table entries fit the payload (the third one cut after packed_j)", &o);
            hseg_free(&h);
        }
        hseg_init(&h, 1, 2, 2);
        h.packed[0] = packed_of(4, 16);   /* E = 16 */
        h.packed[1] = packed_of(16, 0);   /* 16 + 16 - 0 = 32 */
        emit_h("bseg_scaled_bits_32", "ML_ERR_CORRUPT", "b_j + E - e_j <= 31 (32)", &H, 2, &h, -1, &o, &p);
        hseg_free(&h);

        /* coded values at and past their limits (14.2) */
        hseg_init(&h, 2, 0, 2);
        h.mean[0] = 1 << 24;
        emit_h("bseg_mean_2_24", "ML_ERR_CORRUPT", "|mean[i]| <= 2^24 - 1 (a first difference of 2^24)", &H, 2, &h, -1, &o, &p);
        h.mean[0] = 0; h.mean[2 * 2 - 2] = -(1 << 23); h.mean[2 * 2 - 1] = -(1 << 23);
        emit_h("bseg_mean_sum_minus_2_24", "ML_ERR_CORRUPT", "|mean[i]| <= 2^24 - 1 (the sum -2^23 - 2^23, axis y)", &H, 2, &h, -1, &o, &p);
        hseg_free(&h);
        hseg_init(&h, 2, 1, 2);   /* b_0 = 4: |beta| <= 7 */
        h.basis[0] = 8;
        emit_h("bseg_basis_over_precision", "ML_ERR_CORRUPT", "|beta_j[i]| <= 2^(b_j - 1) - 1 (8 with b_j = 4)", &H, 2, &h, -1, &o, &p);
        h.basis[0] = 0; h.basis[2] = 4; h.basis[3] = -12;   /* axis y: 4, then -8 */
        emit_h("bseg_basis_sum_minus_8", "ML_ERR_CORRUPT", "|beta_j[i]| <= 2^(b_j - 1) - 1 (the running sum 4 - 12 = -8)", &H, 2, &h, -1, &o, &p);
        hseg_free(&h);
        hseg_init(&h, 1, 1, 2);
        h.step[0] = 1u << 24;   /* limit floor(2^30 / 2^24) = 64 */
        h.coef[0] = 65;
        emit_h("bseg_coef_over_limit", "ML_ERR_CORRUPT", "|q_v| <= floor((2^30 - offset_j) / step_j) (65 > 64)", &H, 2, &h, -1, &o, &p);
        h.bias[0] = 15;        /* offset 15 * 2^20: the limit falls to 63 */
        h.coef[0] = 64;
        emit_h("bseg_coef_over_limit_bias", "ML_ERR_CORRUPT", "|q_v| <= floor((2^30 - offset_j) / step_j) (64 > 63 with bias 15)", &H, 2, &h, -1, &o, &p);
        h.bias[0] = 0;
        h.coef[0] = 64; h.coef[1] = 1;   /* vertex 1 has no earlier neighbour: q_1 = 1 + q_0 */
        emit_h("bseg_coef_chain_over_limit", "ML_ERR_CORRUPT", "vector 0 predicts from the previous vertex: q_1 = 1 + 64 > 64", &H, 2, &h, -1, &o, &p);
        hseg_free(&h);

        /* the work bound (14.4): S(V+T) alone fits, the k S V term breaks it */
        {
            const uint32_t V = 1024, S = 128;
            uint64_t work, need, off;
            hseg_init(&h, S, 4, V);
            hseg_payload(&p, &h);
            work = (uint64_t)S * V + 4ull * S * V;
            need = (work + 8191) / 8192;   /* the smallest B that meets it */
            if ((uint64_t)S * V > 8192ull * (p.size + 12) || need < p.size + 12 + 12 + 1)   /* room for a fill chunk's header */ { fprintf(stderr, "work bound setup: %zu bytes, need %llu\n", p.size, (unsigned long long)need); exit(1); }
            off = hstream(&o, &H, V, &p, S, -1);
            emit("bseg_work_bound", "ML_ERR_CORRUPT", off, "14", "S(V+T) + kSV <= 8192 B (the kSV term breaks it)", &o);
            off = hstream(&o, &H, V, &p, S, (long)(need - (p.size + 12) - 12 - 1));
            emit("bseg_work_bound_fill_short", "ML_ERR_CORRUPT", off, "14", "S(V+T) + kSV <= 8192 B (a fill chunk one byte short)", &o);
            hseg_free(&h);
        }
        free(BA.s.data); free(H.s.data);
    }

    mixed_vectors(&o);
    form16_vectors(&o);

    fclose(manifest);
    fprintf(stderr, "mkinvalid: %d streams in %s\n", written, outdir);
    SC_USE_ALL();
    (void)set_u32; (void)decode_buf;
    free(A.s.data); free(L0.s.data); free(D.s.data);
    sc_free(&o); sc_free(&p);
    return 0;
}
