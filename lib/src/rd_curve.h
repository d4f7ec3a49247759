/* Rate-distortion curve of one subband (one band, one axis, within one GOP) over a
 * ladder of candidate quantizer steps, for the bit allocation.
 *
 * Distortion is exact: the squared error in the coefficient domain of quantizing
 * every coefficient with the encoder's dead-zone quantizer and the decoder's
 * reconstruction, computed from the subband's sorted distinct magnitudes.
 * Rate is the coefficient coder's own cost: its adaptive models run over the
 * quantized arrays in coding order without producing output (ml_coef_cost), so
 * the allocation sees what coding will spend. bench/alloc_models measures it
 * against the real coder and against the paper's generalized Gaussian model; a
 * zero-order entropy was off by up to 3.5x at coarse steps, a static
 * context-conditional entropy by up to 1.75x (the adaptive coder follows local
 * statistics along the array). */
#ifndef ML_RD_CURVE_H
#define ML_RD_CURVE_H

#include <stddef.h>
#include <stdint.h>
#include "mesh_adjacency.h"

#define ML_RD_STEPS 80  /* step_k = round(2^(k/4)), distinct, k = 0.. up to 2^19 */

typedef struct ml_rd_curve {
    uint32_t count;
    uint32_t step[ML_RD_STEPS];
    double bits[ML_RD_STEPS];
    double sse[ML_RD_STEPS];
    uint8_t exact[ML_RD_STEPS];   /* bits[k] simulated (1) or interpolated (0) */
    uint32_t model_below;         /* bits[k] for k below it from the high-rate model
                                   * (0: none; see ml_rd_curve_build) */
    uint32_t spacing;             /* of the simulated candidates */
} ml_rd_curve;

/* A block-sampled rate simulation's layout, in compact indices (positions in the
 * list of needed vertices, ml_rd_sample_needed): the priced vertices (the sampled
 * blocks, increasing), each one's own position, its earlier neighbours' positions
 * (nb[start[p] .. start[p+1]), followed by ML_ADJ_PAD zeros) and that of v - 1 (the
 * low band's fallback; UINT32_MAX for vertex 0). */
typedef struct ml_rd_sample {
    uint32_t n_needed, n_priced;
    uint32_t *needed;
    uint32_t *self, *start, *nb, *chain;
} ml_rd_sample;

/* Builds the layout for arrays of `len` values; returns 0 when they are not sampled
 * or out of memory (*oom set). Free with ml_rd_sample_free. */
int ml_rd_sample_build(ml_rd_sample *s, const ml_adjacency *adj, uint32_t len, const ml_allocator *a, int *oom);
void ml_rd_sample_free(ml_rd_sample *s, const ml_allocator *a);

/* The subband a curve describes, kept so rates can be simulated later on demand. */
typedef struct ml_rd_source {
    const int32_t *const *arrays; /* coding order: n_arrays arrays of len values each, */
    size_t stride;                /* consecutive values stride apart */
    uint32_t n_arrays, len;
    int low_band;
    int32_t *scratch;       /* len values */
    int32_t *scratch2;      /* len values */
    const ml_adjacency *adj; /* the spatial prediction the coder applies */
    uint32_t top;           /* largest magnitude */
    const struct ml_magnitudes *sorted; /* the magnitudes as multisets (for distortion): */
    uint32_t n_sorted;                  /* one for the subband, or one per array, */
    const double *sorted_scale;         /* each scaled (NULL: all 1) */
    const float *cost_table;
    int exact;                    /* price every vertex (no block sampling) */
    const uint32_t *needed;       /* with block sampling, the vertices whose values the
                                   * sampled predictions read (ml_rd_sample_needed), in
                                   * increasing order; NULL: quantize every vertex */
    uint32_t n_needed;
    int model_fine;               /* high band: the finest candidates' rates may come
                                   * from the high-rate model (ml_rd_curve_build) */
    const ml_rd_sample *sample;   /* with block sampling: the layout, and each array's */
    const int32_t *const *compact; /* values at the needed vertices, contiguous (and
                                   * compact_prev: temporal_prev's); NULL: gathered
                                   * through `needed` each time */
    const int32_t *compact_prev;
    const int32_t *temporal_prev; /* low band: the previous GOP's dequantized values
                                   * (stride apart), or NULL; the rate is then the
                                   * cheaper of the spatial and the temporal
                                   * prediction (format version 3, chosen per axis) */
} ml_rd_source;

