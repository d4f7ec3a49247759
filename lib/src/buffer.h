/* A growable byte buffer on the caller's allocator (encoder-side chunk assembly). */
#ifndef ML_BUFFER_H
#define ML_BUFFER_H

#include <stddef.h>
#include <stdint.h>
#include "memory.h"

typedef struct ml_buffer {
    uint8_t *data;
    size_t size;
    size_t capacity;
    const ml_allocator *allocator;
    int failed;            /* an allocation failed; further appends are dropped */
} ml_buffer;

void ml_buffer_init(ml_buffer *b, const ml_allocator *a);
void ml_buffer_free(ml_buffer *b);
/* Makes room for extra more bytes; returns 0 on allocation failure (sets failed). */
int ml_buffer_reserve(ml_buffer *b, size_t extra);
void ml_buffer_append(ml_buffer *b, const void *data, size_t size);
void ml_buffer_append_u8(ml_buffer *b, uint32_t v);
void ml_buffer_append_u16(ml_buffer *b, uint32_t v);
void ml_buffer_append_u32(ml_buffer *b, uint32_t v);
void ml_buffer_append_varint(ml_buffer *b, uint32_t v);

#endif
