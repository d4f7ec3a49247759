/* The basis mode end to end (format version 3, spec/format.md section 14): round
 * trips with error bounds, segmentation, targets, invalid BSEG chunks, the edges
 * of section 14's rules from both sides (hand-coded segments), truncation,
 * resilient decoding and seeking. */
#include <math.h>
#include <stdio.h>
#include <zlib.h>
#include "testutil.h"
#include "codec_util.h"
#include "bytes.h"
#include "stream_craft.h"
#include "coef_coder.h"
#include "range_coder.h"
#include "header.h"

static ml_encoder_config basis_config(uint32_t frames)
{
    ml_encoder_config c;
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_BASIS;
    c.frame_count = frames;
    return c;
}

typedef struct chunk_log { uint32_t n; char type[64][4]; uint64_t offset[64]; uint32_t size[64]; } chunk_log;

static void log_chunk(void *user, const char type[4], uint64_t offset, uint32_t size)
{
    chunk_log *l = (chunk_log *)user;
    if (l->n < 64) { memcpy(l->type[l->n], type, 4); l->offset[l->n] = offset; l->size[l->n] = size; l->n++; }
}

/* Decodes with options; returns the status at the end, frames in grid (may be
 * NULL), indices checked to increase. */
static ml_status decode_with(const unsigned char *buf, size_t size, int resilient, uint64_t seek_to,
                             chunk_log *log, int32_t *grid, uint32_t V, uint32_t *nframes, uint32_t *first_index,
                             ml_stream_info *info, uint32_t *lost)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status s = ML_OK, ps;
    int32_t *tmp = (int32_t *)malloc((size_t)V * 12 + 4);
    uint32_t idx, n = 0;
    size_t pos = 0, used;
    ml_decoder_config_default(&dc);
    dc.resilient = resilient;
    dc.on_chunk = log ? log_chunk : NULL;
    dc.chunk_user = log;
    ml_decoder_create(&dc, &d);
    *first_index = 0xFFFFFFFFu;
    if (seek_to) {
        /* header and connectivity first, then jump */
        while (pos < size && ml_decoder_get_connectivity(d, &(ml_conn_info){0}) != ML_OK) {
            s = ml_decoder_push(d, buf + pos, 1, &used);
            pos += used;
            if (s != ML_OK) break;
        }
        ml_decoder_seek(d, seek_to);
        pos = (size_t)seek_to;
    }
    while (s == ML_OK) {
        s = ml_decoder_push(d, buf + pos, size - pos, &used);
        pos += used;
        while ((ps = ml_decoder_pull_frame_grid(d, tmp, &idx)) == ML_OK) {
            if (*first_index == 0xFFFFFFFFu) *first_index = idx;
            if (grid) memcpy(grid + (size_t)n * V * 3, tmp, (size_t)V * 12);
            n++;
        }
        if (pos == size) break;
    }
    if (s == ML_OK) s = ml_decoder_finish(d);
    while ((ps = ml_decoder_pull_frame_grid(d, tmp, &idx)) == ML_OK) {
        if (grid) memcpy(grid + (size_t)n * V * 3, tmp, (size_t)V * 12);
        n++;
    }
    if (s == ML_OK && ps != ML_END) s = ps;
    if (info) ml_decoder_get_info(d, info);
    if (lost) *lost = ml_decoder_frames_lost(d);
    *nframes = n;
    ml_decoder_destroy(d);
    free(tmp);
    return s;
}

/* The payload of the i-th chunk of type `type` in a stream: offset of its length field. */
static size_t find_chunk(const mem_out *m, const char *type, int which)
{
    size_t pos = 8;
    while (pos + 12 <= m->size) {
        const uint32_t len = ml_get_u32(m->data + pos);
        if (memcmp(m->data + pos + 4, type, 4) == 0 && which-- == 0) return pos;
        pos += 12 + (size_t)len;
    }
    return 0;
}

