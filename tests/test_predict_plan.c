/* The decoder's planned undo of the spatial prediction (lib/src/predict_plan.c)
 * against the definition (ml_predict vertex by vertex, every value checked against
 * its axis' limit): the same values and the same verdict on random meshes with
 * every kind of vertex (no earlier neighbour, with and without v - 1, up to five
 * neighbours, hubs of hundreds), both fallbacks (chain or not), residuals small and
 * large, limits that pass and limits that fail at the first, a middle or the last
 * vertex; the encoder's residuals of known values; and the one-array form (basis
 * coefficients) with limits up to 2^30. The
 * build with -DML_PLAN_PLAIN (make check-exact) runs the plain loop. */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "mesh_adjacency.h"
#include "predict_plan.h"
#include "memory.h"

/* The definition: returns 0 at the first value beyond its limit. */
static int reference(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain, const uint32_t lim[3])
{
    uint32_t v, a;
    for (v = 0; v < V; v++)
        for (a = 0; a < 3; a++) {
            const int64_t q = (int64_t)x[3 * (size_t)v + a] + ml_predict(adj, x + a, 3, v, chain);
            if (q > (int64_t)lim[a] || q < -(int64_t)lim[a]) return 0;
            x[3 * (size_t)v + a] = (int32_t)q;
        }
    return 1;
}

/* The definition on one array (stride 1). */
static int reference1(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain, uint32_t lim)
{
    uint32_t v;
    for (v = 0; v < V; v++) {
        const int64_t q = (int64_t)x[v] + ml_predict(adj, x, 1, v, chain);
        if (q > (int64_t)lim || q < -(int64_t)lim) return 0;
        x[v] = (int32_t)q;
    }
    return 1;
}

/* A strip of triangles (v, v+1, v+2) with random far corners, a few hubs joined to
 * many vertices, and vertices on no triangle. */
static uint32_t random_mesh(uint64_t *rng, uint32_t V, uint32_t *tri, uint32_t cap)
{
    uint32_t T = 0, v;
    for (v = 0; v + 2 < V && T < cap; v++) {
        const uint64_t r = test_rng_next(rng);
        if (r % 11 == 0) continue;                 /* a gap: some vertices lose neighbours */
        tri[3 * T] = v;
        tri[3 * T + 1] = v + 1;
        tri[3 * T + 2] = (r >> 8) % 5 == 0 ? (uint32_t)((r >> 16) % V) : v + 2;
        T++;
    }
    for (v = 0; v < 3 && V > 10; v++) {
        const uint32_t hub = (uint32_t)(test_rng_next(rng) % V);
        uint32_t k, spokes = (uint32_t)(test_rng_next(rng) % 300);
        for (k = 0; k < spokes && T < cap; k++) {
            tri[3 * T] = hub;
            tri[3 * T + 1] = (uint32_t)(test_rng_next(rng) % V);
            tri[3 * T + 2] = (uint32_t)(test_rng_next(rng) % V);
            T++;
        }
    }
    return T;
}

