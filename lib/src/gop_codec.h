/* The GOPD chunk: every coefficient whose time position falls in one GOP of 2^N
 * frames — the low-band frame of level N and the high-band frames of levels N..1 —
 * quantized per subband (band x axis) and range coded. The payload is
 *   u32 gop index | u8 flags (bit 0: last GOP of its segment) | u8 0 | u16 frames
 *   step table: for band LF, HF_N .. HF_1, for axis x, y, z: varint step, u8 bias
 *   range-coded coefficients in the same band order (spec/format.md "GOPD").
 * Every array (one axis of one coefficient frame) is coded as the residual of a
 * spatial prediction: each vertex's quantized value minus the rounded mean of its
 * mesh neighbours already decoded (format version 2; version 1 coded the low band
 * as differences along the vertex index, the paper's geometric differential
 * coding, and high bands directly). Models restart every GOP so
 * each chunk decodes on its own. */
#ifndef ML_GOP_CODEC_H
#define ML_GOP_CODEC_H

#include <stdint.h>
#include "meshlift.h"
#include "buffer.h"
#include "mesh_adjacency.h"

#define ML_GOP_LAST_OF_SEGMENT 1u
/* Format version 3: bit 1 + a set when axis a of the low band is predicted from the
 * previous GOP's low band of the same segment (never in a segment's first GOP). */
#define ML_GOP_LF_TEMPORAL(a) (2u << (a))
#define ML_GOP_LF_TEMPORAL_ALL 14u
/* Format version 5, mixed mode only: set on the first GOP of each lifting segment,
 * which cannot be told from the GOP index there (basis segments take indices too). */
#define ML_GOP_SEGMENT_START 16u
#define ML_MAX_GOP_HIGH (1u << (ML_MAX_LEVELS - 1))  /* high frames of level 1 per GOP */

/* Which coefficients a GOP holds. Band b = 0 is the low band, b = j the high band
 * of level j. */
typedef struct ml_gop_layout {
    uint32_t levels;
    uint32_t high_first[ML_MAX_LEVELS + 1]; /* first high index of level j in this GOP */
    uint32_t high_count[ML_MAX_LEVELS + 1]; /* how many */
} ml_gop_layout;

/* Layout of local GOP g of a segment; seg_len is the segment's frame count, or 0
 * while it is not known (then g is not the segment's last GOP). */
void ml_gop_layout_of(uint32_t levels, uint32_t g, uint32_t seg_len, ml_gop_layout *out);

typedef struct ml_gop_header {
    uint32_t gop_index;
    uint32_t flags;
    uint32_t frame_count;
    int mixed;                /* mixed mode (HEAD mode 2): first_frame is in the payload */
    uint32_t first_frame;     /* ... the stream index of the GOP's frame 0 */
    uint32_t step[ML_MAX_LEVELS + 1][3];
    uint32_t bias[ML_MAX_LEVELS + 1][3];
} ml_gop_header;

/* Coefficient frames (vertex_count*3 int32, xyz interleaved) of one GOP. */
typedef struct ml_gop_frames {
    int32_t *low;
    int32_t *high[ML_MAX_LEVELS + 1][ML_MAX_GOP_HIGH];
} ml_gop_frames;

/* Appends the GOPD payload: header, then the coefficients of `frames` quantized
 * with the header's steps. Every array is coded as the residual of the spatial
 * prediction over `adj` (format version 2); a low-band axis with its
 * ML_GOP_LF_TEMPORAL flag set predicts from prev_low first (the previous GOP's
 * dequantized low band, ml_gop_lf_reconstruct; needed only then). scratch holds
 * vertex_count*4 int32. Returns ML_OK or ML_ERR_OUT_OF_MEMORY. */
ml_status ml_gop_encode(ml_buffer *out, const ml_gop_header *h, const ml_gop_layout *lay,
                        const ml_gop_frames *frames, uint32_t vertex_count, const ml_adjacency *adj,
                        const int32_t *prev_low, int32_t *scratch);
