/* Invalid streams: every file of tests/vectors/invalid (tools/mkinvalid, one or a
 * few per rule of spec/format.md) is rejected with the status its MANIFEST names
 * and the byte offset it names, fed whole, byte by byte and in random pieces, and
 * before failing delivers exactly the frames the stream cut at that offset gives
 * (so no frame is made from a chunk that fails).
 * Then truncation: every prefix (each byte length) of four real encodes (three in
 * the lifting mode, one in the basis mode) decodes under the sanitizers to
 * ML_ERR_TRUNCATED after an exact prefix of the frames, never fewer than the
 * frames of the segments whose last GOP (or whose BSEG) arrived, and never fewer
 * than a shorter prefix gave. Run from the repository root. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "stream_craft.h"

static const struct { const char *name; ml_status s; } status_names[] = {
    { "ML_ERR_BAD_SIGNATURE", ML_ERR_BAD_SIGNATURE }, { "ML_ERR_BAD_CRC", ML_ERR_BAD_CRC },
    { "ML_ERR_UNSUPPORTED", ML_ERR_UNSUPPORTED }, { "ML_ERR_CORRUPT", ML_ERR_CORRUPT },
    { "ML_ERR_TRUNCATED", ML_ERR_TRUNCATED }, { "ML_ERR_LIMIT", ML_ERR_LIMIT },
    { "ML_ERR_TRAILING_DATA", ML_ERR_TRAILING_DATA }, { "ML_ERR_NEED_MESH", ML_ERR_NEED_MESH },
};

static unsigned char *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *p = NULL;
    long n;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
        p = (unsigned char *)malloc((size_t)n + 1);
        if (p && fread(p, 1, (size_t)n, f) != (size_t)n) { free(p); p = NULL; }
        *size = (size_t)n;
    }
    fclose(f);
    return p;
}

/* Decodes buf in pieces (0: whole; 1: bytes; else random 1..piece): final status,
 * the error offset, and the frames delivered (count and a digest of their grid). */
static ml_status decode_status(const unsigned char *buf, size_t size, size_t piece, uint64_t *offset,
                               uint32_t *frames, uint64_t *digest)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status s = ML_OK, fs;
    size_t pos = 0;
    uint64_t seed = 12345;
    int32_t *f = NULL;
    ml_stream_info info;
    uint64_t h = 1469598103934665603ull;
    uint32_t n = 0;
    ml_decoder_config_default(&dc);
    if (ml_decoder_create(&dc, &d) != ML_OK) return ML_ERR_OUT_OF_MEMORY;
    while (pos < size) {
        size_t want = size - pos, used;
        if (piece == 1) want = 1;
        else if (piece > 1) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            want = 1 + (size_t)((seed >> 33) % piece);
            if (want > size - pos) want = size - pos;
        }
        s = ml_decoder_push(d, buf + pos, want, &used);
        pos += used;
        if (s != ML_OK) break;
        if (!f && ml_decoder_get_info(d, &info) == ML_OK) f = (int32_t *)malloc((size_t)info.vertex_count * 12);
        while (f && ml_decoder_pull_frame_grid(d, f, NULL) == ML_OK) {
            size_t i;
            for (i = 0; i < 3 * (size_t)info.vertex_count; i++) h = (h ^ (uint32_t)f[i]) * 1099511628211ull;
            n++;
        }
    }
    fs = ml_decoder_finish(d);
    if (s == ML_OK) s = fs;
    while (f && ml_decoder_pull_frame_grid(d, f, NULL) == ML_OK) n++;   /* none expected */
    *offset = ml_decoder_error_offset(d);
    *frames = n;
    *digest = h;
    ml_decoder_destroy(d);
    free(f);
    return s;
}

static void test_vectors(void)
{
    FILE *m = fopen("tests/vectors/invalid/MANIFEST", "r");
    char line[512];
    unsigned n = 0;
    CHECK_MSG(m != NULL, "tests/vectors/invalid/MANIFEST (run from the repository root)");
    if (!m) return;
    while (fgets(line, sizeof(line), m)) {
        char name[128], status[64], path[256];
        unsigned long long want_off;
        size_t size, i, p;
        unsigned char *buf;
        ml_status want = ML_OK;
        if (line[0] == '#' || sscanf(line, "%127s %63s %llu", name, status, &want_off) != 3) continue;
        for (i = 0; i < sizeof(status_names) / sizeof(status_names[0]); i++)
            if (strcmp(status, status_names[i].name) == 0) want = status_names[i].s;
        CHECK_MSG(want != ML_OK, "%s: unknown status %s", name, status);
        snprintf(path, sizeof(path), "tests/vectors/invalid/%s.mlf", name);
        buf = slurp(path, &size);
        CHECK_MSG(buf != NULL, "cannot read %s", path);
        if (!buf) continue;
        {
            /* the frames before the error: those of the stream cut at its offset */
            uint64_t cut_off, cut_digest;
            uint32_t cut_frames;
            (void)decode_status(buf, want_off < size ? (size_t)want_off : size, 0, &cut_off, &cut_frames, &cut_digest);
            for (p = 0; p < 3; p++) {
                const size_t pieces[3] = { 0, 1, 61 };
                uint64_t off = 0, digest;
                uint32_t frames;
                ml_status got = decode_status(buf, size, pieces[p], &off, &frames, &digest);
                CHECK_MSG(got == want && off == want_off, "%s (pieces %zu): status %d (%s) offset %llu, expected %s at %llu",
                          name, pieces[p], (int)got, ml_status_string(got), (unsigned long long)off, status, want_off);
                CHECK_MSG(frames == cut_frames && digest == cut_digest,
                          "%s (pieces %zu): %u frames before the error, the stream cut there gives %u%s", name,
                          pieces[p], frames, cut_frames, frames == cut_frames ? " (different ones)" : "");
            }
        }
        free(buf);
        n++;
    }
    fclose(m);
    CHECK_MSG(n >= 140, "only %u invalid vectors", n);
    fprintf(stderr, "  %u invalid vectors\n", n);
}

