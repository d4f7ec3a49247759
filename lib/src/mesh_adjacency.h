/* For every vertex, its mesh neighbours with a smaller index (each listed once):
 * the values a decoder already has when it reaches the vertex in index order, which
 * the spatial prediction of format version 2 averages. Compressed sparse rows. */
#ifndef ML_MESH_ADJACENCY_H
#define ML_MESH_ADJACENCY_H

#include <stdint.h>
#include "memory.h"

typedef struct ml_adjacency {
    uint32_t vertex_count;
    uint32_t *start;      /* vertex_count + 1 offsets into earlier */
    uint32_t *earlier;    /* neighbours u < v of vertex v: earlier[start[v] .. start[v+1]),
                           * each list sorted; followed by ML_ADJ_PAD zeros, so up to
                           * ML_ADJ_PAD entries from any list's start can be read */
    struct ml_predict_plan *plan;  /* the decoder's faster undo of the prediction
                                    * (predict_plan.h), owned by the decoder; NULL
                                    * after ml_adjacency_build */
} ml_adjacency;

#define ML_ADJ_PAD 4

/* Builds the lists from triangle_count triangles (indices < vertex_count, checked by
 * the caller). Returns 0 when out of memory. */
int ml_adjacency_build(ml_adjacency *adj, const ml_allocator *a, uint32_t vertex_count,
                       const uint32_t *triangles, uint32_t triangle_count);
void ml_adjacency_free(ml_adjacency *adj, const ml_allocator *a);

/* 2^16 / n rounded to nearest, for n = 1..ML_PREDICT_TABLE; larger n use 2^16 / n
 * computed the same way (spec/format.md section 9). */
#define ML_PREDICT_TABLE 32
extern const uint32_t ml_predict_reciprocal[ML_PREDICT_TABLE + 1];

static inline uint32_t ml_reciprocal16(uint32_t n)
{
    return n <= ML_PREDICT_TABLE ? ml_predict_reciprocal[n] : (uint32_t)((65536u + n / 2) / n);
}

/* floor(t / 2^16) for |t| < 2^62, without >> on a negative value or a branch. |t|
 * stays below 2^47 + n 2^29 in the prediction (values below 2^30 in magnitude). */
static inline int64_t ml_floor16(int64_t t)
{
    return (int64_t)(((uint64_t)t + ((uint64_t)1 << 62)) >> 16) - ((int64_t)1 << 46);
}

/* Spatial prediction of value v of an array x (x[u * stride]) from its earlier
 * neighbours: their mean as floor((S * R(n) + 2^15) / 2^16) with R(n) = round(2^16 / n),
 * which needs no division; with no earlier neighbour, x[(v-1) * stride] for the low
 * band (`chain` nonzero) or 0. */
static inline int32_t ml_predict(const ml_adjacency *adj, const int32_t *x, size_t stride, uint32_t v, int chain)
{
    const uint32_t s = adj->start[v], e = adj->start[v + 1];
    int64_t sum = 0;
    uint32_t k;
    if (s == e) return (chain && v > 0) ? x[(size_t)(v - 1) * stride] : 0;
    for (k = s; k < e; k++) sum += x[(size_t)adj->earlier[k] * stride];
    return (int32_t)ml_floor16(sum * (int64_t)ml_reciprocal16(e - s) + 32768);
}

/* Row n: the first n of four list entries used (ml_predict4). */
extern const uint64_t ml_predict_masks[5][4];

/* ml_predict(adj, x, stride, v, chain) for a vertex with n = 1..4 earlier neighbours
 * listed at l, without a loop or a branch on n: four entries are read from the
 * list's start (the lists are padded, so this stays in the array; entries past the
 * list name other vertices, whose values are masked off) and the sum is taken
 * modulo 2^64 (unsigned, so masking is defined). The true sum of at most four int32
 * values times R(n) <= 2^16 lies far inside (-2^62, 2^62), so the shift below equals
 * ml_floor16 of it and the result is ml_predict's. */
static inline int32_t ml_predict4(const uint32_t *l, uint32_t n, const int32_t *x, size_t stride)
{
    const uint64_t *mk = ml_predict_masks[n];
    const uint64_t sum = ((uint64_t)(int64_t)x[l[0] * stride] & mk[0]) + ((uint64_t)(int64_t)x[l[1] * stride] & mk[1]) +
                         ((uint64_t)(int64_t)x[l[2] * stride] & mk[2]) + ((uint64_t)(int64_t)x[l[3] * stride] & mk[3]);
    return (int32_t)((int64_t)((sum * ml_predict_reciprocal[n] + (32768u + ((uint64_t)1 << 62))) >> 16) -
                     ((int64_t)1 << 46));
}

#endif
