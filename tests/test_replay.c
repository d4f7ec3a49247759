/* Random access inside the held basis segments (ml_decoder_seek_frame): any frame of
 * the segment the decoder holds comes again, equal to a clean decode's frame of that
 * index, in order from there, before and after the segment's last frame and after
 * the stream's end, without input; a frame the decoder does not hold (an earlier
 * segment, past the segment, a lifting segment, before any segment, after a seek
 * by bytes) is refused and changes nothing. With held_segments N, the last N
 * segments: a replay goes on through them and then the input, they give way to a
 * memory budget, a lifting segment drops them, and a gap left by damage ends a
 * replay back at the latest segment. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "encoder_internal.h"
#include "stream_craft.h"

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

/* When no frame is ready (ps, the last pull's status, says the decoder needs
 * input): pushes the stream's next piece of `piece` bytes (0: the rest) into *s.
 * Returns 1 when it pushed and the push went well, 0 when decoding stops here. */
static int feed(ml_decoder *d, const mem_out *m, size_t *pos, size_t piece, ml_status ps, ml_status *s)
{
    const size_t want = piece && m->size - *pos > piece ? piece : m->size - *pos;
    size_t used;
    if (ps != ML_NEED_INPUT || *pos == m->size) return 0;
    *s = ml_decoder_push(d, m->data + *pos, want, &used);
    *pos += used;
    return *s == ML_OK;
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
            if (!feed(d, m, &pos, piece, ps, &s)) break;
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

/* The two streams the cases share. 600 frames of unknown count in the basis mode:
 * segments of 256, 256 and 88 frames. */
static void encode_basis_600(anim *a, mem_out *m)
{
    ml_encoder_config c;
    anim_make(a, 9, 7, 600, 0.2);
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_BASIS;
    c.frame_count = 0;
    c.quality = 60;
    CHECK(encode_anim(a, c, m) == ML_OK);
}

/* 44 frames in the mixed mode, lifting and basis segments of 8 frames in turn
 * (LBLBLB, the last 4 frames). */
static void encode_mixed_lblblb(anim *a, mem_out *m)
{
    ml_encoder_config c;
    anim_make(a, 8, 6, 44, 0.3);
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_MIXED;
    c.levels = 2;
    c.segment_gops = 2;
    c.quality = 60;
    c.frame_count = 44;
    CHECK(encode_anim_tools(a, c, ML_ENCODER_MIXED_ALTERNATE, m) == ML_OK);
}

static void test_basis_segments(void)
{
    const uint32_t T = 600, starts[3] = { 0, 256, 512 };
    anim a;
    mem_out m = { 0, 0, 0 };
    int32_t *clean;
    encode_basis_600(&a, &m);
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
        mem_out m = { 0, 0, 0 };
        int32_t *clean;
        encode_mixed_lblblb(&a, &m);
        clean = clean_decode(&m, a.V, T);
        replay_segments(&m, 0, clean, a.V, T, starts, "LBLBLB", 6);
        replay_segments(&m, 7, clean, a.V, T, starts, "LBLBLB", 6);
        free(clean);
        free(m.data);
        anim_free(&a);
    }
}

/* With config.held_segments: the stream fed in pieces of `piece` bytes, and at each
 * frame listed in at[] (when it has just been pulled) a seek back to to[]: from
 * there the frames must come in order, through the held segments and on with the
 * input, each equal to the clean decode's, up to the end. Returns the decoder's
 * peak memory, or 0 on a failure (checked). */
static uint64_t backseeks(const mem_out *m, size_t piece, uint32_t held, const int32_t *clean, uint32_t V,
                          uint32_t T, const uint32_t *at, const uint32_t *to, int nseek, uint64_t limit,
                          ml_status *end_status)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0, used;
    uint32_t next = 0, pulled = 0;
    ml_status s = ML_OK, ps = ML_OK;
    uint64_t peak;
    int k = 0, n;
    ml_decoder_config_default(&dc);
    dc.held_segments = held;
    dc.max_memory_bytes = limit;
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    while (pulled < 4 * T) {
        n = pull_check(d, clean, V, T, &next, &ps, next);
        CHECK_MSG(n >= 0, "held %u: frame %u differs", held, next - 1);
        if (n < 0) break;
        if (n == 0) {
            if (!feed(d, m, &pos, piece, ps, &s)) break;
            continue;
        }
        pulled++;
        if (k < nseek && next == at[k] + 1) {
            CHECK_MSG(ml_decoder_seek_frame(d, to[k]) == ML_OK, "held %u, pieces of %zu: seek from %u to %u", held, piece, at[k], to[k]);
            next = to[k];
            k++;
        }
    }
    *end_status = s != ML_OK ? s : ps;
    if (s == ML_OK) {
        CHECK_MSG(next == T && k == nseek, "held %u: decoded up to %u of %u, %d of %d seeks", held, next, T, k, nseek);
        if (pos < m->size) CHECK(ml_decoder_push(d, m->data + pos, m->size - pos, &used) == ML_OK);
        CHECK(ml_decoder_finish(d) == ML_OK);
        CHECK(pull_check(d, clean, V, T, &next, &ps, T) == 0 && ps == ML_END);
        *end_status = ps;
    }
    peak = ml_decoder_peak_memory(d);
    ml_decoder_destroy(d);
    return peak;
}

