/* The triangle list as bytes a general compressor can squeeze: each index written as
 * the zigzag varint of its difference from the previous index. Used to count the
 * connectivity of the peers that have no mesh coder of their own. */
#ifndef TRI_CODE_H
#define TRI_CODE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Writes the delta-coded list into a new malloc'd buffer; returns its size (0 on
 * failure). */
size_t tri_delta_code(const uint32_t *tri, uint32_t count, unsigned char **out);

/* Reads it back into tri (3 * count indices). Returns 0, or -1 if it is malformed. */
int tri_delta_decode(const unsigned char *in, size_t n, uint32_t *tri, uint32_t count);

/* Size of the delta-coded list once compressed with kind (a comp_kind). */
size_t tri_compressed_size(const uint32_t *tri, uint32_t count, int kind);

#ifdef __cplusplus
}
#endif
#endif
