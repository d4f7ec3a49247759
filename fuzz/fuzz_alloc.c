/* Fuzz target: the decoder's allocator fails at an input-chosen call (or at every
 * call from then on). The decoder must report an error (never ML_OK), free
 * everything (the counting allocator ends with no live block) and never pass its
 * memory limit.
 *
 * Input: bytes 0-1 = the failing call (little-endian, 1-based; 0 = none), byte 2
 * bit 0 = sticky (every later call fails too), bit 1 = push in 7-byte pieces,
 * bit 2 = keep the stream's CRCs (else they are repaired); then the stream. */
#include "fuzz_common.h"

FUZZ_ENTRY(alloc)
{
    static const uint8_t seven = 6;
    uint8_t *buf;
    ml_decoder_config dc;
    fuzz_alloc counter;
    fuzz_result r;
    if (size < 3) return 0;
    memset(&counter, 0, sizeof(counter));
    counter.fail_at = (size_t)data[0] | ((size_t)data[1] << 8);
    counter.sticky = data[2] & 1;
    buf = fuzz_copy(data + 3, size - 3);
    if (!(data[2] & 4)) fuzz_fix_crcs(buf, size - 3);
    fuzz_decoder_config(&dc, &counter);
    fuzz_decode(&dc, buf, size - 3, &seven, (data[2] & 2) ? 1 : 0, 1, &r);
    FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
    FUZZ_CHECK(counter.peak <= FUZZ_MAX_MEMORY);
    /* a refused allocation always surfaces as an error */
    if (counter.failed) FUZZ_CHECK(r.status < 0);
    if (counter.failed && r.status != ML_ERR_OUT_OF_MEMORY) {
        /* the stream may have failed on its own first; then the same stream with a
         * working allocator fails the same way */
        fuzz_result again;
        fuzz_decoder_config(&dc, NULL);
        fuzz_decode(&dc, buf, size - 3, &seven, (data[2] & 2) ? 1 : 0, 1, &again);
        FUZZ_CHECK(again.status == r.status);
        fuzz_result_free(&again);
    }
    fuzz_result_free(&r);
    free(buf);
    return 0;
}
