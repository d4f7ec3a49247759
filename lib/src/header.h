/* The HEAD chunk payload (48 bytes in format version 1; spec/format.md "HEAD"). */
#ifndef ML_HEADER_H
#define ML_HEADER_H

#include <stdint.h>
#include "meshlift.h"

#define ML_HEAD_SIZE 48
/* The format versions the encoder writes, each the lowest that expresses the
 * stream (so that older decoders read it): the lifting mode's streams are those of
 * version 4, the basis and mixed modes' those of version 6 (the BSEG's 16-bit
 * form), and a stream with a permutation part (the input order kept) is version 7
 * (its vertex lists, spec section 4.4) in every mode, and one whose permutation
 * part has its vertices only (HEAD flag bit 1) version 8; one whose CONN names
 * another stream's (method 2: the encoder was given a mesh) version 9. */
#define ML_FORMAT_VERSION_SINGLE_MODE 4
#define ML_FORMAT_VERSION_BSEG16 6
#define ML_FORMAT_VERSION_PERMUTATION 7
#define ML_FORMAT_VERSION_TRIANGLE_ORDER 8
#define ML_FORMAT_VERSION_EXTERNAL_CONN 9

void ml_header_pack(const ml_stream_info *info, uint8_t out[ML_HEAD_SIZE]);
/* Parses and validates a HEAD payload. Returns ML_OK, ML_ERR_UNSUPPORTED (newer
 * format version), or ML_ERR_CORRUPT (a field out of its range). */
ml_status ml_header_parse(const uint8_t *payload, uint32_t size, ml_stream_info *info);

/* HEAD flags (u16 at offset 2). Bit 0 (format version >= 2): vertices and triangles
 * in the connectivity coder's traversal order (no permutation in CONN). Bit 1
 * (version >= 8, bit 0 clear): the vertices in the input's order, the triangles in
 * the coder's (the permutation part has its vertex part only). */
#define ML_HEAD_FLAGS_KNOWN 3u
void ml_header_pack_flags(const ml_stream_info *info, uint32_t flags, uint8_t out[ML_HEAD_SIZE]);
/* As ml_header_parse, also giving the flags (an unknown flag, or any flag in a
 * version 1 header, is corrupt). */
ml_status ml_header_parse_flags(const uint8_t *payload, uint32_t size, ml_stream_info *info,
                                uint32_t *flags);

#endif
