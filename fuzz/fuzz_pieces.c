/* Fuzz target: the same stream decoded in one piece and in pieces whose sizes come
 * from the input must give exactly the same frames (grid integers), the same final
 * status and the same error offset.
 *
 * Input: byte 0 = n (low 4 bits; bit 4 set: keep the stream's CRCs as they are,
 * else repair them so mutations reach the parsers; bits 5-7 = k: memory limit
 * 9216 + 1024 k^2 bytes, near the decoder's own needs, or the usual one for k = 0),
 * then n piece sizes (each byte b: a piece of b + 1 bytes, cycled; n = 0 means one
 * byte at a time), then the stream. */
#include "fuzz_common.h"

FUZZ_ENTRY(pieces)
{
    uint8_t *buf;
    size_t n, i;
    uint8_t pieces[16], one = 0;
    ml_decoder_config dc;
    fuzz_result whole, split;
    if (size < 1) return 0;
    n = data[0] % 16u;
    if (size < 1 + n) return 0;
    for (i = 0; i < n; i++) pieces[i] = data[1 + i];
    buf = fuzz_copy(data + 1 + n, size - 1 - n);
    if (!(data[0] & 0x10)) fuzz_fix_crcs(buf, size - 1 - n);
    fuzz_decoder_config(&dc, NULL);
    if (data[0] >> 5) dc.max_memory_bytes = 9216u + 1024u * (uint64_t)(data[0] >> 5) * (data[0] >> 5);
    fuzz_decode(&dc, buf, size - 1 - n, NULL, 0, 0, &whole);
    fuzz_decode(&dc, buf, size - 1 - n, n ? pieces : &one, n ? n : 1, 0, &split);
    if (whole.status != split.status || whole.frames != split.frames ||
        whole.error_offset != split.error_offset ||
        (whole.frames && memcmp(whole.digest, split.digest, whole.frames * sizeof(uint64_t)) != 0)) {
        fprintf(stderr, "pieces differ: whole status %d frames %u offset %llu, split status %d frames %u offset %llu\n",
                (int)whole.status, whole.frames, (unsigned long long)whole.error_offset,
                (int)split.status, split.frames, (unsigned long long)split.error_offset);
        abort();
    }
    fuzz_result_free(&whole);
    fuzz_result_free(&split);
    free(buf);
    return 0;
}
