#include "mesh_adjacency.h"

#include <string.h>

const uint64_t ml_predict_masks[5][4] = {
    { 0, 0, 0, 0 },
    { ~(uint64_t)0, 0, 0, 0 },
    { ~(uint64_t)0, ~(uint64_t)0, 0, 0 },
    { ~(uint64_t)0, ~(uint64_t)0, ~(uint64_t)0, 0 },
    { ~(uint64_t)0, ~(uint64_t)0, ~(uint64_t)0, ~(uint64_t)0 },
};

const uint32_t ml_predict_reciprocal[ML_PREDICT_TABLE + 1] = {
    0, 65536, 32768, 21845, 16384, 13107, 10923, 9362, 8192, 7282, 6554, 5958, 5461, 5041, 4681,
    4369, 4096, 3855, 3641, 3449, 3277, 3121, 2979, 2849, 2731, 2621, 2521, 2427, 2341, 2260,
    2185, 2114, 2048
};

/* Heapsort: O(n log n) whatever the input, since a hostile stream may give one
 * vertex millions of neighbours. Short lists (the usual valence) by insertion. */
static void sift_down(uint32_t *a, uint32_t root, uint32_t n)
{
    for (;;) {
        uint32_t child = 2 * root + 1, t;
        if (child >= n) return;
        if (child + 1 < n && a[child + 1] > a[child]) child++;
        if (a[root] >= a[child]) return;
        t = a[root]; a[root] = a[child]; a[child] = t;
        root = child;
    }
}

static void sort_small(uint32_t *a, uint32_t n)
{
    uint32_t i, j;
    if (n > 16) {
        for (i = n / 2; i-- > 0;) sift_down(a, i, n);
        for (i = n - 1; i > 0; i--) {
            uint32_t t = a[0]; a[0] = a[i]; a[i] = t;
            sift_down(a, 0, i);
        }
        return;
    }
    for (i = 1; i < n; i++) {
        uint32_t x = a[i];
        for (j = i; j > 0 && a[j - 1] > x; j--) a[j] = a[j - 1];
        a[j] = x;
    }
}

int ml_adjacency_build(ml_adjacency *adj, const ml_allocator *a, uint32_t vertex_count,
                       const uint32_t *tri, uint32_t triangle_count)
{
    uint32_t *count, *fill, t, c, v, out, k;
    const uint64_t corners = 3 * (uint64_t)triangle_count;
    memset(adj, 0, sizeof(*adj));
    adj->vertex_count = vertex_count;
    adj->start = (uint32_t *)ml_alloc_zeroed(a, (size_t)vertex_count + 1, sizeof(uint32_t));
    adj->earlier = (uint32_t *)ml_alloc_array(a, (size_t)corners + ML_ADJ_PAD, sizeof(uint32_t));
    count = (uint32_t *)ml_alloc_zeroed(a, (size_t)vertex_count + 1, sizeof(uint32_t));
    if (!adj->start || !adj->earlier || !count) {
        ml_free(a, count);
        ml_adjacency_free(adj, a);
        return 0;
    }
    /* each triangle edge (p, q) gives the larger endpoint the smaller as a neighbour */
    for (t = 0; t < triangle_count; t++)
        for (c = 0; c < 3; c++) {
            uint32_t p = tri[3 * t + c], q = tri[3 * t + (c + 1) % 3];
            if (p != q) count[p > q ? p : q]++;
        }
    for (v = 0; v < vertex_count; v++) adj->start[v + 1] = adj->start[v] + count[v];
    fill = count;
    memset(fill, 0, ((size_t)vertex_count + 1) * sizeof(uint32_t));
    for (t = 0; t < triangle_count; t++)
        for (c = 0; c < 3; c++) {
            uint32_t p = tri[3 * t + c], q = tri[3 * t + (c + 1) % 3];
            uint32_t hi = p > q ? p : q, lo = p > q ? q : p;
            if (p != q) adj->earlier[adj->start[hi] + fill[hi]++] = lo;
        }
    /* sort each list and drop repeats (an interior edge appears in two triangles),
     * compacting in place */
    out = 0;
    for (v = 0; v < vertex_count; v++) {
        uint32_t s = adj->start[v], e = adj->start[v + 1], first = out;
        sort_small(adj->earlier + s, e - s);
        for (k = s; k < e; k++)
            if (k == s || adj->earlier[k] != adj->earlier[k - 1]) adj->earlier[out++] = adj->earlier[k];
        adj->start[v] = first;
    }
    adj->start[vertex_count] = out;
    ml_free(a, count);
    for (k = 0; k < ML_ADJ_PAD; k++) adj->earlier[out + k] = 0;
    return 1;
}

void ml_adjacency_free(ml_adjacency *adj, const ml_allocator *a)
{
    ml_free(a, adj->start);
    ml_free(a, adj->earlier);
    adj->start = adj->earlier = NULL;
}
