/* Synthesis weights of the temporal subbands: w_b = ||phi_b||^2, the energy of the
 * signal one unit coefficient of band b (b = 0 the low band of level N, b = j the
 * high band of level j) synthesises. With quantization errors that are uncorrelated
 * across coefficients, the reconstruction's squared error is sum_b w_b * SSE_b,
 * which is what the bit allocation minimises (Payan & Antonini eq. 10; the weights
 * account for the non-orthogonality of the lifting filters). */
#ifndef ML_BAND_WEIGHTS_H
#define ML_BAND_WEIGHTS_H

#include <stdint.h>
#include "meshlift.h"

/* Fills w[0..levels] for the filter, from the impulse responses of the linear
 * (rounding-free) synthesis far from segment boundaries. Uses 96 KiB of scratch
 * from the allocator (not the stack: engines run encoders on small-stack threads).
 * Returns 0 when out of memory. */
int ml_band_weights(ml_filter filter, unsigned levels, double w[ML_MAX_LEVELS + 1],
                    const ml_allocator *a);

/* Weights of the coefficients of one GOP, averaged per band, taking the segment's
 * ends into account: near a segment boundary the symmetric extension changes the
 * energy a coefficient synthesises (by tens of percent at the ends), which interior
 * weights would not see. g is the GOP's index in its segment, seg_len the segment's
 * length, or 0 while unknown (then its end is taken as far away). GOPs more than
 * 8 GOPs from both ends get the interior weights `interior`. scratch holds
 * 3 * 17 * 2^levels doubles. */
void ml_band_weights_gop(ml_filter filter, unsigned levels, uint32_t g, uint32_t seg_len,
                         const double *interior, double w[ML_MAX_LEVELS + 1], double *scratch);
/* The same per coefficient frame: per_frame[b][k] for the k-th frame of band b in
 * the GOP (k = 0 only for the low band). Returns 0 when every frame gets the
 * interior weight (a GOP far from both ends), 1 otherwise. */
int ml_band_weights_gop_frames(ml_filter filter, unsigned levels, uint32_t g, uint32_t seg_len,
                               double per_frame[ML_MAX_LEVELS + 1][1u << (ML_MAX_LEVELS - 1)],
                               double *scratch);
#define ML_GOP_WEIGHT_SCRATCH(levels) (3u * 17u << (levels))

#endif