int main(void)
{
    const ml_allocator a = ml_allocator_resolve(NULL);
    uint64_t rng = 0x5DEECE66Dull;
    uint32_t round, kinds_seen[13] = { 0 };
    for (round = 0; round < 400; round++) {
        const uint32_t V = 1 + (uint32_t)(test_rng_next(&rng) % (round < 40 ? 8 : 3000));
        const uint32_t cap = 4 * V + 1000;
        uint32_t *tri = (uint32_t *)malloc(3 * (size_t)cap * sizeof(uint32_t));
        int32_t *e = (int32_t *)malloc(3 * (size_t)V * sizeof(int32_t));
        int32_t *x0 = (int32_t *)malloc(3 * (size_t)V * sizeof(int32_t));
        int32_t *x1 = (int32_t *)malloc(3 * (size_t)V * sizeof(int32_t));
        const uint32_t T = random_mesh(&rng, V, tri, cap);
        ml_adjacency adj;
        ml_predict_plan plan;
        uint32_t i, trial;
        CHECK(ml_adjacency_build(&adj, &a, V, tri, T));
        CHECK(ml_predict_plan_build(&plan, &adj, &a));
        adj.plan = &plan;
        for (i = 0; i < V; i++) kinds_seen[plan.kind[i] == ML_PLAN_GENERAL ? 12 : plan.kind[i]]++;
        for (trial = 0; trial < 6; trial++) {
            const int chain = trial & 1;
            const uint32_t mode = trial / 2;
            uint32_t lim[3];
            int r0, r1;
            for (i = 0; i < 3; i++)
                lim[i] = mode == 0 ? ML_PLAN_LIMIT - 1 - (uint32_t)(test_rng_next(&rng) % 5)
                                   : 1 + (uint32_t)(test_rng_next(&rng) % (mode == 1 ? 5000 : 60));
            CHECK(ml_predict_plan_applies(lim));
            for (i = 0; i < 3 * V; i++) {
                const uint64_t r = test_rng_next(&rng);
                /* mostly small, some large (up to the coder's 2^30 - 1: the limits fail) */
                e[i] = (int32_t)(r % 41) - 20;
                if (mode == 0 && (r >> 32) % 97 == 0) e[i] = (int32_t)((r >> 8) % (1u << 27)) - (1 << 26);
                if (mode == 0 && (r >> 32) % 100003 == 0) e[i] = (int32_t)((1u << 30) - 1);
            }
            memcpy(x0, e, 3 * (size_t)V * sizeof(int32_t));
            memcpy(x1, e, 3 * (size_t)V * sizeof(int32_t));
            r0 = reference(&adj, x0, V, chain, lim);
            r1 = ml_predict_plan_undo3(&plan, &adj, x1, chain, lim);
            CHECK_MSG(r0 == r1, "round %u trial %u: verdict %d, plan %d (V %u)", round, trial, r0, r1, V);
            if (r0 && r1) CHECK(memcmp(x0, x1, 3 * (size_t)V * sizeof(int32_t)) == 0);
        }
        /* the encoder's residuals of known values: small, and some near 2^30 (the
         * vector loop's bound fails and the plain loop takes the frame) */
        for (trial = 0; trial < 4; trial++) {
            const int chain = trial & 1;
            uint32_t v, ax;
            int same = 1;
            for (i = 0; i < 3 * V; i++) {
                const uint64_t r = test_rng_next(&rng);
                x0[i] = (int32_t)(r % 4001) - 2000;
                if (trial >= 2 && (r >> 32) % 1000 == 0) x0[i] = (int32_t)((r >> 8) % (1u << 30)) - (1 << 29) * 2 + 1;
            }
            CHECK(ml_predict_plan_residuals3(&plan, &adj, x0, chain));
            for (v = 0; v < V; v++)
                for (ax = 0; ax < 3; ax++)
                    same &= plan.y[4 * (size_t)v + ax] ==
                            (int32_t)((int64_t)x0[3 * (size_t)v + ax] - ml_predict(&adj, x0 + ax, 3, v, chain));
            CHECK_MSG(same, "round %u residual trial %u (V %u)", round, trial, V);
        }
        /* the encoder's residuals of one array (a basis vector's coefficients), any
         * int32 */
        for (trial = 0; trial < 4; trial++) {
            const int chain = trial & 1;
            uint32_t v;
            int same = 1;
            for (i = 0; i < V; i++) {
                const uint64_t r = test_rng_next(&rng);
                x0[i] = (int32_t)(r % 4001) - 2000;
                if (trial >= 2 && (r >> 32) % 100 == 0) x0[i] = (int32_t)(uint32_t)(r >> 16);
            }
            ml_predict_plan_residuals1(&plan, &adj, x0, chain, x1);
            for (v = 0; v < V; v++) same &= x1[v] == (int32_t)((int64_t)x0[v] - ml_predict(&adj, x0, 1, v, chain));
            CHECK_MSG(same, "round %u array residual trial %u (V %u)", round, trial, V);
        }
        /* one array, limits up to 2^30 - 1 (a basis segment's coefficients) */
        for (trial = 0; trial < 4; trial++) {
            const int chain = trial & 1;
            const uint32_t lim = trial < 2 ? (1u << 30) - 1 : 1 + (uint32_t)(test_rng_next(&rng) % 3000);
            int r0, r1;
            for (i = 0; i < V; i++) {
                const uint64_t r = test_rng_next(&rng);
                e[i] = (int32_t)(r % 2001) - 1000;
                if ((r >> 32) % 50 == 0) e[i] = (int32_t)((r >> 8) % (1u << 29)) - (1 << 28);
            }
            memcpy(x0, e, (size_t)V * sizeof(int32_t));
            memcpy(x1, e, (size_t)V * sizeof(int32_t));
            r0 = reference1(&adj, x0, V, chain, lim);
            r1 = ml_predict_plan_undo1(&plan, &adj, x1, chain, lim);
            CHECK_MSG(r0 == r1, "round %u array trial %u: verdict %d, plan %d", round, trial, r0, r1);
            if (r0 && r1) CHECK(memcmp(x0, x1, (size_t)V * sizeof(int32_t)) == 0);
        }
        ml_predict_plan_free(&plan, &a);
        ml_adjacency_free(&adj, &a);
        free(tri); free(e); free(x0); free(x1);
    }
    /* every kind met (2n + p: n earlier neighbours, p = 1 when v - 1 is one; 12: the
     * general path); 1 (no neighbour, yet v - 1 one) cannot be, nor 10 (five others:
     * the general path) */
    for (round = 0; round < 13; round++)
        if (round != 1 && round != 10) CHECK_MSG(kinds_seen[round] > 0, "kind %u never met", round);
    CHECK(kinds_seen[1] == 0 && kinds_seen[10] == 0);
    TEST_MAIN_END("test_predict_plan");
}
