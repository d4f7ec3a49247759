/* Wrappers over libzstd, liblzma and zlib (see compress.h). */
#include "compress.h"

#include <lzma.h>
#include <stdio.h>
#include <stdlib.h>
#include <zlib.h>
#include <zstd.h>

const char *comp_name(comp_kind k)
{
    return k == COMP_ZSTD ? "zstd-19" : k == COMP_XZ ? "xz-9" : "deflate-9";
}

int comp_compress(comp_kind k, const void *src, size_t n, unsigned char **out, size_t *out_n)
{
    size_t cap;
    unsigned char *buf;
    *out = NULL; *out_n = 0;
    if (k == COMP_ZSTD) {
        size_t r;
        cap = ZSTD_compressBound(n);
        if (!(buf = (unsigned char *)malloc(cap))) return -1;
        r = ZSTD_compress(buf, cap, src, n, 19);
        if (ZSTD_isError(r)) { fprintf(stderr, "zstd: %s\n", ZSTD_getErrorName(r)); free(buf); return -1; }
        *out_n = r;
    } else if (k == COMP_XZ) {
        size_t pos = 0;
        lzma_ret r;
        cap = lzma_stream_buffer_bound(n);
        if (!(buf = (unsigned char *)malloc(cap))) return -1;
        r = lzma_easy_buffer_encode(9, LZMA_CHECK_CRC64, NULL, (const uint8_t *)src, n, buf, &pos, cap);
        if (r != LZMA_OK) { fprintf(stderr, "xz: error %d\n", (int)r); free(buf); return -1; }
        *out_n = pos;
    } else {
        uLongf len;
        cap = compressBound((uLong)n);
        if (!(buf = (unsigned char *)malloc(cap))) return -1;
        len = (uLongf)cap;
        if (compress2(buf, &len, (const Bytef *)src, (uLong)n, 9) != Z_OK) { free(buf); return -1; }
        *out_n = len;
    }
    *out = buf;
    return 0;
}

int comp_decompress(comp_kind k, const void *src, size_t n, void *dst, size_t dst_n)
{
    if (k == COMP_ZSTD) {
        size_t r = ZSTD_decompress(dst, dst_n, src, n);
        return ZSTD_isError(r) || r != dst_n ? -1 : 0;
    } else if (k == COMP_XZ) {
        uint64_t memlimit = UINT64_MAX;
        size_t in_pos = 0, out_pos = 0;
        lzma_ret r = lzma_stream_buffer_decode(&memlimit, 0, NULL, (const uint8_t *)src, &in_pos, n,
                                               (uint8_t *)dst, &out_pos, dst_n);
        return r != LZMA_OK || out_pos != dst_n ? -1 : 0;
    } else {
        uLongf len = (uLongf)dst_n;
        return uncompress((Bytef *)dst, &len, (const Bytef *)src, (uLong)n) != Z_OK || len != dst_n ? -1 : 0;
    }
}
