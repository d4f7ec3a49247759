/* Seeking (ml_decoder_seek): from any byte offset after the connectivity the decoder
 * resumes at the next segment start, with that segment's frame indices, and every
 * frame it delivers equals the frame a decode from the start gives for that index;
 * fed whole or byte by byte; after an end, an error, or in resilient mode. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "stream_craft.h"

typedef struct seek_result {
    ml_status status;
    uint32_t first_index, count;
    int mismatch;    /* a frame differed from the clean decode's, or indices skipped */
} seek_result;

/* Pushes buf[0..prefix) (then pulls everything), seeks to `offset`, pushes the rest of
 * the stream from there in pieces of `piece` bytes (0: at once), and compares. */
static void seek_decode(const mem_out *m, size_t prefix, size_t offset, size_t piece, int resilient,
                        const int32_t *clean, uint32_t V, uint32_t T, seek_result *r)
{
    ml_decoder_config dc;
    ml_decoder *d;
    int32_t *g = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t));
    size_t pos = 0, used;
    uint32_t idx, expect = 0;
    ml_status s = ML_OK, ps;
    memset(r, 0, sizeof(*r));
    ml_decoder_config_default(&dc);
    dc.resilient = resilient;
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    while (pos < prefix) {
        s = ml_decoder_push(d, m->data + pos, prefix - pos, &used);
        pos += used;
        while (ml_decoder_pull_frame_grid(d, g, &idx) == ML_OK) {}
        if (s != ML_OK) break;
    }
    if (prefix == m->size) ml_decoder_finish(d);
    r->status = ml_decoder_seek(d, offset);
    if (r->status != ML_OK) { ml_decoder_destroy(d); free(g); return; }
    pos = offset;
    for (;;) {
        size_t want = m->size - pos;
        if (piece && want > piece) want = piece;
        s = want ? ml_decoder_push(d, m->data + pos, want, &used) : ML_OK;
        if (want) pos += used;
        while ((ps = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) {
            if (r->count == 0) r->first_index = idx;
            else if (idx != expect) r->mismatch = 1;
            expect = idx + 1;
            if (idx >= T || memcmp(g, clean + (size_t)idx * V * 3, (size_t)V * 3 * sizeof(int32_t)) != 0)
                r->mismatch = 1;
            r->count++;
        }
        if (s != ML_OK || pos == m->size) break;
    }
    s = s != ML_OK ? s : ml_decoder_finish(d);
    while ((ps = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) r->count++;
    r->status = s != ML_OK ? s : (ps == ML_END ? ML_OK : ps);
    ml_decoder_destroy(d);
    free(g);
}

int main(void)
{
    anim a;
    ml_encoder_config cfg;
    mem_out m = { 0 };
    static sc_chunks c;
    int n, i, gops = 0, gop_at[64];
    int32_t *clean;
    uint32_t got = 0;
    const uint32_t G = 16, K = 2;
    seek_result r;

    anim_make(&a, 20, 16, 200, 0.09);
    ml_encoder_config_default(&cfg);
    cfg.segment_gops = K;
    cfg.quality = 55.0f;
    CHECK(encode_anim(&a, cfg, &m) == ML_OK);
    clean = (int32_t *)malloc((size_t)a.T * a.V * 3 * sizeof(int32_t));
    CHECK(decode_buf(m.data, m.size, 0, 0, NULL, clean, a.T, &got, a.V) == ML_OK && got == a.T);
    SC_USE_ALL();
    CHECK(sc_split(m.data, m.size, &c));
    n = (int)c.count;
    for (i = 0; i < n && gops < 64; i++) if (strcmp(c.type[i], "GOPD") == 0) gop_at[gops++] = i;
    CHECK(gops == 13);   /* 200 frames in GOPs of 16 */

    /* seeking before the connectivity is refused */
    {
        ml_decoder_config dc;
        ml_decoder *d;
        ml_decoder_config_default(&dc);
        CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        CHECK(ml_decoder_seek(d, 100) == ML_ERR_STATE);
        ml_decoder_destroy(d);
    }

    /* exactly at each segment's first GOP chunk, after reading only up to CONN */
    for (i = 0; i < gops; i += (int)K) {
        const size_t conn_end = c.at[gop_at[0]];
        seek_decode(&m, conn_end, c.at[gop_at[i]], 0, 0, clean, a.V, a.T, &r);
        CHECK_MSG(r.status == ML_OK && !r.mismatch && r.first_index == (uint32_t)i * G &&
                  r.count == a.T - (uint32_t)i * G,
                  "seek to GOP %d: status %d first %u count %u mismatch %d", i, (int)r.status, r.first_index,
                  r.count, r.mismatch);
    }
    /* into the middle of a chunk, or at a GOP that does not start a segment: the next
     * segment start; byte by byte, in pieces, after the whole stream, resilient */
    {
        const struct { int gop; size_t into; size_t prefix_gop; size_t piece; int resilient; } cases[] = {
            { 3, 0, 0, 0, 0 },          /* GOP 3 starts no segment: resume at GOP 4 */
            { 2, 17, 0, 0, 0 },         /* inside GOP 2's chunk: resume at GOP 4 */
            { 2, 17, 0, 1, 0 },         /* the same, byte by byte */
            { 5, 100, 0, 37, 1 },       /* inside GOP 5, resilient, pieces: GOP 6 */
            { 7, 3, 10, 0, 0 },         /* after decoding up to GOP 10, back to GOP 8 */
            { 1, 1, 13, 500, 0 },       /* after the whole stream (ended), back to GOP 2 */
        };
        size_t k;
        for (k = 0; k < sizeof(cases) / sizeof(cases[0]); k++) {
            const int g = cases[k].gop;
            const size_t offset = c.at[gop_at[g]] + cases[k].into;
            const size_t prefix = cases[k].prefix_gop >= (size_t)gops ? m.size : c.at[gop_at[cases[k].prefix_gop]];
            const uint32_t next = (uint32_t)((g + (cases[k].into ? 1 : 0) + K - 1) / K * K);
            seek_decode(&m, prefix, offset, cases[k].piece, cases[k].resilient, clean, a.V, a.T, &r);
            CHECK_MSG(r.status == ML_OK && !r.mismatch && r.first_index == next * G && r.count == a.T - next * G,
                      "case %zu: status %d first %u (want %u) count %u mismatch %d", k, (int)r.status,
                      r.first_index, next * G, r.count, r.mismatch);
        }
    }
    /* past the last segment start: nothing more, a clean end */
    seek_decode(&m, m.size, c.at[gop_at[gops - 1]] + 5, 0, 0, clean, a.V, a.T, &r);
    CHECK_MSG(r.status == ML_OK && r.count == 0, "past the last segment: status %d count %u", (int)r.status, r.count);

    free(clean);
    free(m.data);
    anim_free(&a);
    TEST_MAIN_END("test_seek");
}
