/* The container: an 8-byte signature, then chunks
 *   u32 payload length | 4-byte type | payload | u32 CRC-32 of type and payload
 * (little-endian; CRC-32 as zlib's crc32). A type whose first byte is an upper-case
 * letter is critical (a decoder that does not know it must stop); lower-case is
 * ancillary (skipped). The reader is incremental: bytes go in in pieces of any size,
 * a chunk comes out once all of it has arrived and its CRC matched. */
#ifndef ML_CHUNK_H
#define ML_CHUNK_H

#include <stddef.h>
#include <stdint.h>
#include "meshlift.h"
#include "buffer.h"

#define ML_SIGNATURE_SIZE 8
extern const uint8_t ml_signature[ML_SIGNATURE_SIZE];

#define ML_CHUNK_OVERHEAD 12

/* Writes one chunk through the callback. Returns ML_OK or ML_ERR_WRITE. */
ml_status ml_chunk_write(ml_write_fn write, void *user, const char type[4],
                         const uint8_t *payload, uint32_t size);

/* Writes a chunk of `size` zero bytes (padding, as the `fill` chunk). */
ml_status ml_chunk_write_zeros(ml_write_fn write, void *user, const char type[4], uint32_t size);

/* Work bound (spec/format.md section 13): n_g * (V + T) of a GOPD must not exceed
 * ML_WORK_PER_BYTE times the bytes of the GOPD chunk and of the ancillary chunks
 * directly before it. Encoders pad with a `fill` chunk where it would. */
#define ML_WORK_PER_BYTE 8192u
#define ML_FILL_TYPE "fill"

static inline int ml_chunk_is_critical(const char type[4]) { return type[0] >= 'A' && type[0] <= 'Z'; }
/* Every type byte must be an ASCII letter or digit. */
int ml_chunk_type_valid(const char type[4]);

typedef enum ml_chunk_state {
    ML_CHUNK_SIGNATURE,
    ML_CHUNK_HEADER,
    ML_CHUNK_PAYLOAD,
    ML_CHUNK_CRC
} ml_chunk_state;

typedef struct ml_chunk_reader {
    ml_chunk_state state;
    uint8_t head[8];          /* signature / length+type / CRC bytes being collected */
    uint32_t head_fill;
    char type[4];
    uint32_t length;
    uint32_t max_length;
    ml_buffer payload;        /* grows as bytes arrive, never ahead of them */
    uint64_t offset;          /* input offset of the next byte */
    uint64_t chunk_offset;    /* input offset of the current chunk's first byte */
} ml_chunk_reader;

void ml_chunk_reader_init(ml_chunk_reader *r, const ml_allocator *a, uint32_t max_length);
void ml_chunk_reader_free(ml_chunk_reader *r);
/* Consumes bytes from data[0..size) until a chunk is complete or the input runs out;
 * *used receives the bytes taken. Returns ML_OK with *done = 1 when a verified chunk
 * is available in r->type / r->payload (valid until the next call), ML_OK with
 * *done = 0 when more input is needed, or an error (bad signature, bad CRC, invalid
 * type, length over the limit, out of memory). */
ml_status ml_chunk_reader_feed(ml_chunk_reader *r, const uint8_t *data, size_t size,
                               size_t *used, int *done);
/* Resilient decoding: after the reader failed on a chunk (bad CRC, invalid type,
 * length over the limit), appends to out the bytes it consumed of that chunk from
 * the chunk's second byte on (the place to look for the next chunk header). Returns
 * 0 if out ran out of memory. */
int ml_chunk_reader_take_failed(const ml_chunk_reader *r, ml_buffer *out);
/* Sets the reader to expect a chunk header at input offset `offset`. */
void ml_chunk_reader_restart(ml_chunk_reader *r, uint64_t offset);
/* Nonzero if the reader stopped between chunks (a clean place for input to end). */
int ml_chunk_reader_at_boundary(const ml_chunk_reader *r);

#endif
