/* Fuzz target: the connectivity decoder alone (ml_conn_decode_full on a CONN
 * payload, either method). It must accept or reject without reading outside the
 * payload, leave every index below V when it accepts (and a permutation that is
 * one), free what it allocates, and re-encoding what it accepted (the encoder's
 * own choice of method, with the permutation) must decode to the same triangles.
 *
 * Input: bytes 0-1 = V - 1 (little-endian, mod FUZZ_MAX_VERTICES), bytes 2-3 = T
 * (mod 2048), byte 4 bits 0 and 1 = HEAD flag bits 0 (traversal order) and 1 (the
 * permutation's vertex part only), then the payload. */
#include "fuzz_common.h"
#include "buffer.h"
#include "connectivity.h"

FUZZ_ENTRY(conn)
{
    uint8_t *payload;
    uint32_t V, T, flags, *tri, i;
    fuzz_alloc counter;
    ml_allocator a;
    ml_conn_decoded res;
    ml_status s;
    size_t n;
    if (size < 5) return 0;
    V = 1 + ((uint32_t)data[0] | ((uint32_t)data[1] << 8)) % FUZZ_MAX_VERTICES;
    T = ((uint32_t)data[2] | ((uint32_t)data[3] << 8)) % 2048u;
    flags = data[4] & (ML_HEAD_FLAG_TRAVERSAL | ML_HEAD_FLAG_TRIANGLES_CODED);
    n = size - 5;
    payload = fuzz_copy(data + 5, n);
    memset(&counter, 0, sizeof(counter));
    a.alloc = fuzz_alloc_fn;
    a.free = fuzz_free_fn;
    a.user = &counter;
    tri = (uint32_t *)malloc(3 * (size_t)T * sizeof(uint32_t) + 4);
    FUZZ_CHECK(tri != NULL);
    memset(&res, 0, sizeof(res));
    s = ml_conn_decode_full(payload, (uint32_t)n, V, T, flags, tri, &res, &a);
    FUZZ_CHECK(s == ML_OK || s == ML_ERR_CORRUPT || s == ML_ERR_UNSUPPORTED || s == ML_ERR_LIMIT);
    if (s == ML_OK) {
        ml_buffer out;
        ml_conn_coded coded;
        ml_conn_decoded again_res;
        uint32_t *again;
        for (i = 0; i < 3 * T; i++) FUZZ_CHECK(tri[i] < V);
        if (res.coded_tri)
            for (i = 0; i < 3 * T; i++) FUZZ_CHECK(res.coded_tri[i] < V);
        if (res.perm) {
            uint8_t *seen = (uint8_t *)calloc(V, 1);
            FUZZ_CHECK(seen != NULL);
            for (i = 0; i < V; i++) { FUZZ_CHECK(res.perm[i] < V && !seen[res.perm[i]]); seen[res.perm[i]] = 1; }
            free(seen);
            /* the vertex part alone: the coded triangles, renumbered */
            if (flags & ML_HEAD_FLAG_TRIANGLES_CODED)
                for (i = 0; i < 3 * T; i++) FUZZ_CHECK(tri[i] == res.perm[res.coded_tri[i]]);
        }
        ml_conn_decoded_free(&res, &a);
        /* encode what was decoded (input order kept) and decode it again */
        ml_buffer_init(&out, &a);
        memset(&coded, 0, sizeof(coded));
        FUZZ_CHECK(ml_conn_encode_mesh(tri, T, V, 0, 0, &out, &coded, &a) == ML_OK);
        again = (uint32_t *)malloc(3 * (size_t)T * sizeof(uint32_t) + 4);
        FUZZ_CHECK(again != NULL);
        memset(&again_res, 0, sizeof(again_res));
        FUZZ_CHECK(ml_conn_decode_full(out.data, (uint32_t)out.size, V, T, coded.head_flags, again,
                                       &again_res, &a) == ML_OK);
        FUZZ_CHECK(memcmp(tri, again, 3 * (size_t)T * sizeof(uint32_t)) == 0);
        ml_conn_decoded_free(&again_res, &a);
        ml_conn_coded_free(&coded, &a);
        ml_buffer_free(&out);
        free(again);
    } else {
        ml_conn_decoded_free(&res, &a);
    }
    FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
    free(tri);
    free(payload);
    return 0;
}