/* A copy of m with a change made by `edit` to the first BSEG, CRC fixed. */
static ml_status decode_edited(const mem_out *m, const anim *a, int what)
{
    unsigned char *c = (unsigned char *)malloc(m->size);
    size_t at, tab;
    uint32_t n, first;
    ml_status s;
    memcpy(c, m->data, m->size);
    at = find_chunk(m, "BSEG", 0);
    /* the vector table: after the form fields from version 6 */
    tab = at + 8 + (m->data[16] >= 6 ? 14 : 12);
    switch (what) {
    case 0: ml_put_u16(c + at + 8 + 10, 3 * ml_get_u16(c + at + 8 + 8) + 1); break;  /* k > 3S */
    case 1: ml_put_u16(c + at + 8 + 8, 0); break;                                  /* S = 0 */
    case 2: c[tab + 1] |= 0x80; break;                                             /* packed bit 15 */
    case 3: c[at + 8 + 4] ^= 1; break;                                             /* first_frame */
    case 4: c[at + 8] ^= 1; break;                                                 /* gop_index */
    case 5: c[tab] = (uint8_t)((c[tab] & 0xF0) | 13); break;                       /* b_j = 17 */
    case 6: c[tab + 2] = 0; break;                                                 /* step 0 (one-byte varint) */
    case 7: c[16 + 27] = 1; c[16] = 2; break;                                      /* mode byte in version 2 */
    case 8: c[16 + 27] = 3; break;                                                 /* HEAD mode 3 */
    case 9: c[16 + 27] = 0; break;                                                 /* BSEG in the lifting mode */
    case 10: c[16] = 2; c[16 + 27] = 0; break;                                     /* BSEG in a version 2 stream */
    default: { /* the coded data one byte short */
        const uint32_t len = ml_get_u32(c + at);
        memmove(c + at + 8 + len - 1, c + at + 8 + len, m->size - (at + 8 + len));
        ml_put_u32(c + at, len - 1);
        sc_fix_crc(c + at);
        s = decode_with(c, m->size - 1, 0, 0, NULL, NULL, a->V, &n, &first, NULL, NULL);
        free(c);
        return s;
    }
    }
    if (what >= 7) sc_fix_crc(c + 8);    /* HEAD, right after the signature */
    else sc_fix_crc(c + at);
    s = decode_with(c, m->size, 0, 0, NULL, NULL, a->V, &n, &first, NULL, NULL);
    free(c);
    return s;
}

/* ---- hand-coded segments: each rule of section 14 at its edge (valid) and one
 * step past it (invalid; tests/vectors/invalid has these too, from tools/mkinvalid) */

#define HS_MAXK 64
typedef struct hseg {
    uint32_t S, k, V;
    int v6;                         /* a version 6 stream: form fields after k */
    uint32_t form, shifts;
    uint32_t packed[HS_MAXK], step[HS_MAXK], bias[HS_MAXK];
    int32_t *mean, *basis, *coef;   /* 3S mean differences, k x 3S basis differences, k x V residuals */
} hseg;

static void hseg_init(hseg *h, uint32_t S, uint32_t k, uint32_t V)
{
    uint32_t j;
    memset(h, 0, sizeof(*h));
    h->S = S; h->k = k; h->V = V;
    if (k > HS_MAXK) abort();
    for (j = 0; j < HS_MAXK; j++) h->step[j] = 1;
    h->mean = (int32_t *)calloc(3 * (size_t)S, sizeof(int32_t));
    h->basis = (int32_t *)calloc((size_t)k * 3 * S + 1, sizeof(int32_t));
    h->coef = (int32_t *)calloc((size_t)k * V + 1, sizeof(int32_t));
}
static void hseg_free(hseg *h) { free(h->mean); free(h->basis); free(h->coef); }
static uint32_t packed_of(uint32_t b, uint32_t e) { return (b - 4) | (e << 4); }

/* A version-3 basis stream of V vertices and no triangles holding the one segment
 * h (frame_count 0 in HEAD), with a fill chunk of `fill` bytes before it when
 * fill >= 0, into o. */
