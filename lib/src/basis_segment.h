/* The BSEG chunk of the basis mode (format version 3, spec/format.md section 14):
 * one segment of S frames as its mean trajectory, k basis vectors in fixed point and
 * each vertex's k coefficients, coded like subbands. The payload is
 *   u32 gop index | u32 first frame | u16 S | u16 k
 *   k x (u16 packed: b_j - 4 in bits 0..3, e_j in bits 4..8 | varint step_j | u8 bias_j)
 *   range-coded: mean (3 arrays of S temporal differences), basis (per vector one
 *   array of 3S temporal differences restarting at each axis block), coefficients
 *   (per vector one array of V spatial prediction residuals), a fresh model each.
 *
 * Encoder: ml_bseg_analyse (mean, covariance, eigenvectors, each vector's basis
 * costs), then ml_bseg_model / ml_bseg_encode at a Lagrange multiplier (the
 * vectors' open-loop coefficients and rate-distortion tables as they are needed). Decoder: ml_bseg_parse_fixed, then ml_bseg_decode. */
#ifndef ML_BASIS_SEGMENT_H
#define ML_BASIS_SEGMENT_H

#include <stdint.h>
#include "meshlift.h"
#include "basis_transform.h"
#include "buffer.h"
#include "mesh_adjacency.h"
#include "memory.h"

#define ML_BSEG_MAX_FRAMES 1024   /* S in a stream */
#define ML_BSEG_ENC_FRAMES ML_BASIS_SEGMENT_FRAMES    /* the encoder's longest segment */
#define ML_BSEG_FIXED 12          /* bytes before the vector table (versions 3 to 5) */
#define ML_BSEG_FIXED_V6 14       /* ... from version 6: + u8 form, u8 form_shifts */
#define ML_BSEG_ENTRY_MIN 4       /* smallest vector table entry */

/* ---- decoder ---- */

typedef struct ml_bseg_fixed {
    uint32_t gop_index, first_frame, frames, count;
    uint32_t fixed;      /* bytes before the vector table */
    uint32_t form, u, h; /* version 6: the reconstruction's form (0, or 1: 16-bit) and shifts */
} ml_bseg_fixed;

/* The fixed fields of a stream of format `version`, checked against their ranges
 * and the payload's size (k table entries must fit). Returns ML_OK or ML_ERR_CORRUPT. */
ml_status ml_bseg_parse_fixed(const uint8_t *p, uint32_t size, uint32_t version, ml_bseg_fixed *f);

/* Decodes the whole payload (parsed by ml_bseg_parse_fixed) for V vertices with
 * the spatial prediction over adj: *basis (ml_basis_init'ed, free with
 * ml_basis_free) and *coef (k x V dequantized coefficients, free with ml_free).
 * Nothing is returned on failure. Returns ML_OK, ML_ERR_CORRUPT, ML_ERR_OUT_OF_MEMORY. */
ml_status ml_bseg_decode(const ml_allocator *a, const uint8_t *p, uint32_t size, const ml_bseg_fixed *f,
                         uint32_t V, const ml_adjacency *adj, ml_basis *basis, int32_t **coef);

/* Where ml_bseg_decode_rows gives the coefficients instead of a k x V array: row j
 * (V dequantized values) once it is decoded and checked, j = 0 .. k-1 in order. A
 * put returning 0 (out of memory) ends the decode with ML_ERR_OUT_OF_MEMORY. The
 * segment may still fail after a put: the receiver keeps nothing until the decode
 * returns ML_OK. */
typedef struct ml_bseg_rows {
    int (*put)(void *user, uint32_t j, const int32_t *row);
    void *user;
} ml_bseg_rows;

ml_status ml_bseg_decode_rows(const ml_allocator *a, const uint8_t *p, uint32_t size, const ml_bseg_fixed *f,
                              uint32_t V, const ml_adjacency *adj, ml_basis *basis, const ml_bseg_rows *rows);

/* ---- encoder ---- */

typedef struct ml_bseg_enc ml_bseg_enc;

/* Analyses a segment: frames[(t * V + v) * 3 + a], S frames (1..ML_BSEG_MAX_FRAMES)
 * on the grid, vertices in coded order; adj for the rate of the coefficient arrays;
 * cost_table from ml_coef_cost_table_init. The frames are read again by
 * ml_bseg_encode and must stay. Returns ML_OK or ML_ERR_OUT_OF_MEMORY (*out NULL). */
ml_status ml_bseg_analyse(const ml_allocator *a, const int32_t *frames, uint32_t V, uint32_t S,
                          const ml_adjacency *adj, const float *cost_table, ml_bseg_enc **out);
void ml_bseg_enc_free(ml_bseg_enc *s);
/* Writes form 0 only (the exact reconstruction) from now on: for comparisons. */
void ml_bseg_enc_no_form16(ml_bseg_enc *s);
/* Writes the payload of versions 3 to 5 (no form fields, form 0). */
void ml_bseg_enc_v5(ml_bseg_enc *s);

/* The model at lambda: squared grid error of the segment (sum over every
 * coordinate of every frame) and bits of the chunk; *kept the vectors kept. The
 * tables of the vectors that may be kept at lambda are built on the first call
 * that needs them (the analysis builds none: at the slopes lossy targets ask for,
 * most vectors never are). Returns 0 if that ran out of memory (the model then
 * counts the unbuilt vectors as dropped, and ml_bseg_encode fails). */
int ml_bseg_model(ml_bseg_enc *s, double lambda, double *distortion, double *bits, uint32_t *kept);

/* Appends the BSEG payload coded at lambda. Returns ML_OK or ML_ERR_OUT_OF_MEMORY. */
ml_status ml_bseg_encode(ml_bseg_enc *s, double lambda, uint32_t gop_index, uint32_t first_frame, ml_buffer *out);

#endif
