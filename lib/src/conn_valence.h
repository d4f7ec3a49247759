/* Valence-driven connectivity coding after Touma & Gotsman (1998): CONN method 1.
 *
 * The coder conquers the mesh (closed by one dummy vertex per boundary loop) one
 * triangle at a time from a start triangle per connected component. The border of
 * the conquered region is a set of cyclic active lists of vertex occurrences, each
 * with a count of free (unconquered) edges; the current list's focus vertex
 * conquers the triangle on its outgoing gate edge, whose third vertex is new (ADD,
 * with its valence), on the current list (SPLIT, with an offset: the list splits in
 * two and one waits on a stack) or on a list on the stack (MERGE: the two lists
 * join; one per handle). An occurrence whose free count reaches zero closes the
 * triangle with its two neighbours and leaves the list. Decoding replays the same
 * process from the symbols alone. spec/format.md, section 4, is the normative text.
 *
 * Vertices are numbered in the order the coder first meets them (the traversal
 * order); vertices no triangle uses come last, in their original order. */
#ifndef ML_CONN_VALENCE_H
#define ML_CONN_VALENCE_H

#include <stdint.h>
#include "meshlift.h"
#include "conn_mesh.h"
#include "range_coder.h"

/* Counts of the coder's operations, for measurements. */
typedef struct ml_valence_stats {
    uint32_t components, adds, dummies, splits, merges;
} ml_valence_stats;

/* Encodes the closed mesh m. stats may be NULL. Fills order[v] (v < m->V: traversal index of original
 * vertex v) and tri_he[k] (k < m->T: the k-th triangle in coding order is original
 * triangle tri_he[k] / 3 started at its corner tri_he[k] % 3). Returns ML_OK or
 * ML_ERR_OUT_OF_MEMORY. */
ml_status ml_valence_encode(const ml_hmesh *m, ml_range_encoder *e, uint32_t *order, uint32_t *tri_he,
                            ml_valence_stats *stats, const ml_allocator *a);

/* Decodes a mesh of V vertices and T triangles into tri (3 * T, traversal
 * numbering, coding order). *used receives the number of vertices the triangles
 * use (the rest, up to V, are isolated). Returns ML_OK, ML_ERR_CORRUPT (the stream
 * breaks a rule of the format) or ML_ERR_OUT_OF_MEMORY. The work is bounded by the
 * input size: every decision consumes range-coder state, and reading past the end
 * of the data is an error at once. */
ml_status ml_valence_decode(ml_range_decoder *d, uint32_t V, uint32_t T, uint32_t *tri, uint32_t *used,
                            const ml_allocator *a);

#endif
