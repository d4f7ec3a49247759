/* Triangle meshes generated for the connectivity tests and bench/conn_bench: spheres
 * (subdivided octahedron and icosahedron), grids with holes and flipped diagonals,
 * tori, voxel slabs with tunnels (genus = tunnels), plus relabelling, shuffling and
 * unused vertices. Every generator orients its triangles consistently. */
#ifndef MESHLIFT_MESH_GEN_H
#define MESHLIFT_MESH_GEN_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct tmesh {
    uint32_t V, T;
    uint32_t *tri;
    float *xyz;
    uint32_t vcap, tcap;
} tmesh;

static void tm_init(tmesh *m) { memset(m, 0, sizeof(*m)); }
static void tm_free(tmesh *m) { free(m->tri); free(m->xyz); tm_init(m); }

static uint32_t tm_vertex(tmesh *m, double x, double y, double z)
{
    if (m->V == m->vcap) {
        m->vcap = m->vcap ? 2 * m->vcap : 64;
        m->xyz = (float *)realloc(m->xyz, 3 * (size_t)m->vcap * sizeof(float));
    }
    m->xyz[3 * m->V] = (float)x; m->xyz[3 * m->V + 1] = (float)y; m->xyz[3 * m->V + 2] = (float)z;
    return m->V++;
}

static void tm_tri(tmesh *m, uint32_t a, uint32_t b, uint32_t c)
{
    if (m->T == m->tcap) {
        m->tcap = m->tcap ? 2 * m->tcap : 64;
        m->tri = (uint32_t *)realloc(m->tri, 3 * (size_t)m->tcap * sizeof(uint32_t));
    }
    m->tri[3 * m->T] = a; m->tri[3 * m->T + 1] = b; m->tri[3 * m->T + 2] = c;
    m->T++;
}

/* xorshift64* */
static uint64_t tm_rng(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12; x ^= x << 25; x ^= x >> 27;
    *s = x;
    return x * 2685821657736338717ull;
}

/* Midpoint subdivision: each triangle into four, midpoints shared through a hash of
 * the edge; then every vertex onto the unit sphere. */
static void tm_subdivide(tmesh *m)
{
    uint32_t T = m->T, t, hcap = 1;
    uint32_t *old = m->tri, *hk, *hv;
    while (hcap < 6 * T + 8) hcap *= 2;
    hk = (uint32_t *)malloc(2 * (size_t)hcap * sizeof(uint32_t));
    hv = (uint32_t *)malloc((size_t)hcap * sizeof(uint32_t));
    memset(hk, 0xFF, 2 * (size_t)hcap * sizeof(uint32_t));
    m->tri = NULL; m->T = 0; m->tcap = 0;
    for (t = 0; t < T; t++) {
        uint32_t mid[3], c;
        for (c = 0; c < 3; c++) {
            uint32_t a = old[3 * t + c], b = old[3 * t + (c + 1) % 3], lo = a < b ? a : b, hi = a < b ? b : a;
            uint32_t h = (lo * 2654435761u ^ hi * 40503u) & (hcap - 1);
            while (hk[2 * h] != 0xFFFFFFFFu && !(hk[2 * h] == lo && hk[2 * h + 1] == hi)) h = (h + 1) & (hcap - 1);
            if (hk[2 * h] == 0xFFFFFFFFu) {
                hk[2 * h] = lo; hk[2 * h + 1] = hi;
                hv[h] = tm_vertex(m, (m->xyz[3 * a] + m->xyz[3 * b]) / 2, (m->xyz[3 * a + 1] + m->xyz[3 * b + 1]) / 2,
                                  (m->xyz[3 * a + 2] + m->xyz[3 * b + 2]) / 2);
            }
            mid[c] = hv[h];
        }
        tm_tri(m, old[3 * t], mid[0], mid[2]);
        tm_tri(m, mid[0], old[3 * t + 1], mid[1]);
        tm_tri(m, mid[2], mid[1], old[3 * t + 2]);
        tm_tri(m, mid[0], mid[1], mid[2]);
    }
    free(old); free(hk); free(hv);
}

static void tm_project_sphere(tmesh *m)
{
    uint32_t v;
    for (v = 0; v < m->V; v++) {
        float *p = m->xyz + 3 * v;
        double r = sqrt((double)p[0] * p[0] + (double)p[1] * p[1] + (double)p[2] * p[2]);
        if (r > 0) { p[0] = (float)(p[0] / r); p[1] = (float)(p[1] / r); p[2] = (float)(p[2] / r); }
    }
}

