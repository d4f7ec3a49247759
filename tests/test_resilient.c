/* Resilient decoding (ml_decoder_config.resilient, spec section 13): damaged chunks
 * are skipped up to the next segment, the frames lost are reported, and every frame
 * delivered is exactly the frame a clean decode gives for that index, however the
 * input is split into pieces. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"

#define MAX_DAMAGES 8

typedef struct result {
    ml_status status;
    uint32_t count;           /* frames delivered */
    uint32_t *index;          /* their indices */
    int32_t *grid;            /* their integers */
    ml_damage damage[MAX_DAMAGES];
    int damages;
    uint32_t lost;            /* ml_decoder_frames_lost */
    char error_chunk[5];
    uint64_t error_offset;
} result;

static void on_damage(void *user, const ml_damage *dmg)
{
    result *r = (result *)user;
    if (r->damages < MAX_DAMAGES) r->damage[r->damages] = *dmg;
    r->damages++;
}

/* Decodes buf (resilient or not), fed whole (piece 0), byte by byte (1) or in
 * pseudo-random pieces of 1..piece bytes. */
static void decode(const unsigned char *buf, size_t size, int resilient, size_t piece, uint32_t V,
                   uint32_t max_frames, result *r)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0;
    uint64_t seed = 12345;
    int32_t *tmp = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t));
    ml_status s = ML_OK;
    memset(r, 0, sizeof(*r));
    r->index = (uint32_t *)malloc(max_frames * sizeof(uint32_t));
    r->grid = (int32_t *)malloc((size_t)max_frames * V * 3 * sizeof(int32_t));
    ml_decoder_config_default(&dc);
    dc.resilient = resilient;
    dc.on_damage = on_damage;
    dc.damage_user = r;
    if (ml_decoder_create(&dc, &d) != ML_OK) { r->status = ML_ERR_OUT_OF_MEMORY; free(tmp); return; }
    for (;;) {
        uint32_t idx;
        size_t want = size - pos, used = 0;
        if (piece == 1 && want) want = 1;
        else if (piece > 1 && want) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            want = 1 + (size_t)((seed >> 33) % piece);
            if (want > size - pos) want = size - pos;
        }
        if (want) { s = ml_decoder_push(d, buf + pos, want, &used); pos += used; }
        while (ml_decoder_pull_frame_grid(d, tmp, &idx) == ML_OK) {
            if (r->count < max_frames) {
                r->index[r->count] = idx;
                memcpy(r->grid + (size_t)r->count * V * 3, tmp, (size_t)V * 3 * sizeof(int32_t));
            }
            r->count++;
        }
        if (s != ML_OK || pos == size) break;
    }
    {
        ml_status fs = ml_decoder_finish(d), ps;
        uint32_t idx;
        while ((ps = ml_decoder_pull_frame_grid(d, tmp, &idx)) == ML_OK) {
            if (r->count < max_frames) {
                r->index[r->count] = idx;
                memcpy(r->grid + (size_t)r->count * V * 3, tmp, (size_t)V * 3 * sizeof(int32_t));
            }
            r->count++;
        }
        r->status = s != ML_OK ? s : (ps == ML_END ? ML_OK : ps);
        (void)fs;
    }
    r->lost = ml_decoder_frames_lost(d);
    snprintf(r->error_chunk, sizeof r->error_chunk, "%s", ml_decoder_error_chunk(d));
    r->error_offset = ml_decoder_error_offset(d);
    ml_decoder_destroy(d);
    free(tmp);
}

static void result_free(result *r) { free(r->index); free(r->grid); }

/* The chunks of a stream: offset and type of each. */
typedef struct chunk_pos { size_t offset; uint32_t length; char type[5]; uint32_t gop; } chunk_pos;

static int list_chunks(const unsigned char *buf, size_t size, chunk_pos *out, int max)
{
    size_t pos = 8;
    int n = 0;
    while (pos + 12 <= size && n < max) {
        uint32_t len = (uint32_t)buf[pos] | (uint32_t)buf[pos + 1] << 8 | (uint32_t)buf[pos + 2] << 16 |
                       (uint32_t)buf[pos + 3] << 24;
        out[n].offset = pos;
        out[n].length = len;
        memcpy(out[n].type, buf + pos + 4, 4);
        out[n].type[4] = 0;
        out[n].gop = 0xFFFFFFFFu;
        if (memcmp(out[n].type, "GOPD", 4) == 0)  /* u32 gop index first in the payload */
            out[n].gop = (uint32_t)buf[pos + 8] | (uint32_t)buf[pos + 9] << 8 | (uint32_t)buf[pos + 10] << 16 |
                         (uint32_t)buf[pos + 11] << 24;
        n++;
        pos += 12 + (size_t)len;
    }
    return n;
}

