/* Fuzz target: seeking. The stream is decoded from the start; a second decoder reads
 * it up to the connectivity, seeks to an input-chosen offset and reads the rest. The
 * frames after the seek must have increasing indices, and when the decode from the
 * start succeeded each must equal that decode's frame of the same index; no status,
 * crash or leak may depend on where the seek lands. Then ml_decoder_seek_frame into
 * the segments still held (basis ones; 1 to 4 kept, by byte 1's low bits): the
 * frames from there again, the same.
 *
 * Input: bytes 0-1 = the seek offset as a fraction of the stream (little-endian,
 * /65536; bit 0 set: moved to the next chunk boundary of the stream as parsed from
 * its start, where the oracle applies — inside a chunk the payload may itself hold
 * something that looks like a chunk), byte 2 bit 0 = resilient, bit 1 = repair CRCs,
 * bits 2-7 = piece size for the bytes after the seek (0: all at once), then the
 * stream. */
#include "fuzz_common.h"

/* Pulls every frame ready, indices increasing from *next (with from_next, the first
 * one *next itself), each equal to the whole decode's (when given) below max. */
static void hash_frames(ml_decoder *d, uint32_t V, int32_t *grid, uint64_t *digest, uint32_t max, uint32_t *next,
                        const fuzz_result *whole, int from_next)
{
    uint32_t idx;
    while (ml_decoder_pull_frame_grid(d, grid, &idx) == ML_OK) {
        uint64_t h = 1469598103934665603ull;
        FUZZ_CHECK(from_next ? idx == *next : idx >= *next);
        from_next = 0;
        *next = idx + 1;
        h = fuzz_hash(h, &idx, sizeof(idx));
        h = fuzz_hash(h, grid, (size_t)V * 3 * sizeof(int32_t));
        /* the decode from the start hashed its frames the same way (index, then values) */
        if (whole && idx < whole->frames && idx < max) FUZZ_CHECK(whole->digest[idx] == h);
        (void)digest;
    }
}

FUZZ_ENTRY(seek)
{
    uint8_t *buf;
    size_t n, pos = 0, used, piece, seek_at;
    ml_decoder_config dc;
    fuzz_result whole;
    ml_decoder *d;
    ml_stream_info info;
    int32_t *grid = NULL;
    uint32_t next = 0;
    ml_status s = ML_OK;
    int exact;
    if (size < 4) return 0;
    n = size - 3;
    buf = fuzz_copy(data + 3, n);
    if (data[2] & 2) fuzz_fix_crcs(buf, n);
    piece = (size_t)(data[2] >> 2);
    seek_at = (size_t)(((uint64_t)(data[0] | (data[1] << 8)) * n) >> 16);
    if (data[0] & 1) {
        /* the first top-level chunk boundary at or after the offset */
        size_t at = 8;
        while (at < seek_at && at + 12 <= n) {
            const uint32_t len = (uint32_t)buf[at] | ((uint32_t)buf[at + 1] << 8) | ((uint32_t)buf[at + 2] << 16) |
                                 ((uint32_t)buf[at + 3] << 24);
            if (len > n - at - 12) break;
            at += 12 + (size_t)len;
        }
        seek_at = at < n ? at : n;
    }
    fuzz_decoder_config(&dc, NULL);
    dc.resilient = data[2] & 1;
    dc.held_segments = 1u + (data[1] & 3u);   /* 1 to 4 basis segments kept */
    fuzz_decode(&dc, buf, n, NULL, 0, 0, &whole);
    /* the oracle holds when the whole decode delivered every frame in order */
    exact = (data[0] & 1) && whole.status == ML_OK && whole.frames_lost == 0 && whole.damages == 0;
    if (ml_decoder_create(&dc, &d) != ML_OK) { fuzz_result_free(&whole); free(buf); return 0; }
    /* up to the connectivity, one byte at a time so no GOP is read past it */
    while (pos < n && s == ML_OK) {
        const uint32_t *tri;
        uint32_t nt;
        if (ml_decoder_get_triangles(d, &tri, &nt) == ML_OK) break;
        s = ml_decoder_push(d, buf + pos, 1, &used);
        pos += used;
    }
    if (s == ML_OK && ml_decoder_get_info(d, &info) == ML_OK && ml_decoder_seek(d, seek_at) == ML_OK) {
        grid = (int32_t *)malloc((size_t)info.vertex_count * 3 * sizeof(int32_t));
        FUZZ_CHECK(grid != NULL);
        pos = seek_at;
        while (pos < n) {
            size_t want = n - pos;
            if (piece && want > piece) want = piece;
            s = ml_decoder_push(d, buf + pos, want, &used);
            pos += used;
            hash_frames(d, info.vertex_count, grid, NULL, exact ? whole.frames : 0, &next, exact ? &whole : NULL, 0);
            if (s != ML_OK) break;
        }
        if (s == ML_OK) ml_decoder_finish(d);
        hash_frames(d, info.vertex_count, grid, NULL, exact ? whole.frames : 0, &next, exact ? &whole : NULL, 0);
        if (exact) FUZZ_CHECK(next <= whole.frames);
        {
            /* then frames of the segment the decoder still holds, if any: the last
             * delivered, the middle one, one chosen by byte 1; each comes first and
             * its segment's later ones after it, equal to the whole decode's */
            const uint32_t delivered = next, cand[3] = { next ? next - 1 : 0, next / 2, (uint32_t)(data[1] * (uint64_t)next / 256) };
            uint64_t hf = 0;
            uint32_t hn = 0;
            const int held = ml_decoder_held_frames(d, &hf, &hn) == ML_OK;
            int k;
            /* what it says it holds is what seek_frame takes */
            if (held) FUZZ_CHECK(hn > 0 && hf + hn <= delivered && ml_decoder_seek_frame(d, hf + hn) != ML_OK);
            for (k = 0; k < 3; k++) {
                uint32_t again = cand[k];
                const int ok = ml_decoder_seek_frame(d, cand[k]) == ML_OK;
                /* (a frame of a held segment outside the run said held, after a gap
                 * that damage left, may be taken too) */
                if (held && cand[k] >= hf && cand[k] < hf + hn) FUZZ_CHECK(ok);
                if (!held) FUZZ_CHECK(!ok);
                if (!ok) continue;
                FUZZ_CHECK(cand[k] < delivered);
                hash_frames(d, info.vertex_count, grid, NULL, exact ? whole.frames : 0, &again, exact ? &whole : NULL, 1);
                FUZZ_CHECK(again > cand[k] && again <= delivered);
            }
        }
    }
    ml_decoder_destroy(d);
    free(grid);
    fuzz_result_free(&whole);
    free(buf);
    return 0;
}
