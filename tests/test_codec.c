/* Library round trips: lossless is bit-exact on the grid for every filter, level
 * count, segment length and frame count; lossy error is bounded and falls as quality
 * rises; feeding in any pieces gives the same frames; truncation delivers every
 * complete frame then reports it; encoder and decoder memory is flat in the number
 * of frames and nothing leaks. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "grid.h"

/* Counting allocator: current and peak bytes. */
typedef struct counter { size_t cur, peak, calls; } counter;
static void *count_alloc(void *u, size_t n)
{
    counter *c = (counter *)u;
    size_t *p = (size_t *)malloc(n + sizeof(size_t) * 2);
    if (!p) return NULL;
    p[0] = n; c->cur += n; c->calls++;
    if (c->cur > c->peak) c->peak = c->cur;
    return p + 2;
}
static void count_free(void *u, void *ptr)
{
    counter *c = (counter *)u;
    size_t *p;
    if (!ptr) return;
    p = (size_t *)ptr - 2;
    c->cur -= p[0];
    free(p);
}

static double rms_error(const anim *a, const float *dec)
{
    double s = 0;
    size_t i, n = (size_t)a->T * a->V * 3;
    for (i = 0; i < n; i++) { double d = (double)a->xyz[i] - dec[i]; s += d * d; }
    return sqrt(s / (double)n);
}

static void test_lossless_matrix(void)
{
    uint32_t Ts[] = { 1, 2, 3, 15, 16, 17, 31, 33, 70 };
    uint32_t Ks[] = { 0, 1, 3 };
    int fi;
    uint32_t lv, ti, ki;
    for (fi = 0; fi < 4; fi++)
        for (lv = 0; lv <= 8; lv += (lv < 5 ? 1 : 3))
            for (ti = 0; ti < sizeof(Ts) / sizeof(Ts[0]); ti++)
                for (ki = 0; ki < 3; ki++) {
                    anim a;
                    ml_encoder_config c;
                    mem_out m = { 0, 0, 0 };
                    ml_grid g;
                    int32_t *want, *got;
                    uint32_t n = 0, t;
                    ml_status s;
                    anim_make(&a, 7, 5, Ts[ti], 0.3);
                    ml_encoder_config_default(&c);
                    c.filter = (ml_filter)fi; c.levels = lv; c.segment_gops = Ks[ki]; c.lossless = 1;
                    CHECK(encode_anim(&a, c, &m) == ML_OK);
                    /* expected integers: the first frame's grid */
                    {
                        float mn[3], mx[3];
                        ml_bounds_of(a.xyz, a.V, mn, mx);
                        ml_grid_from_bounds(&g, 16, mn, mx);
                    }
                    want = (int32_t *)malloc((size_t)a.T * a.V * 3 * sizeof(int32_t));
                    got = (int32_t *)calloc((size_t)a.T * a.V * 3, sizeof(int32_t));
                    for (t = 0; t < a.T; t++) ml_grid_quantize(&g, a.xyz + (size_t)t * a.V * 3, a.V, want + (size_t)t * a.V * 3);
                    s = decode_buf(m.data, m.size, 0, 0, NULL, got, a.T, &n, a.V);
                    CHECK_MSG(s == ML_OK && n == a.T, "filter %d levels %u T %u K %u: status %d frames %u",
                              fi, lv, a.T, Ks[ki], (int)s, n);
                    CHECK_MSG(memcmp(want, got, (size_t)a.T * a.V * 3 * sizeof(int32_t)) == 0,
                              "lossless mismatch filter %d levels %u T %u K %u", fi, lv, a.T, Ks[ki]);
                    free(want); free(got); free(m.data); anim_free(&a);
                }
}

