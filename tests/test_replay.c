/* Random access inside a held basis segment (ml_decoder_seek_frame): any frame of
 * the segment the decoder holds comes again, equal to a clean decode's frame of that
 * index, in order from there, before and after the segment's last frame and after
 * the stream's end, without input; a frame the decoder does not hold (an earlier
 * segment, past the segment, a lifting segment, before any segment, after a seek
 * by bytes) is refused and changes nothing. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "encoder_internal.h"

/* Pulls frames until none is ready, each checked against the clean decode by its
 * index (and the indices consecutive from *next); with stop_at, stops after the
 * frame of that index. Returns the count, or -1 on a mismatch; *status gets the
 * pull's last status. */
static int pull_check(ml_decoder *d, const int32_t *clean, uint32_t V, uint32_t T, uint32_t *next,
                      ml_status *status, uint32_t stop_at)
{
    int32_t *g = (int32_t *)malloc((size_t)V * 12);
    uint32_t idx;
    int n = 0, bad = 0;
    while ((*status = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) {
        if (idx != *next || idx >= T || memcmp(g, clean + (size_t)idx * V * 3, (size_t)V * 12) != 0) bad = 1;
        *next = idx + 1;
        n++;
        if (idx == stop_at) break;
    }
    free(g);
    return bad ? -1 : n;
}

/* The end of the segment holding frame t. */
static uint32_t segment_end(const uint32_t *seg_first, int segs, uint32_t T, uint32_t t)
{
    int i;
    for (i = 0; i + 1 < segs; i++)
        if (t < seg_first[i + 1]) return seg_first[i + 1];
    return T;
}

/* Decodes the stream pushed in pieces of `piece` bytes (0: at once), frame by frame,
 * and in each segment (seg_first[] its first frames, kinds[] 'B' basis or 'L'
 * lifting) seeks back: from its middle frame to its first, and after its last
 * frame to its first, middle and last; each time the frames from there are
 * pulled again up to where they were. A lifting segment refuses every seek. */
static void replay_segments(const mem_out *m, size_t piece, const int32_t *clean, uint32_t V, uint32_t T,
                            const uint32_t *seg_first, const char *kinds, int segs)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0, used;
    uint32_t next = 0;
    ml_status s = ML_OK, ps = ML_OK;
    int seg = 0, n;
    ml_decoder_config_default(&dc);
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    /* nothing is held before the first segment */
    CHECK(ml_decoder_seek_frame(d, 0) == ML_ERR_STATE);
    {
        uint64_t hf = 77;
        uint32_t hn = 77;
        CHECK(ml_decoder_held_frames(d, &hf, &hn) == ML_ERR_STATE && hf == 77 && hn == 77);
        CHECK(ml_decoder_held_frames(d, NULL, &hn) == ML_ERR_INVALID_ARGUMENT);
    }
    while (next < T) {
        uint32_t a, b, mid;
        /* the next frame, pushing input as it is needed */
        n = pull_check(d, clean, V, T, &next, &ps, next);
        CHECK_MSG(n >= 0, "frame %u differs", next - 1);
        if (n == 0) {
            const size_t want = piece && m->size - pos > piece ? piece : m->size - pos;
            if (ps != ML_NEED_INPUT || pos == m->size) break;
            s = ml_decoder_push(d, m->data + pos, want, &used);
            pos += used;
            if (s != ML_OK) break;
            continue;
        }
        while (seg + 1 < segs && next > seg_first[seg + 1]) seg++;
        a = seg_first[seg];
        b = segment_end(seg_first, segs, T, a);
        mid = a + (b - a) / 2;
        if (next == mid + 1 || next == b) {
            const uint32_t at[3] = { a, mid, b - 1 }, back = next;
            uint64_t hf = 0;
            uint32_t hn = 0;
            int k;
            /* what the decoder says it holds: this segment, or (lifting) none */
            if (kinds[seg] == 'B')
                CHECK_MSG(ml_decoder_held_frames(d, &hf, &hn) == ML_OK && hf == a && hn == b - a,
                          "segment %d: held %llu + %u, want %u + %u", seg, (unsigned long long)hf, hn, a, b - a);
            else
                CHECK(ml_decoder_held_frames(d, &hf, &hn) == ML_ERR_STATE);
            for (k = 0; k < (next == b ? 3 : 1); k++) {
                const ml_status r = ml_decoder_seek_frame(d, at[k]);
                if (kinds[seg] == 'B') {
                    uint32_t again = at[k];
                    CHECK_MSG(r == ML_OK, "segment %d, frame %u: %d", seg, at[k], (int)r);
                    if (r != ML_OK) continue;
                    n = pull_check(d, clean, V, T, &again, &ps, back - 1);
                    CHECK_MSG(n == (int)(back - at[k]) && again == back,
                              "segment %d from frame %u: %d frames, up to %u", seg, at[k], n, again);
                } else {
                    CHECK_MSG(r == ML_ERR_STATE, "lifting segment %d, frame %u: %d", seg, at[k], (int)r);
                }
            }
            /* outside the segment: refused, and the position stays */
            if (next == b && b < T) CHECK(ml_decoder_seek_frame(d, b) == ML_ERR_STATE);
            if (a > 0) CHECK(ml_decoder_seek_frame(d, a - 1) == ML_ERR_STATE);
        }
    }
    CHECK_MSG(next == T, "decoded up to frame %u of %u (status %d)", next, T, (int)s);
    if (pos < m->size) CHECK(ml_decoder_push(d, m->data + pos, m->size - pos, &used) == ML_OK);
    CHECK(ml_decoder_finish(d) == ML_OK);
    n = pull_check(d, clean, V, T, &next, &ps, T);
    CHECK(n == 0 && ps == ML_END && next == T);
    /* after the end: the last segment once more when it is a basis one, then the
     * end again; an earlier segment is gone */
    if (kinds[segs - 1] == 'B') {
        uint32_t again = seg_first[segs - 1];
        CHECK(ml_decoder_seek_frame(d, again) == ML_OK);
        n = pull_check(d, clean, V, T, &again, &ps, T);
        CHECK(n == (int)(T - seg_first[segs - 1]) && ps == ML_END);
        if (segs > 1) CHECK(ml_decoder_seek_frame(d, 0) == ML_ERR_STATE);
        {
            /* one frame at a time in a scrambled order (a seek each: a frame alone
             * when outside the batch last reconstructed, from the batch when inside) */
            const uint32_t S = T - seg_first[segs - 1];
            uint32_t j, u = 0, bad = 0, idx;
            int32_t *g = (int32_t *)malloc((size_t)V * 12);
            for (j = 0; j < 3 * S; j++, u = (u + (j % 3 ? 1 : 5)) % S) {
                const uint32_t t = seg_first[segs - 1] + u;
                if (ml_decoder_seek_frame(d, t) != ML_OK || ml_decoder_pull_frame_grid(d, g, &idx) != ML_OK ||
                    idx != t || memcmp(g, clean + (size_t)t * V * 3, (size_t)V * 12) != 0)
                    bad++;
            }
            CHECK_MSG(bad == 0, "%u of %u scrambled pulls wrong", bad, 3 * S);
            free(g);
        }
    } else {
        CHECK(ml_decoder_seek_frame(d, T - 1) == ML_ERR_STATE);
    }
    ml_decoder_destroy(d);
}

