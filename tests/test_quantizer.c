/* Quantizer and grid: step 1 is exact; every reconstruction lies within its bin
 * (|c - c'| <= step); the dead zone maps small values to 0; the decoder's limit
 * keeps reconstructions below 2^30; the grid round trip is within half a step
 * and exact on grid points; off-grid and non-finite input is refused. */
#include <math.h>
#include <stdlib.h>
#include "testutil.h"
#include "grid.h"
#include "quantizer.h"

/* The format's grid position, by floor (ml_grid_quantize takes other routes: a
 * truncation and a correction, two values at a time with SSE2). */
static int grid_reference(const ml_grid *g, float x, int a, int32_t *out)
{
    const double v = ((double)x - (double)g->origin[a]) * (1.0 / (double)g->step);
    double r;
    if (!(v > -(double)ML_GRID_LIMIT && v < (double)ML_GRID_LIMIT)) return 0;
    r = floor(v + 0.5);
    if (r <= -(double)ML_GRID_LIMIT || r >= (double)ML_GRID_LIMIT) return 0;
    *out = (int32_t)r;
    return 1;
}

/* Many points (the blocks and the tail after them): the reference's positions, half
 * steps and the grid's edges included, and a refusal wherever one value fails. */
static void test_grid_paths(void)
{
    enum { P = 1001 };
    static float xyz[3 * P];
    static int32_t got[3 * P], want[3 * P];
    const float mn[3] = { -3.0f, 0.5f, -0.001f }, mx[3] = { 2.0f, 4.0f, 0.002f };
    uint64_t rng = 11;
    ml_grid g;
    size_t i;
    int bad = 0, passed = 0, t;
    CHECK(ml_grid_from_bounds(&g, 16, mn, mx));
    for (t = 0; t < 40; t++) {
        int ok = 1;
        for (i = 0; i < 3 * P; i++) {
            const int a = (int)(i % 3);
            const uint64_t r = test_rng_next(&rng);
            const double k = (double)(int64_t)(r % 80001) - 40000.0;
            switch ((r >> 20) % 3) {
            case 0: xyz[i] = (float)(g.origin[a] + (k + 0.5) * g.step); break;   /* half steps */
            case 1: xyz[i] = (float)(g.origin[a] + k * g.step); break;
            default: xyz[i] = (float)(g.origin[a] + ((double)(r >> 32) / 4294967296.0 - 0.5) * 1e4 * g.step); break;
            }
        }
        if (t % 4 == 1) xyz[(size_t)(test_rng_next(&rng) % (3 * P))] = (float)NAN;
        if (t % 4 == 2) xyz[(size_t)(test_rng_next(&rng) % (3 * P))] = 1e9f;
        if (t % 4 == 3) {
            /* at the grid's edge (within the float's rounding, coarser there than a step) */
            const size_t at = (size_t)(test_rng_next(&rng) % (3 * P));
            xyz[at] = (float)(g.origin[at % 3] + ((double)ML_GRID_LIMIT - 1.0 + 0.25 * (double)(t % 8)) * g.step);
        }
        for (i = 0; i < 3 * P && ok; i++) ok = grid_reference(&g, xyz[i], (int)(i % 3), &want[i]);
        passed += ok;
        if (ml_grid_quantize(&g, xyz, P, got) != ok) bad++;
        else if (ok) for (i = 0; i < 3 * P; i++) if (got[i] != want[i]) { bad++; break; }
    }
    CHECK_MSG(bad == 0, "%d of 40 point sets quantized unlike the format's rounding", bad);
    CHECK(passed >= 10 && passed < 40);   /* both outcomes were tried */
}

int main(void)
{
    uint64_t rng = 5;
    int i;
    const uint32_t steps[] = { 1, 2, 3, 7, 16, 1000, 65537, ML_STEP_MAX };
    size_t k;
    for (i = -1000; i <= 1000; i++) {
        CHECK(ml_quantize(i, 1, 0) == i);
        CHECK(ml_dequantize(ml_quantize(i, 1, 0), 1, ml_dequant_offset(1, 15)) == i);
    }
    for (k = 0; k < sizeof(steps) / sizeof(steps[0]); k++) {
        const uint32_t s = steps[k], rounding = (uint32_t)(((uint64_t)s * 6) >> 4), off = ml_dequant_offset(s, 2);
        int bad = 0;
        for (i = 0; i < 20000; i++) {
            int32_t c = (int32_t)(test_rng_next(&rng) % (1u << 28)) - (1 << 27);
            int32_t q = ml_quantize(c, s, rounding), r = ml_dequantize(q, s, off);
            if ((uint32_t)(q < 0 ? -q : q) > ml_dequant_limit(s, off)) bad = 1;
            if (llabs((long long)c - r) > (long long)s) bad = 1;
            if ((c < 0 && q > 0) || (c > 0 && q < 0)) bad = 1;
        }
        CHECK_MSG(!bad, "step %u: reconstruction outside the bin or sign flipped", s);
        if (s > 1) {
            CHECK(ml_quantize((int32_t)(s / 2), s, rounding) == 0);     /* dead zone */
            CHECK(ml_quantize(-(int32_t)(s / 2), s, rounding) == 0);
        }
        CHECK((uint64_t)ml_dequant_limit(s, off) * s + off <= ((uint64_t)1 << 30));
    }
    {
        ml_grid g;
        float mn[3] = { -1.0f, 2.0f, 0.0f }, mx[3] = { 1.0f, 2.5f, 0.25f };
        float p[6] = { -1.0f, 2.0f, 0.0f, 1.0f, 2.5f, 0.25f }, back[6];
        int32_t q[2 * 3], q2[6];
        CHECK(ml_grid_from_bounds(&g, 16, mn, mx));
        CHECK(ml_grid_quantize(&g, p, 2, q));
        /* the box's ends land inside the signed 16-bit range */
        for (i = 0; i < 6; i++) CHECK(q[i] >= -32767 && q[i] <= 32767);
        ml_grid_dequantize(&g, q, 2, back);
        for (i = 0; i < 6; i++) CHECK(fabs((double)back[i] - p[i]) <= 0.5 * g.step + 1e-6);
        ml_grid_quantize(&g, back, 2, q2);             /* grid points are fixed points */
        for (i = 0; i < 6; i++) CHECK(q2[i] == q[i]);
        p[0] = 100.0f;                                  /* far outside but within headroom */
        CHECK(ml_grid_quantize(&g, p, 2, q));
        p[0] = 1e9f;
        CHECK(!ml_grid_quantize(&g, p, 2, q));
        p[0] = (float)NAN;
        CHECK(!ml_grid_quantize(&g, p, 2, q));
        p[0] = (float)INFINITY;
        CHECK(!ml_bounds_of(p, 2, mn, mx));
        mn[0] = mx[0] = mn[1] = mx[1] = mn[2] = mx[2] = 3.0f;  /* a single point */
        CHECK(ml_grid_from_bounds(&g, 16, mn, mx) && g.step > 0.0f);
    }
    test_grid_paths();
    TEST_MAIN_END("test_quantizer");
}
