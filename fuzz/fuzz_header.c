/* Fuzz target: the container and header parsers alone. The input goes through the
 * incremental chunk reader (ml_chunk_reader_feed) in pieces; every verified chunk
 * is checked (valid type, length within the limit, offsets consistent), every HEAD
 * payload goes through ml_header_parse (an accepted header packs back to the same
 * bytes, flags aside) and every GOPD header through ml_gop_parse_header_mode (the
 * layout of the last HEAD's mode). The raw input is also
 * given to ml_header_parse directly.
 *
 * Input: byte 0 = piece size - 1 for the reader (odd: the stream's CRCs are
 * repaired first, so mutated chunks reach the header parsers), then the stream. */
#include "fuzz_common.h"
#include "chunk.h"
#include "gop_codec.h"
#include "header.h"
#include "quantizer.h"

static void header_check(const uint8_t *p, uint32_t n, uint32_t *levels, int *mixed)
{
    ml_stream_info info;
    ml_status s = ml_header_parse(p, n, &info);
    FUZZ_CHECK(s == ML_OK || s == ML_ERR_CORRUPT || s == ML_ERR_UNSUPPORTED);
    if (s == ML_OK) {
        uint8_t packed[ML_HEAD_SIZE];
        FUZZ_CHECK(n == ML_HEAD_SIZE);
        FUZZ_CHECK(info.vertex_count >= 1 && info.levels <= ML_MAX_LEVELS && (unsigned)info.filter <= 3);
        FUZZ_CHECK(info.grid_bits >= ML_MIN_GRID_BITS && info.grid_bits <= ML_MAX_GRID_BITS);
        FUZZ_CHECK(info.grid_step > 0.0f && info.format_version >= 1 && info.format_version <= ML_FORMAT_VERSION);
        ml_header_pack(&info, packed);   /* every field but the flags packs back as it was */
        FUZZ_CHECK(memcmp(packed, p, 2) == 0 && memcmp(packed + 4, p + 4, ML_HEAD_SIZE - 4) == 0);
        FUZZ_CHECK(info.mode != ML_MODE_MIXED || (info.format_version >= 5 && info.segment_gops >= 1));
        if (levels) *levels = info.levels;
        if (mixed) *mixed = info.mode == ML_MODE_MIXED;
    }
}

FUZZ_ENTRY(header)
{
    uint8_t *buf;
    size_t n, pos = 0, piece;
    ml_chunk_reader r;
    ml_allocator a;
    fuzz_alloc counter;
    uint32_t levels = 4;
    int mixed = 0;   /* the last HEAD's mode 2: GOPD headers carry first_frame */
    if (size < 1) return 0;
    piece = (size_t)data[0] + 1;
    n = size - 1;
    buf = fuzz_copy(data + 1, n);
    if (data[0] & 1) fuzz_fix_crcs(buf, n);
    header_check(buf, (uint32_t)n, NULL, NULL);
    memset(&counter, 0, sizeof(counter));
    a.alloc = fuzz_alloc_fn;
    a.free = fuzz_free_fn;
    a.user = &counter;
    ml_chunk_reader_init(&r, &a, FUZZ_MAX_CHUNK);
    while (pos < n) {
        size_t want = n - pos < piece ? n - pos : piece, used = 0;
        int done = 0;
        ml_status s = ml_chunk_reader_feed(&r, buf + pos, want, &used, &done);
        FUZZ_CHECK(used <= want);
        pos += used;
        FUZZ_CHECK(r.offset == pos);
        if (s != ML_OK) {
            FUZZ_CHECK(s == ML_ERR_BAD_SIGNATURE || s == ML_ERR_CORRUPT || s == ML_ERR_LIMIT ||
                       s == ML_ERR_BAD_CRC);
            break;
        }
        FUZZ_CHECK(done || used == want);
        if (done) {
            FUZZ_CHECK(ml_chunk_type_valid(r.type) && r.length <= FUZZ_MAX_CHUNK);
            FUZZ_CHECK(r.payload.size == r.length);
            FUZZ_CHECK(r.chunk_offset + ML_CHUNK_OVERHEAD + r.length == r.offset);
            FUZZ_CHECK(ml_chunk_reader_at_boundary(&r));
            if (memcmp(r.type, "HEAD", 4) == 0) header_check(r.payload.data, r.length, &levels, &mixed);
            if (memcmp(r.type, "GOPD", 4) == 0) {
                ml_gop_header h;
                uint32_t off = 0, b, ax;
                if (ml_gop_parse_header_mode(r.payload.data, r.length, levels, mixed, &h, &off) == ML_OK) {
                    /* (bits 1..3: the LF temporal modes, version 3; bit 4: a mixed
                     * stream's segment start, version 5) */
                    FUZZ_CHECK(off <= r.length && off >= (mixed ? 12u : 8u) &&
                               (h.flags & ~(ML_GOP_LAST_OF_SEGMENT | ML_GOP_LF_TEMPORAL_ALL |
                                            (mixed ? ML_GOP_SEGMENT_START : 0u))) == 0);
                    for (b = 0; b <= levels; b++)
                        for (ax = 0; ax < 3; ax++)
                            FUZZ_CHECK(h.step[b][ax] >= 1 && h.step[b][ax] <= ML_STEP_MAX && h.bias[b][ax] <= 15);
                }
            }
        }
    }
    ml_chunk_reader_free(&r);
    FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
    free(buf);
    return 0;
}