/* The frames of a whole decode by index. */
static int32_t *clean_decode(const mem_out *m, uint32_t V, uint32_t T)
{
    int32_t *clean = (int32_t *)malloc((size_t)T * V * 12);
    uint32_t got = 0;
    CHECK(decode_buf(m->data, m->size, 0, 0, NULL, clean, T, &got, V) == ML_OK && got == T);
    return clean;
}

static void test_basis_segments(void)
{
    /* 600 frames of unknown count: basis segments of 256, 256 and 88 frames */
    const uint32_t T = 600, starts[3] = { 0, 256, 512 };
    anim a;
    ml_encoder_config c;
    mem_out m = { 0, 0, 0 };
    int32_t *clean;
    anim_make(&a, 9, 7, T, 0.2);
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_BASIS;
    c.frame_count = 0;
    c.quality = 60;
    CHECK(encode_anim(&a, c, &m) == ML_OK);
    clean = clean_decode(&m, a.V, T);
    replay_segments(&m, 0, clean, a.V, T, starts, "BBB", 3);
    replay_segments(&m, 1, clean, a.V, T, starts, "BBB", 3);
    replay_segments(&m, 333, clean, a.V, T, starts, "BBB", 3);
    replay_segments(&m, 5000, clean, a.V, T, starts, "BBB", 3);
    {
        /* after a seek by bytes, nothing is held until a segment is decoded */
        ml_decoder_config dc;
        ml_decoder *d;
        size_t used;
        uint32_t next = 0;
        ml_status ps;
        ml_decoder_config_default(&dc);
        CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        CHECK(ml_decoder_push(d, m.data, m.size, &used) == ML_OK);
        CHECK(pull_check(d, clean, a.V, T, &next, &ps, 255) == 256);   /* the first segment */
        CHECK(ml_decoder_seek_frame(d, 5) == ML_OK);
        CHECK(ml_decoder_seek(d, m.size - 20) == ML_OK);
        CHECK(ml_decoder_seek_frame(d, 5) == ML_ERR_STATE);
        ml_decoder_destroy(d);
    }
    free(clean);
    free(m.data);
    anim_free(&a);
}

static void test_lifting_and_mixed(void)
{
    /* lifting: nothing to replay */
    {
        const uint32_t T = 40, starts[2] = { 0, 32 };
        anim a;
        ml_encoder_config c;
        mem_out m = { 0, 0, 0 };
        int32_t *clean;
        anim_make(&a, 8, 6, T, 0.2);
        ml_encoder_config_default(&c);
        c.segment_gops = 2;
        c.frame_count = T;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        clean = clean_decode(&m, a.V, T);
        replay_segments(&m, 0, clean, a.V, T, starts, "LL", 2);
        free(clean);
        free(m.data);
        anim_free(&a);
    }
    /* the mixed mode, lifting and basis segments of 8 frames in turn: a basis
     * segment replays until the next lifting segment's first chunk */
    {
        const uint32_t T = 44, starts[6] = { 0, 8, 16, 24, 32, 40 };
        anim a;
        ml_encoder_config c;
        mem_out m = { 0, 0, 0 };
        int32_t *clean;
        anim_make(&a, 8, 6, T, 0.3);
        ml_encoder_config_default(&c);
        c.mode = ML_MODE_MIXED;
        c.levels = 2;
        c.segment_gops = 2;
        c.quality = 60;
        c.frame_count = T;
        CHECK(encode_anim_tools(&a, c, ML_ENCODER_MIXED_ALTERNATE, &m) == ML_OK);
        clean = clean_decode(&m, a.V, T);
        replay_segments(&m, 0, clean, a.V, T, starts, "LBLBLB", 6);
        replay_segments(&m, 7, clean, a.V, T, starts, "LBLBLB", 6);
        free(clean);
        free(m.data);
        anim_free(&a);
    }
}

int main(void)
{
    CHECK(ml_decoder_seek_frame(NULL, 0) == ML_ERR_INVALID_ARGUMENT);
    test_basis_segments();
    test_lifting_and_mixed();
    TEST_MAIN_END("test_replay");
}