static int find_gop(const chunk_pos *c, int n, uint32_t gop)
{
    int i;
    for (i = 0; i < n; i++) if (c[i].gop == gop) return i;
    return -1;
}

/* Every delivered frame equals the clean frame of its index; indices increase; the
 * frames missing are exactly those the damage reports name. */
static void check_against_clean(const result *r, const result *clean, uint32_t V, uint32_t total, const char *what)
{
    uint32_t i, lost = 0;
    int k;
    char *seen = (char *)calloc(total, 1);
    for (i = 0; i < r->count; i++) {
        CHECK_MSG(r->index[i] < total, "%s: index %u", what, r->index[i]);
        if (r->index[i] >= total) break;
        if (i) CHECK_MSG(r->index[i] > r->index[i - 1], "%s: indices not increasing at %u", what, i);
        CHECK_MSG(memcmp(r->grid + (size_t)i * V * 3, clean->grid + (size_t)r->index[i] * V * 3,
                         (size_t)V * 3 * sizeof(int32_t)) == 0, "%s: frame %u differs", what, r->index[i]);
        seen[r->index[i]] = 1;
    }
    for (k = 0; k < r->damages && k < MAX_DAMAGES; k++) {
        uint32_t f;
        for (f = r->damage[k].first_frame; f < r->damage[k].first_frame + r->damage[k].frame_count && f < total; f++) {
            CHECK_MSG(!seen[f], "%s: frame %u reported lost but delivered", what, f);
            seen[f] = 2;
        }
        lost += r->damage[k].frame_count;
    }
    for (i = 0; i < total; i++) CHECK_MSG(seen[i], "%s: frame %u neither delivered nor reported lost", what, i);
    CHECK_MSG(lost == r->lost, "%s: lost %u, reported %u", what, r->lost, lost);
    CHECK_MSG(r->count + lost == total, "%s: %u delivered + %u lost != %u", what, r->count, lost, total);
    free(seen);
}

/* The same damaged stream decoded whole, byte by byte and in pieces gives the same. */
static void check_pieces_agree(const unsigned char *buf, size_t size, uint32_t V, uint32_t total, const result *whole,
                               const char *what)
{
    static const size_t pieces[] = { 1, 7, 300, 5000 };
    size_t i;
    for (i = 0; i < sizeof(pieces) / sizeof(pieces[0]); i++) {
        result r;
        decode(buf, size, 1, pieces[i], V, total, &r);
        CHECK_MSG(r.status == whole->status && r.count == whole->count && r.damages == whole->damages &&
                  r.lost == whole->lost, "%s, pieces of %zu: status %d/%d frames %u/%u damages %d/%d",
                  what, pieces[i], (int)r.status, (int)whole->status, r.count, whole->count, r.damages,
                  whole->damages);
        if (r.count == whole->count)
            CHECK_MSG(memcmp(r.index, whole->index, r.count * sizeof(uint32_t)) == 0 &&
                      memcmp(r.grid, whole->grid, (size_t)r.count * V * 3 * sizeof(int32_t)) == 0,
                      "%s, pieces of %zu: frames differ", what, pieces[i]);
        result_free(&r);
    }
}

static unsigned char *copy_of(const mem_out *m) { unsigned char *p = (unsigned char *)malloc(m->size); memcpy(p, m->data, m->size); return p; }

