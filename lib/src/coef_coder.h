/* Entropy coding of one array of quantized integers (one axis of one subband frame)
 * with the adaptive binary range coder. Binarisation of each value v:
 *   zero flag (v != 0)            context: class of |v[i-1]| + |v[i-2]|
 *   sign                          context: sign of v[i-1]
 *   |v| > 1 flag                  context: class
 *   |v| - 2 as Exp-Golomb order 0: prefix bits adaptive (by position, class group),
 *                                 suffix bits bypass
 * preceded by one adaptive "whole array is zero" flag. The normative definition is
 * spec/format.md, "Coefficient arrays". */
#ifndef ML_COEF_CODER_H
#define ML_COEF_CODER_H

#include <stddef.h>
#include <stdint.h>
#include "range_coder.h"

#define ML_COEF_CLASSES 6
#define ML_COEF_GROUPS 3
#define ML_COEF_PREFIX 32
/* Largest magnitude a decoder accepts for a quantized value. */
#define ML_COEF_MAX (1 << 30)

typedef struct ml_coef_model {
    ml_prob all_zero;
    ml_prob zero[ML_COEF_CLASSES];
    ml_prob sign[3];
    ml_prob gt1[ML_COEF_CLASSES];
    ml_prob prefix[ML_COEF_GROUPS][ML_COEF_PREFIX];
} ml_coef_model;

void ml_coef_model_init(ml_coef_model *m);

/* Codes v[0], v[stride], ... v[(n-1)*stride]. Every |v| must be < ML_COEF_MAX. */
void ml_coef_encode(ml_range_encoder *e, ml_coef_model *m, const int32_t *v, size_t stride, uint32_t n);

/* Decodes n values into v[i*stride]. Returns 0 if a value exceeds ML_COEF_MAX
 * (a corrupt stream), else 2 when the array was coded as all zero (its first
 * decision), 1 otherwise. */
int ml_coef_decode(ml_range_decoder *d, ml_coef_model *m, int32_t *v, size_t stride, uint32_t n);

/* Rate estimation for the bit allocation: the bits ml_coef_encode would spend on an
 * array v[0], v[stride], ... (n values) after dead-zone quantization q = sign(v) * ((|v| + rounding) / step),
 * from the same adaptive models and updates (m is updated as the coder would), each
 * decision priced at -log2 of its probability. No output is produced; the result is
 * exact up to the range coder's own rounding. */
/* As ml_coef_cost for already-quantized values (step 1), with the context of value
 * i given as a magnitude ctx[i] (classed like |v[i-1]| + |v[i-2]|) instead of the
 * previous values: for measuring other context models (bench/spatial_probe). */
double ml_coef_cost_with_context(ml_coef_model *m, const float *table, const int32_t *v, uint32_t n,
                                 const uint32_t *ctx);

#define ML_COST_TABLE_SIZE 1024
/* Fills the table of decision costs ml_coef_cost reads (once per encoder). */
void ml_coef_cost_table_init(float table[ML_COST_TABLE_SIZE]);
double ml_coef_cost(ml_coef_model *m, const float *table, const int32_t *v, size_t stride,
                    uint32_t n, uint32_t step, uint32_t rounding);

#endif