/* Frames owed by a prefix of len bytes: those of every segment whose last GOPD
 * chunk lies wholly inside it, and of every BSEG chunk wholly inside it (basis
 * mode, section 14.4). */
static uint32_t frames_owed(const sc_chunks *c, const unsigned char *s, size_t len)
{
    uint32_t owed = 0, seg = 0;
    size_t k;
    for (k = 0; k < c->count; k++) {
        if (c->at[k] + ML_CHUNK_OVERHEAD + c->len[k] > len) break;
        if (strcmp(c->type[k], "GOPD") == 0) {
            const unsigned char *p = s + c->at[k] + 8;
            seg += ml_get_u16(p + 6);
            if (p[4] & 1) { owed += seg; seg = 0; }
        } else if (strcmp(c->type[k], "BSEG") == 0) {
            owed += ml_get_u16(s + c->at[k] + 8 + 8);
        }
    }
    return owed;
}

static void test_truncations(void)
{
    static const struct { uint32_t gx, gy, frames; ml_filter f; uint32_t levels, K; int lossless; ml_mode mode; } cfg[4] = {
        { 5, 4, 37, ML_FILTER_4_2, 3, 0, 0, ML_MODE_LIFTING },   /* one segment, partial last GOP */
        { 4, 4, 30, ML_FILTER_6_2, 2, 1, 1, ML_MODE_LIFTING },   /* a segment per GOP, lossless */
        { 6, 3, 26, ML_FILTER_2_2, 4, 2, 0, ML_MODE_LIFTING },   /* segments of two GOPs */
        { 4, 3, 300, ML_FILTER_4_2, 0, 0, 0, ML_MODE_BASIS },    /* basis mode: two BSEG of 150 frames */
    };
    int i;
    for (i = 0; i < 4; i++) {
        anim a;
        ml_encoder_config c;
        mem_out m = { 0, 0, 0 };
        float *full, *part;
        uint32_t n_full = 0, prev = 0;
        size_t len;
        sc_chunks *ch = (sc_chunks *)malloc(sizeof(sc_chunks));
        int ok_status = 1, ok_prefix = 1, ok_owed = 1, ok_mono = 1;
        anim_make(&a, cfg[i].gx, cfg[i].gy, cfg[i].frames, 0.25);
        ml_encoder_config_default(&c);
        c.filter = cfg[i].f; c.levels = cfg[i].levels; c.segment_gops = cfg[i].K; c.lossless = cfg[i].lossless;
        c.mode = cfg[i].mode;
        if (c.mode == ML_MODE_BASIS) c.frame_count = cfg[i].frames;   /* known: near-equal segments */
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        CHECK(sc_split(m.data, m.size, ch));
        full = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
        part = (float *)malloc((size_t)a.T * a.V * 3 * sizeof(float));
        CHECK(decode_buf(m.data, m.size, 0, 0, full, NULL, a.T, &n_full, a.V) == ML_OK && n_full == a.T);
        for (len = 0; len < m.size; len++) {
            unsigned char *cut = (unsigned char *)malloc(len + 1);   /* exact size: ASan sees any overread */
            uint32_t n = 0, owed = frames_owed(ch, m.data, len);
            ml_status s;
            memcpy(cut, m.data, len);
            s = decode_buf(cut, len, 0, 0, part, NULL, a.T, &n, a.V);
            if (s != ML_ERR_TRUNCATED) { ok_status = 0; fprintf(stderr, "  stream %d length %zu: status %d\n", i, len, (int)s); }
            if (n > a.T || memcmp(full, part, (size_t)n * a.V * 3 * sizeof(float)) != 0) ok_prefix = 0;
            if (n < owed) { ok_owed = 0; fprintf(stderr, "  stream %d length %zu: %u frames, owed %u\n", i, len, n, owed); }
            if (n < prev) ok_mono = 0;
            prev = n;
            free(cut);
        }
        CHECK_MSG(ok_status, "stream %d: every truncation reports ML_ERR_TRUNCATED", i);
        CHECK_MSG(ok_prefix, "stream %d: the frames before a truncation are exact", i);
        CHECK_MSG(ok_owed, "stream %d: every frame of the segments that arrived is delivered", i);
        CHECK_MSG(ok_mono, "stream %d: a longer prefix never gives fewer frames", i);
        CHECK_MSG(prev + 0 <= a.T && frames_owed(ch, m.data, m.size) == a.T, "stream %d", i);
        fprintf(stderr, "  truncations of stream %d: %zu lengths, %u frames at the longest\n", i, m.size, prev);
        free(full); free(part); free(m.data); free(ch);
        anim_free(&a);
    }
}

int main(void)
{
    SC_USE_ALL();
    test_vectors();
    test_truncations();
    TEST_MAIN_END("test_invalid");
}