static void hseg_stream(const hseg *h, long fill, sc_buf *o)
{
    const ml_allocator def = ml_allocator_resolve(NULL);
    ml_stream_info info;
    sc_buf p = { NULL, 0, 0 };
    ml_buffer buf;
    ml_range_encoder e;
    ml_coef_model m;
    unsigned char t[8];
    uint32_t j, a;
    sc_u32(&p, 0); sc_u32(&p, 0); sc_u16(&p, h->S); sc_u16(&p, h->k);
    if (h->v6) { sc_u8(&p, h->form); sc_u8(&p, h->shifts); }
    for (j = 0; j < h->k; j++) { sc_u16(&p, h->packed[j]); sc_varint(&p, h->step[j]); sc_u8(&p, h->bias[j]); }
    ml_buffer_init(&buf, &def);
    ml_renc_init(&e, &buf);
    for (a = 0; a < 3; a++) { ml_coef_model_init(&m); ml_coef_encode(&e, &m, h->mean + (size_t)a * h->S, 1, h->S); }
    for (j = 0; j < h->k; j++) { ml_coef_model_init(&m); ml_coef_encode(&e, &m, h->basis + (size_t)j * 3 * h->S, 1, 3 * h->S); }
    for (j = 0; j < h->k; j++) { ml_coef_model_init(&m); ml_coef_encode(&e, &m, h->coef + (size_t)j * h->V, 1, h->V); }
    ml_renc_flush(&e);
    sc_put(&p, buf.data, buf.size);
    ml_buffer_free(&buf);
    sc_head_info(&info, h->V, 0, 0, 0);
    info.mode = ML_MODE_BASIS;
    info.format_version = h->v6 ? 6 : 4;   /* 4: the BSEG layout of versions 3 to 5 (no form fields) */
    o->size = 0;
    sc_signature(o);
    sc_head(o, &info);
    sc_conn(o, NULL, 0);
    if (fill >= 0) {
        unsigned char *z = (unsigned char *)calloc((size_t)fill + 1, 1);
        sc_chunk(o, "fill", z, (size_t)fill);
        free(z);
    }
    sc_chunk(o, "BSEG", p.data, p.size);
    ml_put_u32(t, h->S); ml_put_u32(t + 4, 1);
    sc_chunk(o, "TAIL", t, 8);
    sc_free(&p);
}

/* hseg_stream decoded whole into grid (S frames). Returns the status. */
static ml_status hseg_decode(const hseg *h, long fill, int32_t *grid, uint32_t *frames)
{
    sc_buf o = { NULL, 0, 0 };
    ml_status s;
    hseg_stream(h, fill, &o);
    s = decode_buf(o.data, o.size, 0, 0, NULL, grid, h->S, frames, h->V);
    sc_free(&o);
    return s;
}

/* hseg_stream (fill as there) decoded with the frames limit max_frames and the
 * memory limit max_memory: the final status. */
static ml_status hseg_decode_limits(const hseg *h, long fill, uint32_t max_frames, uint64_t max_memory)
{
    sc_buf o = { NULL, 0, 0 };
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status s;
    size_t used, pos = 0;
    int32_t *f = (int32_t *)malloc((size_t)h->V * 12);
    hseg_stream(h, fill, &o);
    ml_decoder_config_default(&dc);
    dc.max_frames = max_frames;
    dc.max_memory_bytes = max_memory;
    if (ml_decoder_create(&dc, &d) != ML_OK) { free(f); sc_free(&o); return ML_ERR_OUT_OF_MEMORY; }
    /* push takes no byte while a frame is pending: pull between pushes */
    do {
        s = ml_decoder_push(d, o.data + pos, o.size - pos, &used);
        pos += used;
        while (ml_decoder_pull_frame_grid(d, f, NULL) == ML_OK) {}
    } while (s == ML_OK && pos < o.size);
    if (s == ML_OK) s = ml_decoder_finish(d);
    ml_decoder_destroy(d);
    free(f);
    sc_free(&o);
    return s;
}

/* Version 6's 16-bit form at its edges (section 14.3.1), one frame of one vertex:
 * vector j has b = 16, e = E, so B' = beta; W = floor((step beta + 2^(h-1)) / 2^h). */
