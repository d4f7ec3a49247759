/* Byte buffer and zigzag varints (see varint.h). Floats are stored as their IEEE
 * bits, little-endian. */
#include "varint.h"

#include <stdlib.h>
#include <string.h>

void bb_put(bytebuf *b, const void *src, size_t n)
{
    if (b->failed) return;
    if (b->size + n > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        unsigned char *p;
        while (cap < b->size + n) cap *= 2;
        if (!(p = (unsigned char *)realloc(b->data, cap))) { b->failed = 1; return; }
        b->data = p; b->cap = cap;
    }
    memcpy(b->data + b->size, src, n);
    b->size += n;
}

void bb_put_u32(bytebuf *b, uint32_t v)
{
    unsigned char c[4] = { (unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16), (unsigned char)(v >> 24) };
    bb_put(b, c, 4);
}

void bb_put_f32(bytebuf *b, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    bb_put_u32(b, u);
}

void bb_put_varint(bytebuf *b, int64_t v)
{
    uint64_t z = v < 0 ? ((uint64_t)(-(v + 1)) << 1) | 1 : (uint64_t)v << 1;
    unsigned char c[10];
    int n = 0;
    while (z >= 0x80) { c[n++] = (unsigned char)(z | 0x80); z >>= 7; }
    c[n++] = (unsigned char)z;
    bb_put(b, c, (size_t)n);
}

int varint_size(int64_t v)
{
    uint64_t z = v < 0 ? ((uint64_t)(-(v + 1)) << 1) | 1 : (uint64_t)v << 1;
    int n = 1;
    while (z >= 0x80) { z >>= 7; n++; }
    return n;
}

uint32_t br_u32(bytereader *r)
{
    const unsigned char *c = r->p + r->pos;
    if (r->pos + 4 > r->n) { r->failed = 1; return 0; }
    r->pos += 4;
    return (uint32_t)c[0] | (uint32_t)c[1] << 8 | (uint32_t)c[2] << 16 | (uint32_t)c[3] << 24;
}

float br_f32(bytereader *r)
{
    uint32_t u = br_u32(r);
    float v;
    memcpy(&v, &u, 4);
    return v;
}

int64_t br_varint(bytereader *r)
{
    uint64_t z = 0;
    int shift = 0;
    for (;;) {
        unsigned char c;
        if (r->pos >= r->n || shift > 63) { r->failed = 1; return 0; }
        c = r->p[r->pos++];
        z |= (uint64_t)(c & 0x7f) << shift;
        shift += 7;
        if (!(c & 0x80)) break;
    }
    return (z & 1) ? -(int64_t)(z >> 1) - 1 : (int64_t)(z >> 1);
}
