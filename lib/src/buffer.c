#include "buffer.h"

#include <string.h>
#include "bytes.h"

void ml_buffer_init(ml_buffer *b, const ml_allocator *a)
{
    b->data = NULL; b->size = 0; b->capacity = 0; b->allocator = a; b->failed = 0;
}

void ml_buffer_free(ml_buffer *b)
{
    ml_free(b->allocator, b->data);
    b->data = NULL; b->size = b->capacity = 0;
}

int ml_buffer_reserve(ml_buffer *b, size_t extra)
{
    size_t need;
    if (b->failed) return 0;
    if (extra > ((size_t)-1) - b->size) { b->failed = 1; return 0; }
    need = b->size + extra;
    /* One doubling at a time, so the allocations a buffer makes depend only on the
     * sizes it reaches, never on how its bytes were split into appends: the
     * decoder's memory limit then fails the same way however the input arrives.
     * (The steps before the content is appended copy only what is already held.) */
    while (need > b->capacity) {
        size_t cap = b->capacity ? (b->capacity > ((size_t)-1) / 2 ? need : b->capacity * 2) : 256;
        uint8_t *p = (uint8_t *)ml_alloc_array(b->allocator, cap, 1);
        if (!p) { b->failed = 1; return 0; }
        if (b->size) memcpy(p, b->data, b->size);
        ml_free(b->allocator, b->data);
        b->data = p;
        b->capacity = cap;
    }
    return 1;
}

void ml_buffer_append(ml_buffer *b, const void *data, size_t size)
{
    if (!size || !ml_buffer_reserve(b, size)) return;
    memcpy(b->data + b->size, data, size);
    b->size += size;
}

void ml_buffer_append_u8(ml_buffer *b, uint32_t v) { uint8_t c = (uint8_t)v; ml_buffer_append(b, &c, 1); }
void ml_buffer_append_u16(ml_buffer *b, uint32_t v) { uint8_t t[2]; ml_put_u16(t, v); ml_buffer_append(b, t, 2); }
void ml_buffer_append_u32(ml_buffer *b, uint32_t v) { uint8_t t[4]; ml_put_u32(t, v); ml_buffer_append(b, t, 4); }
void ml_buffer_append_varint(ml_buffer *b, uint32_t v)
{
    uint8_t t[5];
    ml_buffer_append(b, t, ml_put_varint(t, v));
}
