/* General-purpose compressors as one call each, whole buffer in, whole buffer out:
 * zstd at level 19 (`zstd -19`), xz at preset 9 (`xz -9`, the .xz container as the
 * command writes it), and zlib deflate at level 9 for the connectivity figure. */
#ifndef COMPRESS_H
#define COMPRESS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum comp_kind { COMP_ZSTD, COMP_XZ, COMP_DEFLATE } comp_kind;

const char *comp_name(comp_kind k);

/* Compresses n bytes of src into a new malloc'd buffer (*out, *out_n). Returns 0,
 * or -1 (and prints why). */
int comp_compress(comp_kind k, const void *src, size_t n, unsigned char **out, size_t *out_n);

/* Decompresses into dst, which must hold exactly dst_n bytes (the stream's producer
 * knows the size). Returns 0, or -1 when the data is corrupt or the size differs. */
int comp_decompress(comp_kind k, const void *src, size_t n, void *dst, size_t dst_n);

#ifdef __cplusplus
}
#endif
#endif
