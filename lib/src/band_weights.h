/* Synthesis weights of the temporal subbands: w_b = ||phi_b||^2, the energy of the
 * signal one unit coefficient of band b (b = 0 the low band of level N, b = j the
 * high band of level j) synthesises. With quantization errors that are uncorrelated
 * across coefficients, the reconstruction's squared error is sum_b w_b * SSE_b,
 * which is what the bit allocation minimises (Payan & Antonini eq. 10; the weights
 * account for the non-orthogonality of the lifting filters). */
#ifndef ML_BAND_WEIGHTS_H
#define ML_BAND_WEIGHTS_H

#include "meshlift.h"

/* Fills w[0..levels] for the filter, from the impulse responses of the linear
 * (rounding-free) synthesis far from segment boundaries. Uses 96 KiB of scratch
 * from the allocator (not the stack: engines run encoders on small-stack threads).
 * Returns 0 when out of memory. */
int ml_band_weights(ml_filter filter, unsigned levels, double w[ML_MAX_LEVELS + 1],
                    const ml_allocator *a);

#endif
