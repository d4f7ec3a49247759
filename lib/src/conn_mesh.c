#include "conn_mesh.h"

#include <stdlib.h>
#include <string.h>
#include "memory.h"

typedef struct he_key { uint32_t other, he; } he_key;

static int cmp_key(const void *x, const void *y)
{
    const he_key *a = (const he_key *)x, *b = (const he_key *)y;
    if (a->other != b->other) return a->other < b->other ? -1 : 1;
    return a->he < b->he ? -1 : a->he > b->he;
}

void ml_hmesh_free(ml_hmesh *m, const ml_allocator *a)
{
    ml_free(a, m->vertex);
    ml_free(a, m->opp);
    memset(m, 0, sizeof(*m));
}

/* Pairs every half-edge with the one running the other way along its edge. The
 * half-edges are bucketed by their smaller endpoint and sorted by the larger. */
static ml_hmesh_verdict pair_edges(const uint32_t *tri, uint32_t T, uint32_t V, uint32_t *opp,
                                   uint32_t *start, he_key *keys)
{
    const uint32_t H = 3 * T;
    uint32_t h, v;
    memset(start, 0, ((size_t)V + 1) * sizeof(uint32_t));
    for (h = 0; h < H; h++) {
        uint32_t a = tri[h], b = tri[ml_he_next(h)];
        start[(a < b ? a : b) + 1]++;
    }
    for (v = 0; v < V; v++) start[v + 1] += start[v];
    for (h = 0; h < H; h++) {
        uint32_t a = tri[h], b = tri[ml_he_next(h)], lo = a < b ? a : b;
        keys[start[lo]].other = a < b ? b : a;
        keys[start[lo]].he = h;
        start[lo]++;
    }
    /* start[v] is now the end of bucket v, i.e. the start of bucket v + 1 */
    for (v = V; v > 0; v--) start[v] = start[v - 1];
    start[0] = 0;
    for (v = 0; v < V; v++) {
        uint32_t i = start[v], end = start[v + 1];
        if (end - i > 1) qsort(keys + i, end - i, sizeof(he_key), cmp_key);
        while (i < end) {
            uint32_t j = i + 1;
            while (j < end && keys[j].other == keys[i].other) j++;
            if (j - i > 2) return ML_HMESH_NONMANIFOLD_EDGE;
            if (j - i == 2) {
                uint32_t h1 = keys[i].he, h2 = keys[i + 1].he;
                if (tri[h1] == tri[h2])
                    return tri[ml_he_prev(h1)] == tri[ml_he_prev(h2)] ? ML_HMESH_DUPLICATE
                                                                      : ML_HMESH_ORIENTATION;
                opp[h1] = h2;
                opp[h2] = h1;
            } else {
                opp[keys[i].he] = ML_NONE;
            }
            i = j;
        }
    }
    return ML_HMESH_OK;
}

/* Every vertex's triangles must form one fan: walking counter-clockwise from a
 * corner (from the boundary corner on a boundary vertex) must reach all of them. */
static ml_hmesh_verdict check_fans(const uint32_t *tri, uint32_t T, uint32_t V, const uint32_t *opp,
                                   uint32_t *degree, uint32_t *first)
{
    const uint32_t H = 3 * T;
    uint32_t h, v;
    for (v = 0; v < V; v++) { degree[v] = 0; first[v] = ML_NONE; }
    for (h = 0; h < H; h++) {
        v = tri[h];
        degree[v]++;
        if (opp[h] == ML_NONE) {
            /* a boundary half-edge leaving v: its fan starts here */
            if (first[v] != ML_NONE && opp[first[v]] == ML_NONE) return ML_HMESH_NONMANIFOLD_VERTEX;
            first[v] = h;
        } else if (first[v] == ML_NONE) {
            first[v] = h;
        }
    }
    for (v = 0; v < V; v++) {
        uint32_t c = first[v], n = 0;
        if (c == ML_NONE) continue;  /* isolated */
        do {
            uint32_t p = opp[ml_he_prev(c)];
            n++;
            if (p == ML_NONE || n > degree[v]) break;
            c = p;
        } while (c != first[v]);
        if (n != degree[v]) return ML_HMESH_NONMANIFOLD_VERTEX;
    }
    return ML_HMESH_OK;
}

