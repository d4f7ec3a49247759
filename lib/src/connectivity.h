/* The CONN chunk (spec/format.md section 4).
 *
 * Method 0, triangle list: the 3T indices as zigzag LEB128 varints of the
 * difference to the previous index (the first to 0), deflated with zlib.
 * Method 1, valence coding (conn_valence.h): the connectivity in the coder's
 * traversal numbering, then (unless HEAD flag bit 0 says the vertices stay in
 * traversal order) the permutation back to the input order (conn_perm.h).
 * The encoder takes method 1 whenever the mesh is an oriented manifold with at least
 * one triangle, and falls back to method 0 otherwise. */
#ifndef ML_CONNECTIVITY_H
#define ML_CONNECTIVITY_H

#include <stdint.h>
#include "meshlift.h"
#include "buffer.h"
#include "conn_valence.h"
#include "mesh_adjacency.h"

#define ML_CONN_TRIANGLE_LIST 0
#define ML_CONN_VALENCE 1
#define ML_CONN_EXTERNAL 2   /* version 9: another stream's payload, named (mesh_share.h) */

/* HEAD flag bit 0: the vertices (and triangles) are in the coder's traversal
 * order; CONN method 1 then has no permutation part. */
#define ML_HEAD_FLAG_TRAVERSAL 1u
/* HEAD flag bit 1 (version 8): the vertices in the input order, the triangles in the
 * coded order (CONN method 1's permutation part has its vertex part only). */
#define ML_HEAD_FLAG_TRIANGLES_CODED 2u

/* What the encoder coded. */
typedef struct ml_conn_coded {
    uint32_t method;
    uint32_t head_flags;  /* ML_HEAD_FLAG_TRAVERSAL, ML_HEAD_FLAG_TRIANGLES_CODED or 0 */
    uint32_t *order;      /* V: input vertex -> coded index (method 1); NULL: identity */
    uint32_t *tri;        /* 3T: the triangles in coded numbering and order (what the
                           * decoder's geometry order sees); NULL: the input list */
    uint32_t perm_bytes;  /* bytes of the permutation part (method 1) */
    int verdict;          /* ml_hmesh_verdict: why method 1 was not taken */
    ml_valence_stats stats;
} ml_conn_coded;

/* Appends the CONN payload for triangles tri of a V-vertex mesh: method 1 when it
 * can (and force_list is 0), method 0 otherwise; reorder (ML_REORDER_*) drops the
 * permutation (ALL) or its triangle part (TRIANGLES: res->head_flags says which).
 * Fills *res (free with ml_conn_coded_free). Returns ML_OK or ML_ERR_OUT_OF_MEMORY. */
ml_status ml_conn_encode_mesh(const uint32_t *tri, uint32_t triangle_count, uint32_t vertex_count,
                              int force_list, int reorder, ml_buffer *out, ml_conn_coded *res,
                              const ml_allocator *a);
/* The same with the permutation part as format version `version` codes it (4 to
 * ML_FORMAT_VERSION; ml_conn_encode_mesh: the current version), its vertices with
 * model vertex_model (0 the walk, 1 the ranks, -1 whichever codes smaller: what
 * ml_conn_encode_mesh does). */
ml_status ml_conn_encode_mesh_version(const uint32_t *tri, uint32_t triangle_count, uint32_t vertex_count,
                                      int force_list, int reorder, uint32_t version, int vertex_model,
                                      ml_buffer *out, ml_conn_coded *res, const ml_allocator *a);
void ml_conn_coded_free(ml_conn_coded *res, const ml_allocator *a);

/* What the decoder read. */
typedef struct ml_conn_decoded {
    uint32_t method;
    uint32_t *perm;       /* V: coded index -> input index, when the permutation was
                           * coded; NULL otherwise */
    uint32_t *coded_tri;  /* 3T: the triangles in coded numbering (method 1 with a
                           * permutation); NULL: the same as tri */
    uint32_t perm_bytes;
    ml_adjacency earlier; /* the earlier-neighbour lists of coded_tri, when the
                           * permutation needed them (have_earlier): the geometry's
                           * prediction may take them over (and clear have_earlier) */
    int have_earlier;
} ml_conn_decoded;

/* Decodes a CONN payload: tri (3T entries, allocated by the caller) receives the
 * triangle list the user sees (the input order, or the traversal order when
 * head_flags has ML_HEAD_FLAG_TRAVERSAL, or the coded order in input numbering with
 * ML_HEAD_FLAG_TRIANGLES_CODED). Every index is checked against V and every
 * count against T. Fills *res (free with ml_conn_decoded_free). Returns ML_OK,
 * ML_ERR_UNSUPPORTED (unknown method), ML_ERR_CORRUPT or ML_ERR_OUT_OF_MEMORY. */
ml_status ml_conn_decode_full(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                              uint32_t triangle_count, uint32_t head_flags, uint32_t *tri,
                              ml_conn_decoded *res, const ml_allocator *a);
/* The same for a stream of format version `version` (the permutation part's
 * triangle model changed in version 4); ml_conn_decode_full is the current version. */
ml_status ml_conn_decode_version(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                                 uint32_t triangle_count, uint32_t head_flags, uint32_t version, uint32_t *tri,
                                 ml_conn_decoded *res, const ml_allocator *a);
void ml_conn_decoded_free(ml_conn_decoded *res, const ml_allocator *a);

/* What a CONN chunk of this method under these HEAD flags gives an application
 * (ml_conn_info), the same on the encoder's side and the decoder's. */
void ml_conn_describe(ml_conn_info *info, uint32_t method, uint32_t head_flags, uint32_t payload_bytes,
                      uint32_t permutation_bytes);

/* Method 0 alone: appends a triangle-list CONN payload. */
ml_status ml_conn_encode(const uint32_t *tri, uint32_t triangle_count, ml_buffer *out,
                         const ml_allocator *a);

/* Any method, as a stream without HEAD flags: tri gets the input-order list. */
ml_status ml_conn_decode(const uint8_t *payload, uint32_t size, uint32_t vertex_count,
                         uint32_t triangle_count, uint32_t *tri, const ml_allocator *a);

#endif
