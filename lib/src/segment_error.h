/* The mixed mode's measurement (spec/format.md section 14.7): the exact squared
 * error on the grid of a segment as a decoder reconstructs it from the chunks the
 * encoder wrote for it, against the encoder's input on the grid. Both functions
 * decode the bytes themselves (no model of the coders), so the choice between the
 * two ways of coding a segment compares what players will see. */
#ifndef ML_SEGMENT_ERROR_H
#define ML_SEGMENT_ERROR_H

#include <stddef.h>
#include <stdint.h>
#include "meshlift.h"
#include "mesh_adjacency.h"

/* A lifting segment: `chunks` holds its chunks as written (length, type, payload,
 * CRC each; `fill` chunks are skipped), mixed-mode GOPD layout. frames: the S input
 * frames (3V each, coded vertex order, frame-major). *sse: the sum of squared grid
 * differences. Returns ML_OK, ML_ERR_OUT_OF_MEMORY, or ML_ERR_CORRUPT when the
 * chunks do not decode to S frames (an encoder bug). */
ml_status ml_segment_error_lifting(const ml_allocator *a, const uint8_t *chunks, size_t size, ml_filter filter,
                                   uint32_t levels, uint32_t V, const ml_adjacency *adj,
                                   const int32_t *frames, uint32_t S, double *sse);

/* A basis segment: one BSEG payload of S frames. As above. */
ml_status ml_segment_error_basis(const ml_allocator *a, const uint8_t *payload, uint32_t size, uint32_t version, uint32_t V,
                                 const ml_adjacency *adj, const int32_t *frames, uint32_t S, double *sse);

#endif
