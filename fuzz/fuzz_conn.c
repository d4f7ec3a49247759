/* Fuzz target: the connectivity decoder alone (ml_conn_decode on a CONN payload).
 * It must accept or reject without reading outside the payload, leave every index
 * below V when it accepts, free what it allocates, and re-encoding what it accepted
 * must decode to the same triangles.
 *
 * Input: bytes 0-1 = V - 1 (little-endian, mod FUZZ_MAX_VERTICES), bytes 2-3 = T
 * (mod 2048), then the payload. */
#include "fuzz_common.h"
#include "buffer.h"
#include "connectivity.h"

FUZZ_ENTRY(conn)
{
    uint8_t *payload;
    uint32_t V, T, *tri, *again, i;
    fuzz_alloc counter;
    ml_allocator a;
    ml_status s;
    size_t n;
    if (size < 4) return 0;
    V = 1 + ((uint32_t)data[0] | ((uint32_t)data[1] << 8)) % FUZZ_MAX_VERTICES;
    T = ((uint32_t)data[2] | ((uint32_t)data[3] << 8)) % 2048u;
    n = size - 4;
    payload = fuzz_copy(data + 4, n);
    memset(&counter, 0, sizeof(counter));
    a.alloc = fuzz_alloc_fn;
    a.free = fuzz_free_fn;
    a.user = &counter;
    tri = (uint32_t *)malloc(3 * (size_t)T * sizeof(uint32_t) + 4);
    FUZZ_CHECK(tri != NULL);
    s = ml_conn_decode(payload, (uint32_t)n, V, T, tri, &a);
    FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
    FUZZ_CHECK(s == ML_OK || s == ML_ERR_CORRUPT || s == ML_ERR_UNSUPPORTED || s == ML_ERR_LIMIT);
    if (s == ML_OK) {
        ml_buffer out;
        for (i = 0; i < 3 * T; i++) FUZZ_CHECK(tri[i] < V);
        ml_buffer_init(&out, &a);
        FUZZ_CHECK(ml_conn_encode(tri, T, &out, &a) == ML_OK);
        again = (uint32_t *)malloc(3 * (size_t)T * sizeof(uint32_t) + 4);
        FUZZ_CHECK(again != NULL);
        FUZZ_CHECK(ml_conn_decode(out.data, (uint32_t)out.size, V, T, again, &a) == ML_OK);
        FUZZ_CHECK(memcmp(tri, again, 3 * (size_t)T * sizeof(uint32_t)) == 0);
        ml_buffer_free(&out);
        free(again);
        FUZZ_CHECK(counter.live == 0 && counter.blocks == 0);
    }
    free(tri);
    free(payload);
    return 0;
}