static void gen_octa_sphere(tmesh *m, int levels)
{
    static const int f[8][3] = { {0,2,4}, {2,1,4}, {1,3,4}, {3,0,4}, {2,0,5}, {1,2,5}, {3,1,5}, {0,3,5} };
    int i;
    tm_init(m);
    tm_vertex(m, 1, 0, 0); tm_vertex(m, -1, 0, 0); tm_vertex(m, 0, 1, 0);
    tm_vertex(m, 0, -1, 0); tm_vertex(m, 0, 0, 1); tm_vertex(m, 0, 0, -1);
    for (i = 0; i < 8; i++) tm_tri(m, (uint32_t)f[i][0], (uint32_t)f[i][1], (uint32_t)f[i][2]);
    for (i = 0; i < levels; i++) tm_subdivide(m);
    tm_project_sphere(m);
}

static void gen_ico_sphere(tmesh *m, int levels)
{
    static const int f[20][3] = {
        {0,11,5}, {0,5,1}, {0,1,7}, {0,7,10}, {0,10,11}, {1,5,9}, {5,11,4}, {11,10,2}, {10,7,6}, {7,1,8},
        {3,9,4}, {3,4,2}, {3,2,6}, {3,6,8}, {3,8,9}, {4,9,5}, {2,4,11}, {6,2,10}, {8,6,7}, {9,8,1} };
    const double t = (1.0 + sqrt(5.0)) / 2.0;
    int i;
    tm_init(m);
    tm_vertex(m, -1, t, 0); tm_vertex(m, 1, t, 0); tm_vertex(m, -1, -t, 0); tm_vertex(m, 1, -t, 0);
    tm_vertex(m, 0, -1, t); tm_vertex(m, 0, 1, t); tm_vertex(m, 0, -1, -t); tm_vertex(m, 0, 1, -t);
    tm_vertex(m, t, 0, -1); tm_vertex(m, t, 0, 1); tm_vertex(m, -t, 0, -1); tm_vertex(m, -t, 0, 1);
    for (i = 0; i < 20; i++) tm_tri(m, (uint32_t)f[i][0], (uint32_t)f[i][1], (uint32_t)f[i][2]);
    for (i = 0; i < levels; i++) tm_subdivide(m);
    tm_project_sphere(m);
}

/* A gx x gy grid of vertices; quad (x, y) is left out where hole(x, y) (NULL: none);
 * diagonals all one way, or random with flip_seed != 0. */
static void gen_grid(tmesh *m, uint32_t gx, uint32_t gy, int (*hole)(uint32_t, uint32_t), uint64_t flip_seed)
{
    uint32_t x, y;
    tm_init(m);
    for (y = 0; y < gy; y++)
        for (x = 0; x < gx; x++) tm_vertex(m, x, y, 0.1 * sin(0.7 * x + 0.3 * y));
    for (y = 0; y + 1 < gy; y++)
        for (x = 0; x + 1 < gx; x++) {
            uint32_t i = y * gx + x;
            if (hole && hole(x, y)) continue;
            if (flip_seed && (tm_rng(&flip_seed) >> 40) & 1) {
                tm_tri(m, i, i + 1, i + gx + 1);
                tm_tri(m, i, i + gx + 1, i + gx);
            } else {
                tm_tri(m, i, i + 1, i + gx);
                tm_tri(m, i + 1, i + gx + 1, i + gx);
            }
        }
}

/* A regular torus: nu x nv vertices (both >= 3), every valence 6, genus 1. */
static void gen_torus(tmesh *m, uint32_t nu, uint32_t nv)
{
    uint32_t i, j;
    tm_init(m);
    for (i = 0; i < nu; i++)
        for (j = 0; j < nv; j++) {
            double u = 6.283185307179586 * i / nu, v = 6.283185307179586 * j / nv;
            tm_vertex(m, (2 + cos(v)) * cos(u), (2 + cos(v)) * sin(u), sin(v));
        }
    for (i = 0; i < nu; i++)
        for (j = 0; j < nv; j++) {
            uint32_t a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv,
                     d = i * nv + (j + 1) % nv;
            tm_tri(m, a, b, c);
            tm_tri(m, a, c, d);
        }
}

static int slab_is_tunnel(const uint32_t (*tunnel)[2], uint32_t n, uint32_t x, uint32_t y)
{
    uint32_t i;
    for (i = 0; i < n; i++) if (tunnel[i][0] == x && tunnel[i][1] == y) return 1;
    return 0;
}

/* The surface of an nx x ny x 1 slab of unit voxels with the voxels at the given
 * positions taken out (interior, apart from each other and the border): a closed
 * surface of genus `ntunnels`. Unused grid points are dropped. */