ml_status ml_hmesh_build(ml_hmesh *m, const uint32_t *tri, uint32_t T, uint32_t V,
                         ml_hmesh_verdict *verdict, const ml_allocator *a)
{
    const uint32_t H = 3 * T;
    uint32_t *opp = NULL, *start = NULL, *bnd_out = NULL;
    he_key *keys = NULL;
    uint32_t h, t, nb = 0, loops = 0, Hc, j;
    ml_hmesh_verdict vd = ML_HMESH_OK;
    memset(m, 0, sizeof(*m));
    *verdict = ML_HMESH_OK;
    for (t = 0; t < T; t++) {
        const uint32_t *p = tri + 3 * t;
        if (p[0] == p[1] || p[1] == p[2] || p[2] == p[0]) { *verdict = ML_HMESH_DEGENERATE; return ML_OK; }
    }
    opp = (uint32_t *)ml_alloc_array(a, H, sizeof(uint32_t));
    start = (uint32_t *)ml_alloc_array(a, (size_t)V + 1, sizeof(uint32_t));
    keys = (he_key *)ml_alloc_array(a, H, sizeof(he_key));
    if (!opp || !start || !keys) goto oom;
    vd = pair_edges(tri, T, V, opp, start, keys);
    ml_free(a, keys);
    keys = NULL;
    /* two triangles on the same three vertices, oppositely oriented, pair with each
     * other along two (so all three) edges */
    for (t = 0; vd == ML_HMESH_OK && t < T; t++) {
        uint32_t o0 = opp[3 * t], o1 = opp[3 * t + 1], o2 = opp[3 * t + 2];
        if ((o0 != ML_NONE && o1 != ML_NONE && o0 / 3 == o1 / 3) ||
            (o1 != ML_NONE && o2 != ML_NONE && o1 / 3 == o2 / 3) ||
            (o0 != ML_NONE && o2 != ML_NONE && o0 / 3 == o2 / 3))
            vd = ML_HMESH_DUPLICATE;
    }
    bnd_out = (uint32_t *)ml_alloc_array(a, V, sizeof(uint32_t));
    if (!bnd_out) goto oom;
    if (vd == ML_HMESH_OK) vd = check_fans(tri, T, V, opp, start, bnd_out);
    if (vd != ML_HMESH_OK) {
        ml_free(a, opp); ml_free(a, start); ml_free(a, bnd_out);
        *verdict = vd;
        return ML_OK;
    }
    /* boundary half-edges: each boundary vertex has exactly one leaving it */
    for (h = 0; h < H; h++)
        if (opp[h] == ML_NONE) { bnd_out[tri[h]] = h; nb++; }
    Hc = H + 3 * nb;
    m->V = V; m->T = T;
    m->Tc = T + nb;
    m->vertex = (uint32_t *)ml_alloc_array(a, Hc, sizeof(uint32_t));
    m->opp = (uint32_t *)ml_alloc_array(a, Hc, sizeof(uint32_t));
    if (!m->vertex || !m->opp) goto oom;
    if (H) {
        memcpy(m->vertex, tri, (size_t)H * sizeof(uint32_t));
        memcpy(m->opp, opp, (size_t)H * sizeof(uint32_t));
    }
    /* close each boundary loop with a dummy vertex (a handled boundary half-edge has
     * its opposite set) */
    j = T;
    for (h = 0; h < H; h++) {
        uint32_t c, first_tri = j, d;
        if (m->opp[h] != ML_NONE) continue;
        d = V + loops++;
        c = h;
        do {
            /* boundary half-edge c: a -> b; dummy triangle j = (b, a, d) */
            uint32_t a0 = tri[c], b0 = tri[ml_he_next(c)];
            m->vertex[3 * j] = b0;
            m->vertex[3 * j + 1] = a0;
            m->vertex[3 * j + 2] = d;
            m->opp[3 * j] = c;
            m->opp[c] = 3 * j;
            if (j > first_tri) {
                m->opp[3 * j + 1] = 3 * (j - 1) + 2;   /* a -> d against d -> a */
                m->opp[3 * (j - 1) + 2] = 3 * j + 1;
            }
            j++;
            c = bnd_out[b0];
        } while (c != h);
        m->opp[3 * first_tri + 1] = 3 * (j - 1) + 2;
        m->opp[3 * (j - 1) + 2] = 3 * first_tri + 1;
    }
    m->Vc = V + loops;
    ml_free(a, opp); ml_free(a, start); ml_free(a, bnd_out);
    return ML_OK;
oom:
    ml_free(a, opp); ml_free(a, start); ml_free(a, bnd_out); ml_free(a, keys);
    ml_hmesh_free(m, a);
    return ML_ERR_OUT_OF_MEMORY;
}