static void test_form16_edges(void)
{
    int32_t g[3];
    uint32_t n, j;
    hseg h;
    /* |W| <= 32767: step 1, beta 32767, h 0 (G = E + u = 1 + 0) valid; step 2, beta
     * 16384 gives 32768 */
    hseg_init(&h, 1, 1, 1);
    h.v6 = 1; h.form = 1; h.shifts = 0;
    h.packed[0] = packed_of(16, 1); h.step[0] = 1; h.basis[0] = 32767; h.coef[0] = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && n == 1 && g[0] == 16384);   /* floor((32767 + 1) / 2) */
    h.step[0] = 2; h.basis[0] = 16384;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    /* ... and h 1 brings it back: W = floor((32768 + 1) / 2) = 16384, G = 0 is invalid */
    h.shifts = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.packed[0] = packed_of(16, 2);   /* E = 2: G = 1 */
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == 8192);   /* floor((16384 + 1) / 2) */
    /* G <= 31: E = 31, u = 0, h = 0 valid (1 * 1 / 2^31 rounds to 0); u = 1 makes 32 */
    h.packed[0] = packed_of(16, 31); h.step[0] = 1; h.basis[0] = 1; h.shifts = 0;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == 0);
    h.shifts = 1u << 5;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    /* u 0..4: 5 is invalid */
    h.packed[0] = packed_of(16, 1); h.shifts = 5u << 5;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    /* the coefficient limit: u = 4: |q| <= floor((32767 - o) / 16) = 2047 (o = bias <= 15) */
    h.packed[0] = packed_of(16, 4); h.shifts = 4u << 5; h.basis[0] = 1; h.coef[0] = 2047;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == 128);   /* c = 32752, G = 8: 32752 / 256 = 127.9 */
    h.coef[0] = -2048;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.coef[0] = 2047; h.bias[0] = 15;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == 128);    /* c = 32752 + 15 = 32767 */
    h.coef[0] = -2046;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == -128);   /* c = -(32736 + 15) */
    /* form 0 with shifts, form 2 */
    h.form = 0; h.shifts = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.form = 2; h.shifts = 0;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);
    /* sums modulo 2^32: three vectors of c = 32752 (q 2047, u 4) and W = 32767 sum to
     * 3 * 1073184784 = 3219554352, above 2^31: A = 3219554352 - 2^32 = -1075412944,
     * G = E + u = 4 + 4: r = floor((A + 128) / 256) = -4200832 */
    hseg_init(&h, 1, 3, 1);
    h.v6 = 1; h.form = 1; h.shifts = 4u << 5;
    for (j = 0; j < 3; j++) {
        h.packed[j] = packed_of(16, 4); h.step[j] = 1; h.basis[(size_t)j * 3] = 32767;
        h.coef[j] = 2047;   /* vector 0 chains from the previous vertex (none: 0), the others from 0 */
    }
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == -4200832 && g[1] == 0 && g[2] == 0);
    hseg_free(&h);
}