static void gen_voxel_slab(tmesh *m, uint32_t nx, uint32_t ny, const uint32_t (*tunnel)[2], uint32_t ntunnels)
{
    const uint32_t P = (nx + 1) * (ny + 1) * 2;
    uint32_t *map = (uint32_t *)malloc((size_t)P * sizeof(uint32_t)), i, j, d;
    static const int ccw[4][2] = { {0,0}, {1,0}, {1,1}, {0,1} };
    tm_init(m);
    for (i = 0; i < P; i++) map[i] = 0xFFFFFFFFu;
#define SLAB_FULL(x, y) ((x) >= 0 && (y) >= 0 && (x) < (int)nx && (y) < (int)ny && !slab_is_tunnel(tunnel, ntunnels, (uint32_t)(x), (uint32_t)(y)))
    for (i = 0; i < nx; i++)
        for (j = 0; j < ny; j++) {
            int ii = (int)i, jj = (int)j;
            if (!SLAB_FULL(ii, jj)) continue;
            for (d = 0; d < 3; d++) {
                int s;
                for (s = -1; s <= 1; s += 2) {
                    int nb[3] = { ii, jj, 0 }, corner[3], q;
                    uint32_t idx[4], u = (d + 1) % 3, v = (d + 2) % 3;
                    nb[d] += s;
                    if (d < 2 ? SLAB_FULL(nb[0], nb[1]) : 0) continue;
                    for (q = 0; q < 4; q++) {
                        int e = s > 0 ? q : 3 - q, x, y, z;
                        uint32_t key;
                        corner[0] = ii; corner[1] = jj; corner[2] = 0;
                        corner[d] += s > 0 ? 1 : 0;
                        corner[u] += ccw[e][0];
                        corner[v] += ccw[e][1];
                        x = corner[0]; y = corner[1]; z = corner[2];
                        key = ((uint32_t)x * (ny + 1) + (uint32_t)y) * 2 + (uint32_t)z;
                        if (map[key] == 0xFFFFFFFFu) map[key] = tm_vertex(m, x, y, z);
                        idx[q] = map[key];
                    }
                    tm_tri(m, idx[0], idx[1], idx[2]);
                    tm_tri(m, idx[0], idx[2], idx[3]);
                }
            }
        }
#undef SLAB_FULL
    free(map);
}

/* Adds src as another component of dst. */
static void tm_append(tmesh *dst, const tmesh *src, double dx)
{
    uint32_t base = dst->V, v, t;
    for (v = 0; v < src->V; v++) tm_vertex(dst, src->xyz[3 * v] + dx, src->xyz[3 * v + 1], src->xyz[3 * v + 2]);
    for (t = 0; t < src->T; t++) tm_tri(dst, base + src->tri[3 * t], base + src->tri[3 * t + 1], base + src->tri[3 * t + 2]);
}

/* Random vertex labels (with `extra` unused vertices mixed in), triangle order and
 * corner rotation. */
static void tm_shuffle(tmesh *m, uint64_t seed, uint32_t extra)
{
    uint32_t V = m->V + extra, *label = (uint32_t *)malloc((size_t)V * sizeof(uint32_t)), i, t;
    float *xyz = (float *)malloc(3 * (size_t)V * sizeof(float));
    for (i = 0; i < V; i++) label[i] = i;
    for (i = V; i > 1; i--) { uint32_t j = (uint32_t)(tm_rng(&seed) % i), x = label[i - 1]; label[i - 1] = label[j]; label[j] = x; }
    for (i = 0; i < V; i++) {
        const float *p = i < m->V ? m->xyz + 3 * i : m->xyz;
        memcpy(xyz + 3 * (size_t)label[i], p, 3 * sizeof(float));
    }
    for (t = 0; t < m->T; t++) m->tri[3 * t] = label[m->tri[3 * t]], m->tri[3 * t + 1] = label[m->tri[3 * t + 1]],
                              m->tri[3 * t + 2] = label[m->tri[3 * t + 2]];
    for (t = m->T; t > 1; t--) {
        uint32_t j = (uint32_t)(tm_rng(&seed) % t), c, tmp[3];
        memcpy(tmp, m->tri + 3 * (t - 1), sizeof(tmp));
        memcpy(m->tri + 3 * (t - 1), m->tri + 3 * j, sizeof(tmp));
        memcpy(m->tri + 3 * j, tmp, sizeof(tmp));
        c = (uint32_t)(tm_rng(&seed) % 3);
        for (i = 0; i < c; i++) {
            uint32_t *p = m->tri + 3 * (t - 1), a = p[0];
            p[0] = p[1]; p[1] = p[2]; p[2] = a;
        }
    }
    free(m->xyz);
    free(label);
    m->xyz = xyz;
    m->V = V;
    m->vcap = V;
}

#endif