int main(void)
{
    anim a;
    ml_encoder_config cfg;
    mem_out out = { 0 };
    chunk_pos c[256];
    result clean, r;
    int n, i3, i6;
    const uint32_t G = 16, K = 2;   /* segments of 32 frames */
    unsigned char *bad;

    anim_make(&a, 20, 16, 200, 0.09);   /* 200 frames: 7 segments, the last short */
    ml_encoder_config_default(&cfg);
    cfg.levels = 4;
    cfg.segment_gops = K;
    cfg.quality = 55.0f;
    cfg.frame_count = a.T;
    {
        ml_encoder *e;
        uint32_t t;
        cfg.write = mem_write;
        cfg.write_user = &out;
        CHECK(ml_encoder_create(&cfg, a.V, a.tri, a.ntri, &e) == ML_OK);
        for (t = 0; t < a.T; t++) {
            CHECK(ml_encoder_push_frame(e, a.xyz + (size_t)t * a.V * 3) == ML_OK);
            if (t == 100) CHECK(ml_encoder_add_chunk(e, "note", "between GOPs", 12) == ML_OK);
        }
        CHECK(ml_encoder_finish(e) == ML_OK);
        ml_encoder_destroy(e);
    }
    n = list_chunks(out.data, out.size, c, 256);
    decode(out.data, out.size, 1, 0, a.V, a.T, &clean);
    CHECK(clean.status == ML_OK && clean.count == a.T && clean.damages == 0 && clean.lost == 0);
    {   /* resilient mode changes nothing on an intact stream */
        int32_t *g = (int32_t *)malloc((size_t)a.T * a.V * 3 * sizeof(int32_t));
        uint32_t got = 0;
        CHECK(decode_buf(out.data, out.size, 0, 0, NULL, g, a.T, &got, a.V) == ML_OK && got == a.T);
        CHECK(memcmp(g, clean.grid, (size_t)a.T * a.V * 3 * sizeof(int32_t)) == 0);
        free(g);
    }
    i3 = find_gop(c, n, 3);
    i6 = find_gop(c, n, 6);
    CHECK(i3 > 0 && i6 > 0);
    if (i3 <= 0 || i6 <= 0) TEST_MAIN_END("test_resilient");

    /* 1. a flipped payload byte in GOP 3 (second GOP of segment 1): CRC mismatch */
    bad = copy_of(&out);
    bad[c[i3].offset + 8 + c[i3].length / 2] ^= 0x40;
    decode(bad, out.size, 0, 0, a.V, a.T, &r);
    CHECK(r.status == ML_ERR_BAD_CRC);
    CHECK(r.error_offset == c[i3].offset);
    CHECK(strcmp(r.error_chunk, "GOPD") == 0);
    CHECK(r.count < 2 * G * 2 && r.count >= G * K);   /* segment 0 at least, nothing after GOP 3 */
    result_free(&r);
    decode(bad, out.size, 1, 0, a.V, a.T, &r);
    CHECK_MSG(r.status == ML_OK, "status %d", (int)r.status);
    CHECK(r.damages == 1);
    CHECK(r.damage[0].status == ML_ERR_BAD_CRC && r.damage[0].offset == c[i3].offset &&
          memcmp(r.damage[0].chunk_type, "GOPD", 4) == 0);
    CHECK(r.damage[0].first_frame + r.damage[0].frame_count == 2 * G * K);   /* resumes at segment 2 */
    CHECK(r.damage[0].resume_offset == c[find_gop(c, n, 4)].offset);
    CHECK(r.damage[0].first_frame >= G * K && r.damage[0].first_frame < 2 * G * K);
    check_against_clean(&r, &clean, a.V, a.T, "crc");
    check_pieces_agree(bad, out.size, a.V, a.T, &r, "crc");
    result_free(&r);
    free(bad);

    /* 2. GOP 3's length field damaged (too large, then too small): the next header is
     * found by searching, decoding resumes at segment 2 */
    {
        static const uint32_t deltas[] = { 1000000u, 0x7FFFFFFFu, 5u, 0xFFFFFFF0u };
        size_t k;
        for (k = 0; k < sizeof(deltas) / sizeof(deltas[0]); k++) {
            uint32_t len = c[i3].length + deltas[k];
            char what[64];
            bad = copy_of(&out);
            bad[c[i3].offset] = (unsigned char)len;
            bad[c[i3].offset + 1] = (unsigned char)(len >> 8);
            bad[c[i3].offset + 2] = (unsigned char)(len >> 16);
            bad[c[i3].offset + 3] = (unsigned char)(len >> 24);
            snprintf(what, sizeof what, "length +%u", deltas[k]);
            decode(bad, out.size, 1, 0, a.V, a.T, &r);
            CHECK_MSG(r.status == ML_OK, "%s: status %d", what, (int)r.status);
            CHECK_MSG(r.damages == 1 && r.damage[0].offset == c[i3].offset &&
                      r.damage[0].first_frame + r.damage[0].frame_count == 2 * G * K,
                      "%s: damages %d", what, r.damages);
            check_against_clean(&r, &clean, a.V, a.T, what);
            check_pieces_agree(bad, out.size, a.V, a.T, &r, what);
            result_free(&r);
            free(bad);
        }
    }

    /* 3. a lost piece of the stream (bytes cut out) from inside GOP 6 to inside GOP 7:
     * the chunk read across the gap fails its CRC; resumes at segment 4 (GOP 8) */
    {
        const size_t from = c[i6].offset + 20, to = c[i6 + 1].offset + 30;
        const size_t size = out.size - (to - from);
        bad = (unsigned char *)malloc(out.size);
        memcpy(bad, out.data, from);
        memcpy(bad + from, out.data + to, out.size - to);
        decode(bad, size, 1, 0, a.V, a.T, &r);
        CHECK_MSG(r.status == ML_OK, "gap: status %d", (int)r.status);
        CHECK(r.damages == 1 && r.damage[0].first_frame + r.damage[0].frame_count == 4 * G * K);
        check_against_clean(&r, &clean, a.V, a.T, "gap");
        check_pieces_agree(bad, size, a.V, a.T, &r, "gap");
        result_free(&r);
        free(bad);
    }

    /* 4. a damaged application chunk: nothing lost, one damage of 0 frames */
    {
        int k, found = -1;
        for (k = 0; k < n; k++) if (memcmp(c[k].type, "note", 4) == 0) found = k;
        CHECK(found > 0);
        if (found > 0) {
            bad = copy_of(&out);
            bad[c[found].offset + 9] ^= 1;
            decode(bad, out.size, 1, 0, a.V, a.T, &r);
            CHECK(r.status == ML_OK && r.count == a.T && r.damages == 1 && r.damage[0].frame_count == 0);
            check_against_clean(&r, &clean, a.V, a.T, "app chunk");
            result_free(&r);
            free(bad);
        }
    }

    /* 5. damage in the last segment: resumes at the end chunk, frames lost to the end */
    {
        const int last = find_gop(c, n, 12);
        CHECK(last > 0 && c[last + 1].gop == 0xFFFFFFFFu);
        bad = copy_of(&out);
        bad[c[last].offset + 14] ^= 0x10;
        decode(bad, out.size, 1, 0, a.V, a.T, &r);
        CHECK_MSG(r.status == ML_OK, "last: status %d", (int)r.status);
        CHECK(r.damages == 1 && r.damage[0].first_frame + r.damage[0].frame_count == a.T);
        check_against_clean(&r, &clean, a.V, a.T, "last segment");
        result_free(&r);
        free(bad);
    }

    /* 6. damage to the end chunk: every frame delivered, then a truncation */
    {
        bad = copy_of(&out);
        bad[out.size - 6] ^= 0x01;
        decode(bad, out.size, 1, 0, a.V, a.T, &r);
        CHECK_MSG(r.status == ML_ERR_TRUNCATED, "tail: status %d", (int)r.status);
        CHECK(r.count == a.T && r.damages == 1 && r.damage[0].frame_count == 0);
        check_pieces_agree(bad, out.size, a.V, a.T, &r, "tail");
        result_free(&r);
        free(bad);
    }

    /* 7. damage to HEAD or CONN stops the stream even in resilient mode */
    bad = copy_of(&out);
    bad[c[0].offset + 10] ^= 0x01;
    decode(bad, out.size, 1, 0, a.V, a.T, &r);
    CHECK(r.status == ML_ERR_BAD_CRC && r.count == 0 && r.damages == 0 && strcmp(r.error_chunk, "HEAD") == 0);
    result_free(&r);
    memcpy(bad, out.data, out.size);
    bad[c[1].offset + 12] ^= 0x01;
    decode(bad, out.size, 1, 0, a.V, a.T, &r);
    CHECK(r.status == ML_ERR_BAD_CRC && r.count == 0 && strcmp(r.error_chunk, "CONN") == 0);
    result_free(&r);
    free(bad);

    /* 8. garbage after a few GOPs, then nothing: the search finds no header */
    {
        size_t cut = c[i3].offset, k;
        uint64_t rng = 5;
        bad = copy_of(&out);
        for (k = cut; k < cut + 3000 && k < out.size; k++) bad[k] = (unsigned char)test_rng_next(&rng);
        decode(bad, cut + 3000, 1, 0, a.V, a.T, &r);
        CHECK_MSG(r.status == ML_ERR_TRUNCATED, "garbage: status %d", (int)r.status);
        CHECK(r.damages == 1 && r.damage[0].first_frame + r.damage[0].frame_count == a.T);  /* frame_count known */
        check_pieces_agree(bad, cut + 3000, a.V, a.T, &r, "garbage");
        result_free(&r);
        free(bad);
    }

    /* 9. one segment for the whole stream (K = 0): a damage resumes only at the end */
    {
        mem_out one = { 0 };
        result clean1;
        chunk_pos c1[256];
        int n1, g5;
        cfg.segment_gops = 0;
        CHECK(encode_anim(&a, cfg, &one) == ML_OK);
        n1 = list_chunks(one.data, one.size, c1, 256);
        g5 = find_gop(c1, n1, 5);
        decode(one.data, one.size, 1, 0, a.V, a.T, &clean1);
        CHECK(g5 > 0 && clean1.count == a.T);
        if (g5 > 0) {
            bad = copy_of(&one);
            bad[c1[g5].offset + 30] ^= 0x08;
            decode(bad, one.size, 1, 0, a.V, a.T, &r);
            CHECK_MSG(r.status == ML_OK, "K=0: status %d", (int)r.status);
            CHECK(r.damages == 1 && r.damage[0].first_frame + r.damage[0].frame_count == a.T);
            CHECK(r.count < 6 * G);
            check_against_clean(&r, &clean1, a.V, a.T, "K=0");
            result_free(&r);
            free(bad);
        }
        result_free(&clean1);
        free(one.data);
    }

    result_free(&clean);
    free(out.data);
    anim_free(&a);
    TEST_MAIN_END("test_resilient");
}
