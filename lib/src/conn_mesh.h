/* Half-edge view of a triangle list for the valence coder (encoder side), and the
 * check of what that coder can take: an oriented 2-manifold, possibly with
 * boundaries, several components, handles and unused (isolated) vertices.
 *
 * Half-edge c (corner c of triangle c / 3) runs from vertex[c] to vertex[next(c)].
 * Every boundary loop is closed by a dummy vertex (index V + k) and a fan of dummy
 * triangles (index T + j), one per boundary edge, so the result is closed: every
 * half-edge has an opposite. Dummy triangle for the boundary half-edge a -> b is
 * (b, a, d), counter-clockwise like the real ones. */
#ifndef ML_CONN_MESH_H
#define ML_CONN_MESH_H

#include <stdint.h>
#include "meshlift.h"

#define ML_NONE 0xFFFFFFFFu

typedef struct ml_hmesh {
    uint32_t V, T;       /* real vertices and triangles */
    uint32_t Vc, Tc;     /* with the dummy vertices and triangles */
    uint32_t *vertex;    /* 3 * Tc: the vertex of each corner */
    uint32_t *opp;       /* 3 * Tc: the opposite half-edge */
} ml_hmesh;

static inline uint32_t ml_he_next(uint32_t c) { return c % 3 == 2 ? c - 2 : c + 1; }
static inline uint32_t ml_he_prev(uint32_t c) { return c % 3 == 0 ? c + 2 : c - 1; }

/* Why a triangle list is not for the valence coder (ML_HMESH_OK when it is). */
typedef enum ml_hmesh_verdict {
    ML_HMESH_OK = 0,
    ML_HMESH_DEGENERATE,     /* a triangle repeats a vertex */
    ML_HMESH_NONMANIFOLD_EDGE, /* an edge with more than two triangles */
    ML_HMESH_ORIENTATION,    /* two triangles run along an edge the same way (this
                              * includes a triangle listed twice) */
    ML_HMESH_DUPLICATE,      /* two triangles on the same three vertices */
    ML_HMESH_NONMANIFOLD_VERTEX /* the triangles around a vertex form several fans */
} ml_hmesh_verdict;

/* Builds the closed half-edge mesh. Returns ML_OK and *verdict ML_HMESH_OK (m is then
 * filled: free it with ml_hmesh_free), ML_OK with another verdict (m is empty), or
 * ML_ERR_OUT_OF_MEMORY. */
ml_status ml_hmesh_build(ml_hmesh *m, const uint32_t *tri, uint32_t T, uint32_t V,
                         ml_hmesh_verdict *verdict, const ml_allocator *a);
void ml_hmesh_free(ml_hmesh *m, const ml_allocator *a);

#endif
