/* Zigzag LEB128 integers in a growable byte buffer: the integer streams of the PCA
 * coders are written this way before the general-purpose compressor. */
#ifndef VARINT_H
#define VARINT_H

#include <stddef.h>
#include <stdint.h>

typedef struct bytebuf { unsigned char *data; size_t size, cap; int failed; } bytebuf;

void bb_put(bytebuf *b, const void *src, size_t n);
void bb_put_u32(bytebuf *b, uint32_t v);
void bb_put_f32(bytebuf *b, float v);
void bb_put_varint(bytebuf *b, int64_t v);   /* zigzag, then 7 bits a byte */

typedef struct bytereader { const unsigned char *p; size_t n, pos; int failed; } bytereader;

uint32_t br_u32(bytereader *r);
float br_f32(bytereader *r);
int64_t br_varint(bytereader *r);
/* The byte size of v as bb_put_varint writes it. */
int varint_size(int64_t v);

#endif
