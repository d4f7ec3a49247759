/* Delta + varint coding of the triangle list (see tri_code.h). */
#include "tri_code.h"

#include <stdlib.h>
#include "compress.h"

size_t tri_delta_code(const uint32_t *tri, uint32_t count, unsigned char **out)
{
    size_t i, n = 0;
    int64_t prev = 0;
    unsigned char *b = (unsigned char *)malloc((size_t)count * 3 * 5 + 1);
    *out = b;
    if (!b) return 0;
    for (i = 0; i < (size_t)count * 3; i++) {
        int64_t d = (int64_t)tri[i] - prev;
        uint64_t z = d < 0 ? ((uint64_t)(-d) << 1) - 1 : (uint64_t)d << 1;
        prev = tri[i];
        while (z >= 0x80) { b[n++] = (unsigned char)(z | 0x80); z >>= 7; }
        b[n++] = (unsigned char)z;
    }
    return n;
}

int tri_delta_decode(const unsigned char *in, size_t n, uint32_t *tri, uint32_t count)
{
    size_t i, p = 0;
    int64_t prev = 0;
    for (i = 0; i < (size_t)count * 3; i++) {
        uint64_t z = 0;
        int shift = 0;
        for (;;) {
            if (p >= n || shift > 35) return -1;
            z |= (uint64_t)(in[p] & 0x7f) << shift;
            shift += 7;
            if (!(in[p++] & 0x80)) break;
        }
        prev += (z & 1) ? -(int64_t)((z + 1) >> 1) : (int64_t)(z >> 1);
        tri[i] = (uint32_t)prev;
    }
    return p == n ? 0 : -1;
}

size_t tri_compressed_size(const uint32_t *tri, uint32_t count, int kind)
{
    unsigned char *raw, *c;
    size_t n = tri_delta_code(tri, count, &raw), cn = 0;
    if (n && comp_compress((comp_kind)kind, raw, n, &c, &cn) == 0) free(c);
    free(raw);
    return cn;
}