/* The vertices a block-sampled rate simulation of arrays of `len` values reads: the
 * sampled vertices and their earlier neighbours (and v - 1, the low band's fallback),
 * increasing. Returns NULL when arrays of this length are not sampled (*count 0) or
 * out of memory (*count 1). Free with ml_free. */
uint32_t *ml_rd_sample_needed(const ml_adjacency *adj, uint32_t len, const ml_allocator *a, uint32_t *count);

/* Simulates the rate of candidate k exactly (if not done yet). */
void ml_rd_curve_make_exact(ml_rd_curve *c, const ml_rd_source *src, uint32_t k);

/* The candidate ladder (the same for every subband). Returns its length. */
uint32_t ml_rd_ladder(uint32_t step[ML_RD_STEPS]);

/* A multiset of magnitudes, sorted and run-length compressed: the working form. */
typedef struct ml_magnitudes {
    uint32_t *value;
    uint32_t *count;
    uint32_t unique;
    uint64_t total;
    double sum_sq;      /* sum of squared magnitudes (the distortion at q = 0) */
} ml_magnitudes;

/* Builds the multiset from n magnitudes in mag[] (which it may reorder). value/count
 * must hold n entries each. */
void ml_magnitudes_build(ml_magnitudes *m, uint32_t *mag, size_t n, uint32_t *value, uint32_t *count);

/* Builds the curve of a subband: distortion exactly at every candidate from the
 * magnitudes multiset `sorted`; rate simulated at every `spacing`-th candidate
 * (1 = all) and interpolated (log-linear) in between — call ml_rd_curve_make_exact
 * around the candidates an allocation picks. High bands use the dead-zone quantizer
 * (rounding 6/16, bias 2/16); the low band rounds to nearest and codes differences
 * of the quantized values along the vertex index. */
void ml_rd_curve_build(ml_rd_curve *c, const ml_rd_source *src, const ml_magnitudes *sorted,
                       uint32_t spacing);

/* With src->model_fine (a high band, spacing > 1), the rates of the candidates
 * below ML_RD_MODEL_BELOW are not simulated but follow the high-rate model (each
 * coefficient nonzero at step k costs log2(step[k+1] / step[k]) bits more than at
 * step k + 1), scaled to the simulation over the first simulated interval: the
 * finest steps cost the most to simulate (long codes on every value) and lie far
 * below where lossy targets choose. Where a choice may come near them, the caller
 * restores the simulation: */
#define ML_RD_MODEL_BELOW 16u   /* candidate index (step 16) */
/* Simulates the modelled candidates as ml_rd_curve_build does without the model
 * (every `spacing`-th, log-linear in between); nothing if none are modelled. */
void ml_rd_curve_unmodel(ml_rd_curve *c, const ml_rd_source *src);
/* A choice below this has modelled rates next to it (0 if none are modelled; the
 * candidates from model_below up are simulated or interpolated between simulated
 * ones as without the model). */
static inline uint32_t ml_rd_curve_model_guard(const ml_rd_curve *c)
{
    return c->model_below ? c->model_below + 1 : 0;
}

/* The reconstruction bias (0..15, in 1/16 of the step) that minimises the squared
 * error of a high band quantized with `step`: the mean position of its values
 * inside their non-zero bins. */
uint32_t ml_rd_best_bias(const ml_magnitudes *m, uint32_t step);
/* The same over the union of `count` multisets (the same result as over one multiset
 * of all their values). */
uint32_t ml_rd_best_bias_of(const ml_magnitudes *set, uint32_t count, uint32_t step);

/* Encoder quantizer settings the curves assume (shared with the GOP coder). */
#define ML_HIGH_ROUNDING_16 6
#define ML_HIGH_BIAS_16 2

#endif