static void test_edges(void)
{
    int32_t *g = (int32_t *)malloc((size_t)1025 * 3 * 1024 * sizeof(int32_t));
    uint32_t n;
    hseg h;
    const int32_t GMAX = (1 << 24) - 1;
    SC_USE_ALL();

    /* S: 1024 frames (k = 0: the mean alone) and 1025 */
    hseg_init(&h, 1024, 0, 2);
    h.mean[1023] = 5;   /* axis x, the last frame */
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && n == 1024 && g[1023 * 6] == 5 && g[1023 * 6 + 3] == 5 && g[1022 * 6] == 0);
    hseg_free(&h);
    hseg_init(&h, 1025, 0, 2);
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT && n == 0);
    hseg_free(&h);

    /* k: 3S and 3S + 1 */
    hseg_init(&h, 1, 3, 2);
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && n == 1);
    hseg_free(&h);
    hseg_init(&h, 1, 4, 2);
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* b_j = 16 (|beta| up to 2^15 - 1) and e_j = 31: one vector, E = 31.
     * acc = 65536 * 32767, r = floor((acc + 2^30) / 2^31) = 1 for vertex 0;
     * vertex 1's residual -65536 undoes the previous-vertex prediction: q_1 = 0 */
    hseg_init(&h, 1, 1, 2);
    h.packed[0] = packed_of(16, 31);
    h.basis[0] = 32767;
    h.coef[0] = 65536; h.coef[1] = -65536;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && n == 1);
    CHECK_MSG(g[0] == 1 && g[1] == 0 && g[2] == 0 && g[3] == 0, "E = 31: %d %d %d %d", g[0], g[1], g[2], g[3]);
    h.basis[0] = 32768;   /* past 2^(b_j - 1) - 1 */
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.basis[0] = -32767;  /* the negative edge: r = floor((2^30 - 65536 * 32767) / 2^31) = -1 (a floor, not a truncation) */
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && g[0] == -1);
    h.basis[0] = -32768;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.basis[0] = 0;
    h.packed[0] = packed_of(16, 31) + 1;   /* b_j = 17 */
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* b_j + E - e_j: 31 allowed, 32 not */
    hseg_init(&h, 1, 2, 2);
    h.packed[0] = packed_of(4, 15);
    h.packed[1] = packed_of(16, 0);
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK);
    h.packed[0] = packed_of(4, 16);
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* step 2^24 and bias 15: |q| up to floor((2^30 - 15 * 2^20) / 2^24) = 63, whose
     * coefficient 63 * 2^24 + 15 * 2^20 times beta 1 (E = 0) is clamped to 2^24 - 1 */
    hseg_init(&h, 1, 1, 2);
    h.step[0] = 1u << 24; h.bias[0] = 15;
    h.basis[0] = 1; h.basis[1] = -1;
    h.coef[0] = 63; h.coef[1] = -63;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK);
    CHECK_MSG(g[0] == GMAX && g[1] == -GMAX && g[3] == 0, "clamped: %d %d %d", g[0], g[1], g[3]);
    h.coef[0] = 64;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.coef[0] = 63; h.bias[0] = 16;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.bias[0] = 15; h.step[0] = (1u << 24) + 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    h.step[0] = 0;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* the mean: +-(2^24 - 1) decode to themselves, 2^24 is refused */
    hseg_init(&h, 2, 0, 2);
    h.mean[0] = GMAX; h.mean[1] = -GMAX;   /* axis x: 2^24 - 1, then 0 */
    h.mean[2] = -GMAX;                      /* axis y: -(2^24 - 1) twice */
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK && n == 2);
    CHECK(g[0] == GMAX && g[1] == -GMAX && g[6] == 0 && g[7] == -GMAX && g[3] == GMAX);
    h.mean[1] = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* the basis restarts at each axis block: 7 at the end of x, 7 again at y's start
     * (14 if the sum ran on, past b_j = 4's 7) */
    hseg_init(&h, 2, 1, 2);
    h.basis[1] = 7; h.basis[2] = 7; h.basis[3] = -14;
    h.coef[0] = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK);
    CHECK_MSG(g[0] == 0 && g[6] == 7 && g[1] == 7 && g[7] == -7, "basis: %d %d %d %d", g[0], g[6], g[1], g[7]);
    h.basis[2] = 8;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* the previous-vertex fallback is for vector 0 only: residuals 64, 1 at step 2^24
     * (limit 64) are q = 64, 1 for vector 1 and q = 64, 65 for vector 0 */
    hseg_init(&h, 1, 2, 2);
    h.step[0] = h.step[1] = 1u << 24;
    h.coef[2] = 64; h.coef[3] = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_OK);
    h.coef[0] = 64; h.coef[1] = 1;
    CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
    hseg_free(&h);

    /* limits (section 14.4): first_frame + S counts against the frames limit, and
     * the basis and coefficients (about 4 k (n + V) bytes) against the memory limit */
    hseg_init(&h, 256, 3, 64);
    CHECK(hseg_decode_limits(&h, -1, 256, (uint64_t)1 << 30) == ML_OK);
    CHECK(hseg_decode_limits(&h, -1, 255, (uint64_t)1 << 30) == ML_ERR_LIMIT);
    hseg_free(&h);
    {
        /* the smallest memory limit (to 4 KiB) that holds a segment of 48 vectors
         * over 4096 vertices (768 KiB of coefficients alone) passes, 4 KiB less is
         * refused as a limit; a fill chunk meets the work bound */
        uint64_t lo = 0, hi = (uint64_t)1 << 26;
        hseg_init(&h, 16, 48, 4096);
        CHECK(hseg_decode_limits(&h, 512, 0xFFFFFFFFu, hi) == ML_OK);
        while (hi - lo > 4096) {
            const uint64_t mid = lo + (hi - lo) / 2;
            if (hseg_decode_limits(&h, 512, 0xFFFFFFFFu, mid) == ML_OK) hi = mid; else lo = mid;
        }
        CHECK_MSG(hi > (uint64_t)48 * 4096 * 4, "memory limit %llu holds 48 x 4096 coefficients", (unsigned long long)hi);
        CHECK(hseg_decode_limits(&h, 512, 0xFFFFFFFFu, lo) == ML_ERR_LIMIT);
        fprintf(stderr, "edges: a 16-frame segment of 48 vectors over 4096 vertices needs a memory limit of %llu bytes\n",
                (unsigned long long)hi);
        hseg_free(&h);
    }

    /* the work bound S(V+T) + kSV <= 8192 B: a fill chunk of exactly the missing bytes
     * passes, one byte less fails */
    {
        long lo = 0, fill;
        hseg_init(&h, 128, 4, 1024);
        for (fill = 0; fill < 4096; fill++)
            if (hseg_decode(&h, fill, g, &n) == ML_OK) break;
        CHECK_MSG(fill > 0 && fill < 4096 && n == 128, "work bound: passes with fill %ld", fill);
        lo = fill - 1;
        CHECK(hseg_decode(&h, lo, g, &n) == ML_ERR_CORRUPT && n == 0);
        CHECK(hseg_decode(&h, -1, g, &n) == ML_ERR_CORRUPT);
        hseg_free(&h);
        fprintf(stderr, "edges: the work bound needs a fill of %ld bytes\n", fill);
    }
    free(g);
}

