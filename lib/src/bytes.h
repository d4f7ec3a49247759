/* Little-endian fields and LEB128 varints, the only integer encodings of the format. */
#ifndef ML_BYTES_H
#define ML_BYTES_H

#include <stddef.h>
#include <stdint.h>

static inline void ml_put_u16(uint8_t *p, uint32_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static inline void ml_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
static inline uint32_t ml_get_u16(const uint8_t *p) { return (uint32_t)p[0] | ((uint32_t)p[1] << 8); }
static inline uint32_t ml_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

/* A bounded reader over a byte span; every read checks the remaining size and sets
 * failed instead of reading past the end. */
typedef struct ml_reader {
    const uint8_t *data;
    size_t size;
    size_t pos;
    int failed;
} ml_reader;

static inline void ml_reader_init(ml_reader *r, const uint8_t *data, size_t size)
{
    r->data = data; r->size = size; r->pos = 0; r->failed = 0;
}
static inline uint32_t ml_read_u8(ml_reader *r)
{
    if (r->pos + 1 > r->size) { r->failed = 1; return 0; }
    return r->data[r->pos++];
}
static inline uint32_t ml_read_u16(ml_reader *r)
{
    uint32_t v;
    if (r->size - r->pos < 2 || r->pos > r->size) { r->failed = 1; return 0; }
    v = ml_get_u16(r->data + r->pos); r->pos += 2; return v;
}
static inline uint32_t ml_read_u32(ml_reader *r)
{
    uint32_t v;
    if (r->pos > r->size || r->size - r->pos < 4) { r->failed = 1; return 0; }
    v = ml_get_u32(r->data + r->pos); r->pos += 4; return v;
}
/* Unsigned LEB128 of at most 5 bytes holding a value below 2^32. */
static inline uint32_t ml_read_varint(ml_reader *r)
{
    uint32_t v = 0;
    int shift;
    for (shift = 0; shift < 35; shift += 7) {
        uint32_t b = ml_read_u8(r);
        if (r->failed) return 0;
        if (shift == 28 && (b & 0x70)) { r->failed = 1; return 0; }
        v |= (b & 0x7F) << shift;
        if (!(b & 0x80)) return v;
    }
    r->failed = 1;
    return 0;
}
/* Writes v as LEB128 into p (room for 5 bytes); returns the bytes written. */
static inline size_t ml_put_varint(uint8_t *p, uint32_t v)
{
    size_t n = 0;
    while (v >= 0x80) { p[n++] = (uint8_t)(v | 0x80); v >>= 7; }
    p[n++] = (uint8_t)v;
    return n;
}

static inline uint32_t ml_float_bits(float f)
{
    union { float f; uint32_t u; } c; c.f = f; return c.u;
}
static inline float ml_bits_float(uint32_t u)
{
    union { float f; uint32_t u; } c; c.u = u; return c.f;
}

#endif
