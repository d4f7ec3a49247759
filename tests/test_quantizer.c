/* Quantizer and grid: step 1 is exact; every reconstruction lies within its bin
 * (|c - c'| <= step); the dead zone maps small values to 0; the decoder's limit
 * keeps reconstructions below 2^30; the grid round trip is within half a step
 * and exact on grid points; off-grid and non-finite input is refused. */
#include <math.h>
#include <stdlib.h>
#include "testutil.h"
#include "grid.h"
#include "quantizer.h"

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
    TEST_MAIN_END("test_quantizer");
}