/* A mesh above the covariance's vertex budget (16384): the covariance comes from
 * every second vertex, scaled to the whole mesh; the KG target still holds on the
 * decoded frames. */
static void test_large_mesh(void)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    ml_stream_info info;
    float *dec;
    uint32_t n, first;
    double kg, mx;
    anim_make(&a, 131, 129, 12, 0.2);   /* 16899 vertices */
    dec = (float *)malloc((size_t)a.T * a.V * 12);
    c = basis_config(a.T);
    c.target = ML_TARGET_KG_ERROR;
    c.target_value = 0.5;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    CHECK(decode_buf(m.data, m.size, 0, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
    CHECK(decode_with(m.data, m.size, 0, 0, NULL, NULL, a.V, &n, &first, &info, NULL) == ML_OK);
    kg = anim_kg_error(&a, dec, a.T, info.grid_step, &mx);
    CHECK_MSG(kg > 0.4 && kg < 0.52, "large mesh: KG %.4f%% for a target of 0.5%%", kg);
    free(m.data);
    free(dec);
    anim_free(&a);
}

int main(void)
{
    anim a;
    ml_encoder_config c;
    ml_stream_info info;
    float *dec;
    int32_t *g1, *g2;
    uint32_t n, first, lost, i;
    double kg50, kg90, mx;
    mem_out m50 = { 0, 0, 0 }, m90 = { 0, 0, 0 }, ml = { 0, 0, 0 }, mr = { 0, 0, 0 };
    (void)decode_buf;
    test_large_mesh();

    anim_make(&a, 24, 20, 120, 0.15);
    dec = (float *)malloc((size_t)a.T * a.V * 12);
    g1 = (int32_t *)malloc((size_t)600 * a.V * 12);
    g2 = (int32_t *)malloc((size_t)600 * a.V * 12);

    /* configuration: lossy only, no two-slope plan (two passes go through a lambda) */
    {
        ml_encoder *e;
        c = basis_config(a.T);
        c.write = mem_write; c.write_user = &m50;
        c.lossless = 1;
        CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
        c.lossless = 0; c.target = ML_TARGET_PLAN;
        CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
        c.target = ML_TARGET_QUALITY; c.mode = (ml_mode)3;   /* 2 is the mixed mode */
        CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
    }

    /* round trips: quality 50 and 90, whole and byte by byte */
    c = basis_config(a.T);
    CHECK(encode_anim(&a, c, &m50) == ML_OK);
    c.quality = 90;
    CHECK(encode_anim(&a, c, &m90) == ML_OK);
    CHECK(decode_buf(m50.data, m50.size, 0, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
    CHECK(decode_with(m50.data, m50.size, 0, 0, NULL, NULL, a.V, &n, &first, &info, NULL) == ML_OK);
    /* (the mesh keeps its input order: version 7's permutation part) */
    CHECK(info.format_version == ML_FORMAT_VERSION_PERMUTATION && info.mode == ML_MODE_BASIS);
    kg50 = anim_kg_error(&a, dec, a.T, info.grid_step, &mx);
    CHECK_MSG(kg50 > 0.0 && kg50 < 1.0, "KG %g%% at quality 50", kg50);
    CHECK(decode_buf(m90.data, m90.size, 1, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
    kg90 = anim_kg_error(&a, dec, a.T, info.grid_step, &mx);
    CHECK_MSG(kg90 < kg50 / 4 && mx < 8.0, "KG %g%% (quality 50: %g%%), max %g steps at quality 90", kg90, kg50, mx);
    CHECK(m90.size > m50.size);
    CHECK(decode_buf(m90.data, m90.size, 0, 0, NULL, g1, a.T, &n, a.V) == ML_OK);
    CHECK(decode_buf(m90.data, m90.size, 17, 5, NULL, g2, a.T, &n, a.V) == ML_OK);
    CHECK(memcmp(g1, g2, (size_t)a.T * a.V * 12) == 0);
    /* the lifting mode writes version 4 (its streams have not changed since), but
     * for a stream that keeps the input order: version 7 (its permutation part) */
    c = basis_config(a.T);
    c.mode = ML_MODE_LIFTING;
    c.reorder = 1;
    CHECK(encode_anim(&a, c, &ml) == ML_OK);
    CHECK(decode_with(ml.data, ml.size, 0, 0, NULL, NULL, a.V, &n, &first, &info, NULL) == ML_OK);
    CHECK(info.format_version == ML_FORMAT_VERSION_SINGLE_MODE && info.mode == ML_MODE_LIFTING && n == a.T);
    free(ml.data);
    memset(&ml, 0, sizeof(ml));
    c.reorder = 0;
    CHECK(encode_anim(&a, c, &ml) == ML_OK);
    CHECK(decode_with(ml.data, ml.size, 0, 0, NULL, NULL, a.V, &n, &first, &info, NULL) == ML_OK);
    CHECK(info.format_version == ML_FORMAT_VERSION_PERMUTATION && info.mode == ML_MODE_LIFTING && n == a.T);
    fprintf(stderr, "basis q50 %zu bytes KG %.4f%%, q90 %zu bytes KG %.4f%%, lifting q50 %zu bytes\n", m50.size, kg50,
            m90.size, kg90, ml.size);

    /* invalid chunks */
    /* (edit 10 makes the stream version 2, whose permutation part is another: it is
     * made on a stream without one, so that BSEG is what the decoder refuses) */
    c = basis_config(a.T);
    c.reorder = 1;
    CHECK(encode_anim(&a, c, &mr) == ML_OK);
    for (i = 0; i <= 11; i++) {
        const ml_status s = decode_edited(i == 10 ? &mr : &m50, &a, (int)i);
        const ml_status want = (i == 8 || i == 10) ? ML_ERR_UNSUPPORTED : ML_ERR_CORRUPT;
        CHECK_MSG(s == want, "edit %u: %s", i, ml_status_string(s));
    }

    test_edges();
    test_form16_edges();

    /* the basis mode's HEAD fields filter, levels and segment_gops at their edges say
     * nothing about the coding: the same frames */
    {
        unsigned char *c = (unsigned char *)malloc(m90.size);
        memcpy(c, m90.data, m90.size);
        c[16 + 24] = 3; c[16 + 25] = 8; ml_put_u32(c + 16 + 28, 0xFFFFFFFFu);
        sc_fix_crc(c + 8);
        CHECK(decode_buf(m90.data, m90.size, 0, 0, NULL, g1, a.T, &n, a.V) == ML_OK);
        CHECK(decode_buf(c, m90.size, 0, 0, NULL, g2, a.T, &n, a.V) == ML_OK && n == a.T);
        CHECK(memcmp(g1, g2, (size_t)a.T * a.V * 12) == 0);
        free(c);
    }

    /* segments: 600 frames known -> 3 x 200; unknown -> 256, 256, 88 */
    {
        anim b;
        mem_out mk = { 0, 0, 0 }, mu = { 0, 0, 0 };
        chunk_log log;
        uint32_t bsegs = 0, full;
        anim_make(&b, 8, 6, 600, 0.05);
        CHECK(encode_anim(&b, basis_config(600), &mk) == ML_OK);
        CHECK(encode_anim(&b, basis_config(0), &mu) == ML_OK);
        memset(&log, 0, sizeof(log));
        CHECK(decode_with(mk.data, mk.size, 0, 0, &log, g1, b.V, &full, &first, NULL, NULL) == ML_OK && full == 600);
        for (i = 0; i < log.n; i++) if (memcmp(log.type[i], "BSEG", 4) == 0) bsegs++;
        CHECK(bsegs == 3);
        {
            const size_t at = find_chunk(&mk, "BSEG", 1);
            CHECK(at && ml_get_u16(mk.data + at + 8 + 8) == 200 && ml_get_u32(mk.data + at + 8 + 4) == 200);
        }
        {
            const size_t at = find_chunk(&mu, "BSEG", 2);
            CHECK(at && ml_get_u16(mu.data + at + 8 + 8) == 88 && ml_get_u32(mu.data + at + 8 + 4) == 512);
        }
        /* seeking to the second segment */
        {
            const uint64_t off = find_chunk(&mk, "BSEG", 1);
            CHECK(decode_with(mk.data, mk.size, 0, off, NULL, g2, b.V, &n, &first, NULL, NULL) == ML_OK);
            CHECK(first == 200 && n == 400);
            CHECK(memcmp(g2, g1 + (size_t)200 * b.V * 3, (size_t)400 * b.V * 12) == 0);
        }
        /* resilient: the second segment damaged */
        {
            const size_t at = find_chunk(&mk, "BSEG", 1);
            mk.data[at + 40] ^= 0x55;
            CHECK(decode_with(mk.data, mk.size, 0, 0, NULL, NULL, b.V, &n, &first, NULL, NULL) == ML_ERR_BAD_CRC && n == 200);
            CHECK(decode_with(mk.data, mk.size, 1, 0, NULL, g2, b.V, &n, &first, NULL, &lost) == ML_OK);
            CHECK_MSG(n == 400 && lost == 200, "%u frames, %u lost", n, lost);
            CHECK(memcmp(g2, g1, (size_t)200 * b.V * 12) == 0);
            CHECK(memcmp(g2 + (size_t)200 * b.V * 3, g1 + (size_t)400 * b.V * 3, (size_t)200 * b.V * 12) == 0);
            mk.data[at + 40] ^= 0x55;
        }
        /* truncated inside the third segment: the first two are delivered */
        {
            const size_t at = find_chunk(&mk, "BSEG", 2);
            CHECK(decode_with(mk.data, at + 30, 0, 0, NULL, NULL, b.V, &n, &first, NULL, NULL) == ML_ERR_TRUNCATED);
            CHECK(n == 400);
        }
        /* targets: KG error and rate */
        {
            mem_out mt = { 0, 0, 0 };
            float *bd = (float *)malloc((size_t)600 * b.V * 12);
            double kg, bpvf;
            ml_encoder_config t = basis_config(600);
            t.target = ML_TARGET_KG_ERROR;
            t.target_value = 0.5;
            CHECK(encode_anim(&b, t, &mt) == ML_OK);
            CHECK(decode_buf(mt.data, mt.size, 0, 0, bd, NULL, 600, &n, b.V) == ML_OK);
            CHECK(decode_with(mt.data, mt.size, 0, 0, NULL, NULL, b.V, &n, &first, &info, NULL) == ML_OK);
            kg = anim_kg_error(&b, bd, 600, info.grid_step, &mx);
            CHECK_MSG(fabs(kg / 0.5 - 1.0) < 0.1, "KG target 0.5%%: %g%%", kg);
            free(mt.data);
            memset(&mt, 0, sizeof(mt));
            t.target = ML_TARGET_RATE;
            t.target_value = 2.0;
            CHECK(encode_anim(&b, t, &mt) == ML_OK);
            bpvf = 8.0 * (double)mt.size / (600.0 * b.V);
            CHECK_MSG(fabs(bpvf / 2.0 - 1.0) < 0.05, "rate target 2: %g bpvf", bpvf);
            fprintf(stderr, "targets: KG 0.5%% -> %.4f%%, rate 2 -> %.4f bpvf\n", kg, bpvf);
            free(mt.data);
            free(bd);
        }
        free(mk.data); free(mu.data);
        anim_free(&b);
    }
    free(m50.data); free(m90.data); free(ml.data); free(mr.data);
    free(dec); free(g1); free(g2);
    anim_free(&a);
    TEST_MAIN_END("test_basis_mode");
}
