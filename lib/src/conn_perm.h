/* The permutation part of CONN method 1: what restores the encoder's input order
 * from the valence coder's output (spec/format.md 4.4).
 *
 * Input to both directions: the decoded triangles D (3T vertex indices in
 * traversal numbering, in coding order). Coded:
 *   1. the vertex permutation P (traversal index -> original index), with one of
 *      two models the encoder picks: a walk along the original order whose steps
 *      are mostly to a mesh neighbour, or rank differences in traversal order;
 *   2. the original triangle list: each triangle as the neighbour of the previous
 *      one across one of its edges (with its rotation), or by its first corner and
 *      its rank among that vertex's unused triangles.
 * Every decoding step costs O(log T) or (the walk) O(valence) once per vertex. */
#ifndef ML_CONN_PERM_H
#define ML_CONN_PERM_H

#include <stdint.h>
#include "meshlift.h"
#include "range_coder.h"
#include "mesh_adjacency.h"

/* The part as format version `version` codes it (4 to ML_FORMAT_VERSION: version 7
 * added the vertex lists, next_new's successor and the rotation's rank context),
 * the vertices with model vertex_model (0 the walk, 1 the ranks, -1 the smaller).
 * perm[t]: original index of traversal vertex t; tri: the original triangle list;
 * tri_he[k]: decoded triangle k is original triangle tri_he[k] / 3 (from its corner
 * tri_he[k] % 3). triangles 0 (version 8, HEAD flag bit 1) codes the vertex part
 * only (tri and tri_he are not read). Returns ML_OK, ML_ERR_OUT_OF_MEMORY, or
 * ML_ERR_UNSUPPORTED when the inputs disagree (a bug: the caller falls back). */
ml_status ml_perm_encode(ml_range_encoder *e, uint32_t V, uint32_t T, const uint32_t *dtri,
                         const uint32_t *perm, const uint32_t *tri, const uint32_t *tri_he,
                         uint32_t version, int vertex_model, int triangles, const ml_allocator *a);

/* For tools/mkinvalid: the same, but the first version 4 candidate-list
 * (ML_PERM_BREAK_CANDIDATE) or near-list (ML_PERM_BREAK_NEAR) position that can be,
 * or the first version 7 position in the walk's recent list (ML_PERM_BREAK_WALK,
 * the walk taken) or in the ranks' near list (ML_PERM_BREAK_RANKS, the ranks
 * taken), is coded one past the list's end, and the part ends there (the caller
 * flushes). ML_ERR_UNSUPPORTED when no such position came. */
#define ML_PERM_BREAK_CANDIDATE 1
#define ML_PERM_BREAK_NEAR 2
#define ML_PERM_BREAK_WALK 3
#define ML_PERM_BREAK_RANKS 4
ml_status ml_perm_encode_broken(ml_range_encoder *e, uint32_t V, uint32_t T, const uint32_t *dtri,
                                const uint32_t *perm, const uint32_t *tri, const uint32_t *tri_he, int what,
                                const ml_allocator *a);

/* Fills perm (V) and tri (3T, the original list) from a part of format version
 * `version` (versions 1 to 3 lack the recent-vertex cache); a part without its
 * triangles (triangles 0: HEAD flag bit 1) gives tri as dtri in output numbering.
 * When the part's vertex model needed the earlier-neighbour lists of dtri (version
 * 7's ranks), they are handed to *earlier and *have_earlier set (the caller frees
 * them), if earlier is not NULL; the same lists the geometry's prediction builds
 * (mesh_adjacency.h).
 * Returns ML_OK, ML_ERR_CORRUPT or ML_ERR_OUT_OF_MEMORY. */
ml_status ml_perm_decode(ml_range_decoder *d, uint32_t V, uint32_t T, const uint32_t *dtri,
                         uint32_t *perm, uint32_t *tri, uint32_t version, int triangles, ml_adjacency *earlier,
                         int *have_earlier, const ml_allocator *a);

#endif
