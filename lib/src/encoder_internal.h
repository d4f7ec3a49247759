/* Not part of the public API: switches for the benchmarks that measure a coding
 * tool by taking it out with the allocation re-run (bench/tool_gains.c). They act
 * on one encoder (the library has no global state) and must be set after
 * ml_encoder_create, before the first frame. None is set by default, and then
 * every stream is the one the public API writes. */
#ifndef ML_ENCODER_INTERNAL_H
#define ML_ENCODER_INTERNAL_H

#include "meshlift.h"

/* Empties the earlier-neighbour lists, so the rate model and the coder predict the
 * low band from the previous vertex and the high bands by 0 (version 1's coding):
 * such a stream does not decode as version 3; the bench transcodes it. */
#define ML_ENCODER_NO_SPATIAL_PREDICTION 1u
/* Prices and codes every low band spatially only, as format version 2 did (no
 * ML_GOP_LF_TEMPORAL flag; still a valid version 3 stream). */
#define ML_ENCODER_NO_LF_TEMPORAL 2u
/* ML_MODE_MIXED: segments alternate lifting, basis, lifting, ... whatever their
 * costs (for conformance vectors and tests that need both kinds in one stream). */
#define ML_ENCODER_MIXED_ALTERNATE 4u
/* Writes BSEG chunks as format versions 3 to 5 did (no form fields: the exact
 * reconstruction), in a stream of version 4 (basis mode) or 5 (mixed mode): for
 * the tools that make test streams of those versions (tools/mkinvalid). */
#define ML_ENCODER_BSEG_V5 8u
/* Codes the permutation part's vertices with the rank model whatever the walk
 * would cost (spec 4.4; for the conformance vectors of that model). */
#define ML_ENCODER_PERM_RANKS 16u

/* Returns ML_ERR_STATE once a frame was pushed, ML_ERR_INVALID_ARGUMENT for
 * unknown bits. */
ml_status ml_encoder_internal_disable(ml_encoder *encoder, unsigned tools);

#endif
