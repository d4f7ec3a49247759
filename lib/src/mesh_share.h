/* ml_mesh: a stream's connectivity as a decoder derives it from HEAD and CONN,
 * kept for decoders of other streams with the same HEAD fields and CONN payload.
 * CONN decodes from nothing else (spec/format.md section 4: its payload, the
 * vertex and triangle counts, the HEAD flags and the rules of the format version),
 * so such a stream's connectivity is this one, to the bit. Read only once made. */
#ifndef ML_MESH_SHARE_H
#define ML_MESH_SHARE_H

#include <stdint.h>
#include "meshlift.h"
#include "mem_meter.h"
#include "mesh_adjacency.h"
#include "predict_plan.h"

struct ml_mesh {
    ml_allocator base;          /* the caller's (resolved): the mesh and conn */
    ml_mem_meter meter;         /* on base: the blocks below, which the decoder that
                                 * made the mesh allocated through its own meter */
    uint32_t conn_rules;        /* ml_conn_rules of its stream */
    uint32_t vertex_count, triangle_count, head_flags;
    uint8_t *conn;              /* the CONN payload it was decoded from */
    uint32_t conn_size;
    uint64_t conn_hash;         /* ml_conn_hash of it: what a method 2 CONN names */
    uint32_t *triangles;        /* as ml_decoder_get_triangles gives them */
    uint32_t *from_coded;       /* input vertex -> coded vertex, or NULL */
    ml_adjacency adj;           /* the prediction's lists (plan NULL) */
    int have_adj;
    ml_predict_plan layout;     /* the undo's layout, without a scratch */
    ml_conn_info conn_info;
};

/* The format versions whose rules decode a CONN payload alike share a number:
 * only the permutation part's rules changed after version 2 (in versions 4, 7 and
 * 8: spec section 4's table and section 15); the triangle list (method 0) and the
 * valence coding's connectivity part never did; version 1 has no prediction. */
uint32_t ml_conn_rules(uint32_t format_version, uint32_t head_flags, const uint8_t *conn, uint32_t conn_size);

/* CONN method 2 (format version 9): the payload names another stream's CONN
 * payload by its size and hash (spec/format.md section 4.5). */
#define ML_CONN_EXTERNAL_SIZE 13

/* FNV-1a, 64 bits, of a CONN payload: the hash a method 2 payload gives. */
uint64_t ml_conn_hash(const uint8_t *p, size_t n);

/* The method 2 payload naming `conn` (ML_CONN_EXTERNAL_SIZE bytes into out). */
void ml_conn_external_payload(const uint8_t *conn, uint32_t conn_size, uint8_t out[ML_CONN_EXTERNAL_SIZE]);

/* The name a method 2 payload (ML_CONN_EXTERNAL_SIZE bytes) carries. */
ml_conn_name ml_conn_external_name(const uint8_t *external);

/* Does a stream with this HEAD and method 2 payload's name name the mesh's
 * connectivity? */
int ml_mesh_matches_external(const ml_mesh *m, const ml_stream_info *info, uint32_t head_flags,
                             const ml_conn_name *named);

/* Does a stream with this HEAD and CONN payload have the mesh's connectivity? */
int ml_mesh_matches(const ml_mesh *m, const ml_stream_info *info, uint32_t head_flags,
                    const uint8_t *conn, uint32_t conn_size);

/* decoder.c: moves the connectivity of a decoder that has read CONN (and nothing
 * after it) into m (its HEAD fields, blocks, layout, description and the payload's
 * hash; m->conn and m->conn_size, which the rules read, set before),
 * the blocks counted by m->meter. The decoder keeps none of it. Returns ML_OK,
 * ML_ERR_STATE (no CONN yet, or frames already decoded), ML_ERR_OUT_OF_MEMORY. */
ml_status ml_decoder_give_mesh(ml_decoder *d, ml_mesh *m);

#endif
