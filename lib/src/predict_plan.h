/* The decoder's undo of the spatial prediction of a coefficient frame (spec section
 * 9: q_v = e_v + pred(v) in increasing v, the three axes of a vertex together),
 * laid out for speed once per stream: per vertex, the kind of its prediction (how
 * many earlier neighbours, whether v - 1 is one) and the offsets of the others,
 * so the loop reads one plan entry instead of walking the adjacency lists, and
 * (with SSE2) takes a vertex's three axes as one vector. The results are those of
 * ml_predict, exactly (tests/test_predict_plan compares them); frames whose limits
 * could let a sum of five values leave 32 bits take the caller's general path. */
#ifndef ML_PREDICT_PLAN_H
#define ML_PREDICT_PLAN_H

#include <stdint.h>
#include "mesh_adjacency.h"
#include "memory.h"

typedef struct ml_predict_plan {
    uint32_t vertex_count;
    uint32_t *slot;       /* 4 per vertex: the earlier neighbours u other than v - 1,
                           * then 0 (vertex 0, compensated) */
    uint8_t *kind;        /* per vertex: 2n + (v - 1 is a neighbour), or
                           * ML_PLAN_GENERAL (more than 5 earlier neighbours, or
                           * 5 without v - 1) */
    int32_t *y;           /* scratch: 4 per vertex, 16-byte aligned (the values
                           * as they are rebuilt, one vector per vertex) */
    void *y_block;        /* y's allocation */
} ml_predict_plan;

#define ML_PLAN_GENERAL 0xFF
/* Every limit below this: sums of five values stay in 32-bit lanes. */
#define ML_PLAN_LIMIT ((uint32_t)1 << 28)

/* adj's plan when one was made for these V vertices (the decoder makes it at the
 * first segment chunk, the encoder at its creation), else NULL: the callers then
 * take the adjacency lists themselves. */
static inline const ml_predict_plan *ml_predict_plan_of(const ml_adjacency *adj, uint32_t V)
{
    return adj->plan && adj->plan->vertex_count == V ? adj->plan : NULL;
}

/* Builds the plan of adj (vertex_count vertices). Returns 0 when out of memory. */
int ml_predict_plan_build(ml_predict_plan *p, const ml_adjacency *adj, const ml_allocator *a);
void ml_predict_plan_free(ml_predict_plan *p, const ml_allocator *a);

/* A plan on the layout (slot, kind) of another, with a scratch of its own: decoders
 * sharing one connectivity (ml_mesh) undo frames at the same time. The layout must
 * outlive p; free p with ml_predict_plan_free_scratch. Returns 0 when out of memory. */
int ml_predict_plan_share(ml_predict_plan *p, const ml_predict_plan *layout, const ml_allocator *a);
/* Frees p's scratch alone (a shared plan's, or a layout's that keeps no scratch). */
void ml_predict_plan_free_scratch(ml_predict_plan *p, const ml_allocator *a);

/* Whether ml_predict_plan_undo3 takes frames with these limits. */
int ml_predict_plan_applies(const uint32_t lim[3]);

/* Turns the residuals x (xyz interleaved, each |e| < 2^30) into quantized values in
 * place, the previous-vertex fallback for vertices without an earlier neighbour
 * when chain is set; returns 0 when a value's magnitude passes its axis' limit
 * (x is then unspecified), else 1. The limits must satisfy
 * ml_predict_plan_applies. Uses p->y: one frame at a time per plan. */
int ml_predict_plan_undo3(const ml_predict_plan *p, const ml_adjacency *adj, int32_t *x, int chain,
                          const uint32_t lim[3]);

/* The encoder's side: the residuals e_v = q_v - pred(v) of a frame of quantized
 * values q (xyz interleaved, every |q| < 2^30), the previous-vertex fallback when
 * chain is set, into p->y (4 per vertex, lane 3 unused). Returns 1. */
int ml_predict_plan_residuals3(const ml_predict_plan *p, const ml_adjacency *adj, const int32_t *q, int chain);

/* The same for one array of V values (stride 1: a basis segment's coefficients of
 * one vector), any limit up to 2^30; x is rebuilt in place (p->y is not used). */
int ml_predict_plan_undo1(const ml_predict_plan *p, const ml_adjacency *adj, int32_t *x, int chain, uint32_t lim);

/* The encoder's side of one array: res[v] = q[v] - pred(v) for the V values q
 * (stride 1, any int32), the previous-vertex fallback when chain is set: the values
 * of ml_predict, without its loop over each list (p->y is not used). */
void ml_predict_plan_residuals1(const ml_predict_plan *p, const ml_adjacency *adj, const int32_t *q, int chain,
                                int32_t *res);

#endif
