/* The CONN chunk: the triangle list. Method 0 (format version 1): the 3T indices as
 * zigzag LEB128 varints of the difference to the previous index (the first to 0),
 * deflated with zlib. */
#ifndef ML_CONNECTIVITY_H
#define ML_CONNECTIVITY_H

#include <stdint.h>
#include "meshlift.h"
#include "buffer.h"

#define ML_CONN_TRIANGLE_LIST 0

/* Appends the CONN payload for the triangles to out. Returns ML_OK or
 * ML_ERR_OUT_OF_MEMORY. */
ml_status ml_conn_encode(const uint32_t *tri, uint32_t triangle_count, ml_buffer *out,
                         const ml_allocator *a);

/* Decodes a CONN payload into tri (3*triangle_count entries, allocated by the caller),
 * checking every index against vertex_count. Returns ML_OK, ML_ERR_UNSUPPORTED
 * (unknown method) or ML_ERR_CORRUPT. */
ml_status ml_conn_decode(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                         uint32_t triangle_count, uint32_t *tri, const ml_allocator *a);

#endif