/* ml_gop_encode that also leaves every array's quantized values (before any
 * prediction) in `quantized` (frames laid out as `frames`), for the encoder's error
 * measurement; quantized NULL: ml_gop_encode. */
ml_status ml_gop_encode_keep(ml_buffer *out, const ml_gop_header *h, const ml_gop_layout *lay,
                             const ml_gop_frames *frames, uint32_t vertex_count, const ml_adjacency *adj,
                             const int32_t *prev_low, int32_t *scratch, const ml_gop_frames *quantized);

/* The low-band prediction modes the encoder should flag (ML_GOP_LF_TEMPORAL bits):
 * each axis whose residuals cost fewer bits (ml_coef_cost with a fresh model, the
 * coder's own models) predicted from prev_low then spatially than spatially alone,
 * at the header's low-band step. scratch holds vertex_count*5 int32. */
uint32_t ml_gop_lf_modes(const ml_gop_header *h, const int32_t *low, const int32_t *prev_low,
                         uint32_t vertex_count, const ml_adjacency *adj, const float *cost_table,
                         int32_t *scratch);

/* The dequantized low band a decoder holds after this GOP (the next GOP's prev_low):
 * low quantized at the header's step and dequantized, into out (3V). */
void ml_gop_lf_reconstruct(const ml_gop_header *h, const int32_t *low, uint32_t vertex_count, int32_t *out);

/* Parses the header part of a GOPD payload of a lifting-mode stream; *data_offset
 * receives where the coded coefficients start. Returns ML_OK or ML_ERR_CORRUPT. */
ml_status ml_gop_parse_header(const uint8_t *p, uint32_t size, uint32_t levels,
                              ml_gop_header *h, uint32_t *data_offset);
/* The same for either layout: mixed nonzero for a mixed-mode stream (first_frame
 * after frame_count, flag ML_GOP_SEGMENT_START allowed). */
ml_status ml_gop_parse_header_mode(const uint8_t *p, uint32_t size, uint32_t levels, int mixed,
                                   ml_gop_header *h, uint32_t *data_offset);

/* Decodes and dequantizes the coefficients into `frames` (the transform's slots).
 * adj: the spatial prediction of format version 2; NULL for version 1 (the low band
 * as differences along the vertex index, high bands as they are). prev_low: the
 * previous GOP's dequantized low band of the segment (3V), for the axes flagged
 * ML_GOP_LF_TEMPORAL; NULL when there is none (then such a flag is corrupt).
 * Returns ML_OK or ML_ERR_CORRUPT. */
ml_status ml_gop_decode(const uint8_t *data, uint32_t size, const ml_gop_header *h,
                        const ml_gop_layout *lay, const ml_gop_frames *frames,
                        uint32_t vertex_count, const ml_adjacency *adj, const int32_t *prev_low);

/* Where ml_gop_decode_to gives a GOP's high-band frames instead of dequantizing
 * them into frames->high (which it leaves alone): each frame is decoded into
 * `scratch` (3 x vertex_count int32) and handed to `put` as its quantized values,
 * in the payload's order (coarsest band first, frames in time order), with its
 * per-axis steps and reconstruction offsets; q is NULL for a frame coded all zero.
 * A put returning 0 (out of memory) ends the decode with ML_ERR_OUT_OF_MEMORY. The
 * GOP may still fail after a put: the receiver holds what it was given until the
 * decode returns ML_OK. */
typedef struct ml_gop_sink {
    int (*put)(void *user, uint32_t band, const int32_t *q, const uint32_t step[3], const uint32_t offset[3]);
    void *user;
    int32_t *scratch;
} ml_gop_sink;

/* ml_gop_decode with the high bands given to sink (format version 2 and later,
 * adj not NULL; otherwise as ml_gop_decode). */
ml_status ml_gop_decode_to(const uint8_t *data, uint32_t size, const ml_gop_header *h,
                           const ml_gop_layout *lay, const ml_gop_frames *frames,
                           uint32_t vertex_count, const ml_adjacency *adj, const int32_t *prev_low,
                           const ml_gop_sink *sink);

#endif