static void test_held_several(void)
{
    /* the 600 frames of three basis segments (256, 256, 88) */
    const uint32_t T = 600;
    anim a;
    mem_out m = { 0, 0, 0 };
    int32_t *clean;
    ml_status st;
    uint64_t peak1, peak3;
    encode_basis_600(&a, &m);
    clean = clean_decode(&m, a.V, T);
    {
        /* held 3: back from the last segment's middle into the first, then from the
         * second into the first again, in the middle of the forward decode and in
         * pieces of every size; each time the frames go on through the held
         * segments and then the input */
        const uint32_t at[3] = { 300, 555, 599 }, to[3] = { 100, 10, 0 };
        const size_t pieces[3] = { 0, 1, 777 };
        int i;
        for (i = 0; i < 3; i++) {
            peak3 = backseeks(&m, pieces[i], 3, clean, a.V, T, at, to, 3, 0, &st);
            CHECK_MSG(st == ML_END, "held 3, pieces of %zu: %d", pieces[i], (int)st);
        }
        /* held 1 (the default) refuses them: only the first seek's target, inside
         * the current segment, would do */
        peak1 = backseeks(&m, 0, 1, clean, a.V, T, NULL, NULL, 0, 0, &st);
        CHECK(st == ML_END);
        /* the older segments' memory is the decoder's: more than one segment's; in
         * a budget that holds one they give way, and the stream decodes as with
         * held 1 (the first seek, inside the current segment, still done) */
        CHECK_MSG(peak3 > peak1 + peak1 / 4, "peak held 3 %llu, held 1 %llu", (unsigned long long)peak3,
                  (unsigned long long)peak1);
        {
            const uint32_t at1[1] = { 300 }, to1[1] = { 260 };
            const uint64_t p = backseeks(&m, 0, 3, clean, a.V, T, at1, to1, 1, peak1, &st);
            CHECK_MSG(st == ML_END && p <= peak1, "held 3 within held 1's peak: %d, peak %llu of %llu", (int)st,
                      (unsigned long long)p, (unsigned long long)peak1);
        }
    }
    {
        /* after the end: held 2 holds the last two segments, 3 all three */
        uint32_t held;
        for (held = 2; held <= 4; held++) {
            ml_decoder_config dc;
            ml_decoder *d;
            size_t used;
            uint32_t next = 0, again;
            uint64_t hf;
            uint32_t hn;
            ml_status ps;
            const uint32_t lo = held == 2 ? 256 : 0;
            ml_decoder_config_default(&dc);
            dc.held_segments = held;
            size_t pos = 0;
            int got = 0;
            CHECK(ml_decoder_create(&dc, &d) == ML_OK);
            while (pos < m.size) {
                CHECK(ml_decoder_push(d, m.data + pos, m.size - pos, &used) == ML_OK);
                pos += used;
                got += pull_check(d, clean, a.V, T, &next, &ps, T);
            }
            CHECK(ml_decoder_finish(d) == ML_OK);
            got += pull_check(d, clean, a.V, T, &next, &ps, T);
            CHECK(got == (int)T && ps == ML_END);
            CHECK_MSG(ml_decoder_held_frames(d, &hf, &hn) == ML_OK && hf == lo && hn == T - lo,
                      "held %u: %llu + %u", held, (unsigned long long)hf, hn);
            if (lo) CHECK(ml_decoder_seek_frame(d, lo - 1) == ML_ERR_STATE);
            /* a loop of the held frames, twice */
            for (again = 0; again < 2; again++) {
                uint32_t from = lo + 7;
                CHECK(ml_decoder_seek_frame(d, from) == ML_OK);
                CHECK(pull_check(d, clean, a.V, T, &from, &ps, T) == (int)(T - lo - 7) && ps == ML_END);
            }
            ml_decoder_destroy(d);
        }
    }
    {
        /* resilient, the middle segment damaged: segments 0 and 2 held with a gap.
         * Replaying segment 0 ends at its last frame (segment 1 is not there): the
         * decoder is back at the end of segment 2, no frame jumps and no more are
         * counted lost */
        static sc_chunks ch;
        ml_decoder_config dc;
        ml_decoder *d;
        unsigned char *bad = (unsigned char *)malloc(m.size);
        size_t pos = 0, used, i;
        uint32_t next = 0, idx, nb = 0, lost;
        int32_t *g = (int32_t *)malloc((size_t)a.V * 12);
        uint64_t hf;
        uint32_t hn;
        ml_status ps = ML_OK;
        SC_USE_ALL();
        memcpy(bad, m.data, m.size);
        CHECK(sc_split(bad, m.size, &ch));
        for (i = 0; i < ch.count; i++)
            if (strcmp(ch.type[i], "BSEG") == 0 && nb++ == 1) bad[ch.at[i] + 12 + ch.len[i] / 2] ^= 0x55;
        CHECK(nb == 3);
        ml_decoder_config_default(&dc);
        dc.resilient = 1;
        dc.held_segments = 3;
        CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        while (pos < m.size) {
            CHECK(ml_decoder_push(d, bad + pos, m.size - pos, &used) == ML_OK);
            pos += used;
            while ((ps = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) {
                if (idx >= T || memcmp(g, clean + (size_t)idx * a.V * 3, (size_t)a.V * 12) != 0) next = 0xFFFFFFFFu;
                else if (next != 0xFFFFFFFFu) next = idx + 1;
            }
        }
        CHECK(ml_decoder_finish(d) == ML_OK);
        while ((ps = ml_decoder_pull_frame_grid(d, g, &idx)) == ML_OK) next = idx + 1;
        lost = ml_decoder_frames_lost(d);
        CHECK_MSG(ps == ML_END && next == T && lost == 256, "damaged: status %d, up to %u, lost %u", (int)ps, next, lost);
        CHECK(ml_decoder_held_frames(d, &hf, &hn) == ML_OK && hf == 512 && hn == 88);
        CHECK(ml_decoder_seek_frame(d, 300) == ML_ERR_STATE);   /* segment 1: lost */
        CHECK(ml_decoder_seek_frame(d, 10) == ML_OK);           /* segment 0, before the gap */
        next = 10;
        CHECK(pull_check(d, clean, a.V, T, &next, &ps, T) == 246 && next == 256 && ps == ML_END);
        CHECK(ml_decoder_frames_lost(d) == lost);
        CHECK(ml_decoder_held_frames(d, &hf, &hn) == ML_OK && hf == 512 && hn == 88);   /* back at the latest */
        /* and segment 2 again from there */
        CHECK(ml_decoder_seek_frame(d, 512) == ML_OK);
        next = 512;
        CHECK(pull_check(d, clean, a.V, T, &next, &ps, T) == 88 && ps == ML_END);
        ml_decoder_destroy(d);
        free(bad);
        free(g);
    }
    free(clean);
    free(m.data);
    anim_free(&a);
    {
        /* the mixed mode: a lifting segment's first GOP drops every held basis one */
        const uint32_t T2 = 44;
        anim b;
        ml_decoder_config dc;
        ml_decoder *d;
        mem_out mm = { 0, 0, 0 };
        size_t pos = 0, used;
        uint32_t next = 0;
        uint64_t hf;
        uint32_t hn;
        ml_status ps = ML_OK;
        int32_t *cl;
        encode_mixed_lblblb(&b, &mm);
        cl = clean_decode(&mm, b.V, T2);
        ml_decoder_config_default(&dc);
        dc.held_segments = 6;
        CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        while (next < T2) {
            const int n = pull_check(d, cl, b.V, T2, &next, &ps, next);
            CHECK(n >= 0);
            if (n == 0) {
                if (pos == mm.size) break;
                CHECK(ml_decoder_push(d, mm.data + pos, 1, &used) == ML_OK);
                pos += used;
                continue;
            }
            if (next == 17) {
                /* frame 16, the second lifting segment's first: segment 1 (basis) is gone */
                CHECK(ml_decoder_seek_frame(d, 9) == ML_ERR_STATE);
                CHECK(ml_decoder_held_frames(d, &hf, &hn) == ML_ERR_STATE);
            }
            if (next == 32) {
                /* frame 31, the end of basis segment 3: itself only */
                CHECK(ml_decoder_held_frames(d, &hf, &hn) == ML_OK && hf == 24 && hn == 8);
            }
        }
        CHECK(next == T2);
        ml_decoder_destroy(d);
        free(cl);
        free(mm.data);
        anim_free(&b);
    }
}

int main(void)
{
    CHECK(ml_decoder_seek_frame(NULL, 0) == ML_ERR_INVALID_ARGUMENT);
    test_basis_segments();
    test_lifting_and_mixed();
    test_held_several();
    TEST_MAIN_END("test_replay");
}
