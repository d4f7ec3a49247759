/* The encoder's measurement of its own reconstruction error: each coded GOP's
 * quantization error (the coefficients minus what the decoder will reconstruct
 * from the chunk: the dequantized quantized coefficients) goes through the
 * streaming inverse transform, and the squared error of every frame it yields is
 * added up. It lags the encoder by the transform's look-ahead; the streaming
 * quality targets use it to correct the allocation's distortion model (which
 * assumes independent coefficient errors). */
#ifndef ML_ERROR_SYNTH_H
#define ML_ERROR_SYNTH_H

#include <stddef.h>
#include <stdint.h>
#include "meshlift.h"
#include "lifting.h"
#include "gop_codec.h"
#include "mesh_adjacency.h"

typedef struct ml_error_synth {
    ml_lift_inv transform;
    int ready;
    uint32_t levels;
    uint32_t seg_taken;       /* frames of the current segment measured */
    int seg_open;             /* the current segment has GOPs in the transform */
    uint32_t frames;          /* frames measured since the stream began */
    double sse;               /* their squared error, grid units */
#define ML_SYNTH_HISTORY 1024u
    double sse_after[ML_SYNTH_HISTORY]; /* sse once frame f was measured, at f % size */
} ml_error_synth;

/* The squared error of stream frames 0 .. f - 1 (f <= frames, and f within the last
 * ML_SYNTH_HISTORY frames measured), or -1 when it is no longer known. */
double ml_error_synth_sse_before(const ml_error_synth *s, uint32_t f);

int ml_error_synth_init(ml_error_synth *s, const ml_allocator *a, ml_filter filter, uint32_t levels,
                        uint32_t vertex_count);
void ml_error_synth_free(ml_error_synth *s);

/* Adds the GOP just coded: its header (steps and biases as coded) and layout, the
 * encoder's coefficients (orig; not modified) and the segment's length when this
 * GOP is its last (else 0). local_gop 0 starts a segment. The reconstruction is the
 * dequantized quantization of orig with the GOP coder's rounding (what the decoder
 * recovers from the chunk exactly; tests/test_allocation.c checks it against
 * ml_error_synth_gop_error below). Measures every frame that becomes computable. Returns ML_OK or
 * ML_ERR_OUT_OF_MEMORY. */
ml_status ml_error_synth_add(ml_error_synth *s, const ml_gop_header *h, const ml_gop_layout *lay,
                             const ml_gop_frames *orig, uint32_t vertex_count, uint32_t local_gop,
                             uint32_t seg_len);
/* The same with orig's quantized values already at hand (ml_gop_encode_keep). */
ml_status ml_error_synth_add_quantized(ml_error_synth *s, const ml_gop_header *h, const ml_gop_layout *lay,
                                       const ml_gop_frames *orig, const ml_gop_frames *quantized,
                                       uint32_t vertex_count, uint32_t local_gop, uint32_t seg_len);

/* The quantization error orig - reconstruction of every coefficient of a GOP coded
 * with h's steps and biases, into err (frames of 3V values): what ml_gop_decode
 * would reconstruct from the GOP's chunk, subtracted from orig. */
void ml_error_synth_gop_error(const ml_gop_header *h, const ml_gop_layout *lay, const ml_gop_frames *orig,
                              uint32_t vertex_count, const ml_gop_frames *err);
/* The same from orig's quantized values (ml_gop_encode_keep): the same errors. */
void ml_error_synth_gop_error_quantized(const ml_gop_header *h, const ml_gop_layout *lay, const ml_gop_frames *orig,
                                        const ml_gop_frames *quantized, uint32_t vertex_count,
                                        const ml_gop_frames *err);

#endif