static void test_lossy_and_splits(void)
{
    anim a;
    float q[] = { 30.0f, 60.0f, 90.0f };
    double prev_err = 1e30;
    size_t prev_size = 0;
    int i;
    anim_make(&a, 20, 15, 45, 0.2);
    for (i = 0; i < 3; i++) {
        ml_encoder_config c;
        mem_out m = { 0, 0, 0 };
        float *dec = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
        float *dec2 = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
        uint32_t n = 0, n2 = 0;
        double err;
        ml_encoder_config_default(&c);
        c.quality = q[i];
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        CHECK(decode_buf(m.data, m.size, 0, 0, dec, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
        err = rms_error(&a, dec);
        /* the error is bounded: below 2% of the sheet's unit extent even at q 30 */
        CHECK_MSG(err < 0.02, "quality %g rms %g", q[i], err);
        CHECK_MSG(err < prev_err && m.size > prev_size, "quality %g: error %g (prev %g), size %zu (prev %zu)",
                  q[i], err, prev_err, m.size, prev_size);
        prev_err = err; prev_size = m.size;
        /* one byte at a time and random pieces give identical frames */
        CHECK(decode_buf(m.data, m.size, 1, 0, dec2, NULL, a.T, &n2, a.V) == ML_OK && n2 == a.T);
        CHECK(memcmp(dec, dec2, (size_t)a.T * a.V * 3 * sizeof(float)) == 0);
        CHECK(decode_buf(m.data, m.size, 97, 7 + i, dec2, NULL, a.T, &n2, a.V) == ML_OK && n2 == a.T);
        CHECK(memcmp(dec, dec2, (size_t)a.T * a.V * 3 * sizeof(float)) == 0);
        free(dec); free(dec2); free(m.data);
    }
    anim_free(&a);
}

/* Every truncation: the frames delivered are an exact prefix, then truncation. */
static void test_truncation(void)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    float *full, *part;
    uint32_t n = 0, len_step;
    size_t len;
    int prefix_ok = 1, status_ok = 1, some_frames = 0;
    anim_make(&a, 6, 5, 40, 0.25);
    ml_encoder_config_default(&c);
    c.segment_gops = 1;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    full = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
    part = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
    CHECK(decode_buf(m.data, m.size, 0, 0, full, NULL, a.T, &n, a.V) == ML_OK && n == a.T);
    len_step = 1;
    for (len = 0; len < m.size; len += len_step) {
        unsigned char *cut = (unsigned char *)malloc(len + 1);
        ml_status s;
        memcpy(cut, m.data, len);
        s = decode_buf(cut, len, 0, 0, part, NULL, a.T, &n, a.V);
        if (s != ML_ERR_TRUNCATED) status_ok = 0;
        if (n > a.T || memcmp(full, part, (size_t)n * a.V * 3 * sizeof(float)) != 0) prefix_ok = 0;
        if (n > 0) some_frames = 1;
        free(cut);
    }
    CHECK_MSG(status_ok, "every truncation reports ML_ERR_TRUNCATED");
    CHECK_MSG(prefix_ok, "frames before a truncation are exact");
    CHECK(some_frames);
    free(full); free(part); free(m.data); anim_free(&a);
}

static void put32(unsigned char *p, uint32_t v) { p[0] = (unsigned char)v; p[1] = (unsigned char)(v >> 8); p[2] = (unsigned char)(v >> 16); p[3] = (unsigned char)(v >> 24); }

static void test_container_rules(void)
{
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    unsigned char *b;
    uint32_t n;
    size_t head_end;
    anim_make(&a, 5, 4, 20, 0.3);
    ml_encoder_config_default(&c);
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    b = (unsigned char *)malloc(m.size + 64);
    /* bad signature */
    memcpy(b, m.data, m.size); b[1] = 'X';
    CHECK(decode_buf(b, m.size, 0, 0, NULL, NULL, 0, &n, a.V) == ML_ERR_BAD_SIGNATURE);
    /* a flipped payload byte fails the CRC */
    memcpy(b, m.data, m.size); b[m.size / 2] ^= 0x10;
    CHECK(decode_buf(b, m.size, 0, 0, NULL, NULL, 0, &n, a.V) == ML_ERR_BAD_CRC);
    /* an unknown ancillary chunk after HEAD is skipped; a critical one is refused */
    head_end = 8 + 12 + 48;
    {
        static const unsigned char anc[] = { 2, 0, 0, 0, 'n', 'o', 't', 'e', 'h', 'i' };
        unsigned char crcbuf[4];
        unsigned long crc;
        size_t k;
        /* CRC-32 over type and payload, computed bitwise here (independent of zlib) */
        crc = 0xFFFFFFFFul;
        for (k = 4; k < sizeof(anc); k++) {
            int bit;
            crc ^= anc[k];
            for (bit = 0; bit < 8; bit++) crc = (crc >> 1) ^ (0xEDB88320ul & (0ul - (crc & 1)));
        }
        crc ^= 0xFFFFFFFFul;
        put32(crcbuf, (uint32_t)crc);
        memcpy(b, m.data, head_end);
        memcpy(b + head_end, anc, sizeof(anc));
        memcpy(b + head_end + sizeof(anc), crcbuf, 4);
        memcpy(b + head_end + sizeof(anc) + 4, m.data + head_end, m.size - head_end);
        CHECK(decode_buf(b, m.size + 14, 0, 0, NULL, NULL, 0, &n, a.V) == ML_OK && n == a.T);
        /* same chunk typed "Note" (critical): refused. Recompute its CRC. */
        {
            unsigned char crit[sizeof(anc)];
            memcpy(crit, anc, sizeof(anc)); crit[4] = 'N';
            crc = 0xFFFFFFFFul;
            for (k = 4; k < sizeof(crit); k++) {
                int bit;
                crc ^= crit[k];
                for (bit = 0; bit < 8; bit++) crc = (crc >> 1) ^ (0xEDB88320ul & (0ul - (crc & 1)));
            }
            crc ^= 0xFFFFFFFFul;
            put32(crcbuf, (uint32_t)crc);
            memcpy(b + head_end, crit, sizeof(crit));
            memcpy(b + head_end + sizeof(crit), crcbuf, 4);
            CHECK(decode_buf(b, m.size + 14, 0, 0, NULL, NULL, 0, &n, a.V) == ML_ERR_UNSUPPORTED);
        }
    }
    /* trailing bytes after TAIL */
    memcpy(b, m.data, m.size); b[m.size] = 0;
    CHECK(decode_buf(b, m.size + 1, 0, 0, NULL, NULL, a.T, &n, a.V) == ML_ERR_TRAILING_DATA && n == a.T);
    free(b); free(m.data); anim_free(&a);
}

/* Peak memory of encoding and decoding does not grow with the number of frames. */
static void test_flat_memory(void)
{
    size_t peak_enc[2], peak_dec[2];
    uint32_t Ts[2] = { 100, 1000 };
    int i;
    for (i = 0; i < 2; i++) {
        anim a;
        ml_encoder_config c;
        ml_decoder_config dc;
        counter ce = { 0, 0, 0 }, cd = { 0, 0, 0 };
        mem_out m = { 0, 0, 0 };
        ml_decoder *d;
        size_t used, pos = 0;
        float *f;
        uint32_t n = 0;
        anim_make(&a, 12, 10, Ts[i], 0.1);
        ml_encoder_config_default(&c);
        c.segment_gops = 0;  /* one segment: the hardest case for memory */
        c.allocator.alloc = count_alloc; c.allocator.free = count_free; c.allocator.user = &ce;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        CHECK(ce.cur == 0);
        peak_enc[i] = ce.peak;
        ml_decoder_config_default(&dc);
        dc.allocator.alloc = count_alloc; dc.allocator.free = count_free; dc.allocator.user = &cd;
        CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        f = (float *)malloc((size_t)a.V * 3 * sizeof(float));
        while (pos < m.size) {
            CHECK(ml_decoder_push(d, m.data + pos, m.size - pos, &used) == ML_OK);
            pos += used;
            while (ml_decoder_pull_frame(d, f, NULL) == ML_OK) n++;
        }
        CHECK(ml_decoder_finish(d) == ML_OK);
        CHECK(n == a.T);
        ml_decoder_destroy(d);
        CHECK(cd.cur == 0);
        peak_dec[i] = cd.peak;
        free(f); free(m.data); anim_free(&a);
    }
    /* the decoder's chunk buffer grows with the largest chunk, so allow 10% */
    CHECK_MSG(peak_enc[1] <= peak_enc[0] + peak_enc[0] / 10, "encoder peak %zu vs %zu", peak_enc[1], peak_enc[0]);
    CHECK_MSG(peak_dec[1] <= peak_dec[0] + peak_dec[0] / 10, "decoder peak %zu vs %zu", peak_dec[1], peak_dec[0]);
}

/* The lifting decoder's peak memory in frames of the mesh: the inverse transform's
 * window holds about 2P + 3 full frames per level and the GOPs read ahead keep
 * their high bands quantized (coef_store.h): with everything else it holds (mesh,
 * prediction layout, chunk), 44 frames' worth at 4 levels of [4,2] for this mesh
 * (bound 50), where it held 92 when every coefficient was a full frame and 52 while
 * it kept P + 1 even samples behind its output. */
static void test_window_memory(void)
{
    anim a;
    ml_encoder_config c;
    ml_decoder_config dc;
    counter cd = { 0, 0, 0 };
    mem_out m = { 0, 0, 0 };
    ml_decoder *d;
    size_t used, pos = 0, frame_bytes;
    float *f;
    uint32_t n = 0;
    anim_make(&a, 60, 50, 96, 0.1);
    frame_bytes = (size_t)a.V * 3 * sizeof(int32_t);
    ml_encoder_config_default(&c);
    c.filter = ML_FILTER_4_2;
    c.levels = 4;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    ml_decoder_config_default(&dc);
    dc.allocator.alloc = count_alloc; dc.allocator.free = count_free; dc.allocator.user = &cd;
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    f = (float *)malloc((size_t)a.V * 3 * sizeof(float));
    while (pos < m.size) {
        /* in 4 KiB pieces, frames pulled as they come (a player) */
        const size_t piece = m.size - pos < 4096 ? m.size - pos : 4096;
        CHECK(ml_decoder_push(d, m.data + pos, piece, &used) == ML_OK);
        pos += used;
        while (ml_decoder_pull_frame(d, f, NULL) == ML_OK) n++;
    }
    CHECK(ml_decoder_finish(d) == ML_OK);
    while (ml_decoder_pull_frame(d, f, NULL) == ML_OK) n++;
    CHECK(n == a.T);
    ml_decoder_destroy(d);
    CHECK_MSG(cd.peak <= 50 * frame_bytes, "decoder peak %zu bytes = %.1f frames of %u vertices", cd.peak,
              (double)cd.peak / (double)frame_bytes, a.V);
    free(f); free(m.data); anim_free(&a);
}

static void test_api_misuse(void)
{
    ml_encoder_config c;
    ml_encoder *e = NULL;
    uint32_t tri[3] = { 0, 1, 5 };
    float f[9] = { 0, 0, 0, 1, 0, 0, 0, 1, 0 };
    mem_out m = { 0, 0, 0 };
    ml_encoder_config_default(&c);
    CHECK(ml_encoder_create(&c, 3, tri, 1, &e) == ML_ERR_INVALID_ARGUMENT && e == NULL); /* no write */
    c.write = mem_write; c.write_user = &m;
    CHECK(ml_encoder_create(&c, 3, tri, 1, &e) == ML_ERR_INVALID_ARGUMENT);              /* index 5 */
    tri[2] = 2;
    c.levels = 9;
    CHECK(ml_encoder_create(&c, 3, tri, 1, &e) == ML_ERR_INVALID_ARGUMENT);
    c.levels = 2; c.grid_bits = 30;
    CHECK(ml_encoder_create(&c, 3, tri, 1, &e) == ML_ERR_INVALID_ARGUMENT);
    c.grid_bits = 16;
    CHECK(ml_encoder_create(&c, 3, tri, 1, &e) == ML_OK);
    CHECK(ml_encoder_push_frame(e, f) == ML_OK);
    f[4] = (float)(0.0 / 0.0 + 0.0 * (double)m.size);
    f[4] = f[4] != f[4] ? f[4] : (float)NAN;
    CHECK(ml_encoder_push_frame(e, f) == ML_ERR_RANGE);
    f[4] = 1e30f;
    CHECK(ml_encoder_push_frame(e, f) == ML_ERR_RANGE);
    f[4] = 3.0f;  /* off the first box but within headroom: coded */
    CHECK(ml_encoder_push_frame(e, f) == ML_OK);
    CHECK(ml_encoder_finish(e) == ML_OK);
    CHECK(ml_encoder_push_frame(e, f) == ML_ERR_STATE);
    ml_encoder_destroy(e);
    ml_encoder_destroy(NULL);
    ml_decoder_destroy(NULL);
    CHECK(ml_status_string(ML_ERR_BAD_CRC)[0] != 0 && ml_status_string((ml_status)-999)[0] != 0);
    CHECK(ml_version() == ML_VERSION_NUMBER);
    free(m.data);
}

int main(void)
{
    test_lossless_matrix();
    test_lossy_and_splits();
    test_truncation();
    test_container_rules();
    test_flat_memory();
    test_window_memory();
    test_api_misuse();
    TEST_MAIN_END("test_codec");
}
