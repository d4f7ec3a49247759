/* The streaming lifting pipelines run vectorisable 32-bit kernels on whole frames,
 * with the exact 64-bit kernels (saturating to int32) as the fallback for frames
 * whose inputs leave the fast path's bound. Both paths must equal the reference
 * transform: frames wide enough for the kernels' blocks and their tails, signals
 * inside the bound (fast path), at its edge, beyond it and over the whole int32
 * range (saturation), forward and inverse, every filter, levels 0..5. The inverse
 * is also fed arbitrary coefficients, as a hostile stream would give it. */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "lifting.h"
#include "memory.h"

#define W 37      /* two blocks of 16 and a tail of 5 */
#define MAXN 40

static int32_t sig[W][MAXN], coef[W][MAXN], back[W][MAXN], scratch[MAXN];

/* Channel values by kind: 0 small, 1 near the [6,2] bound 2^22, 2 near the [4,2]
 * bound 2^26, 3 near 2^29, 4 anything in int32 (with the extremes). */
static int32_t value(uint64_t *rng, int kind)
{
    static const int32_t span[4] = { 1 << 12, 1 << 22, 1 << 26, 1 << 29 };
    uint64_t r = test_rng_next(rng);
    if (kind < 4) {
        int64_t v = (int64_t)(r % (2 * (uint64_t)span[kind])) - span[kind];
        if ((r >> 40) % 8 == 0) v = (r >> 50) & 1 ? span[kind] - 1 : -(int64_t)span[kind];
        return (int32_t)v;
    }
    switch ((r >> 60) & 3) {
    case 0: return INT32_MAX;
    case 1: return INT32_MIN;
    default: return (int32_t)(uint32_t)(r >> 16);
    }
}

static uint32_t high_pos(uint32_t n, uint32_t j, uint32_t k) { return ml_lift_low_length(n, j) + k; }

int main(void)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    uint64_t rng = 987654321;
    int fi, kind;
    for (fi = 0; fi < 4; fi++) {
        const ml_filter_info *f = ml_filter_get((ml_filter)fi);
        uint32_t levels, n;
        for (kind = 0; kind < 5; kind++) {
            for (levels = 0; levels <= 5; levels++) {
                for (n = 1; n <= MAXN; n += 1 + (n > 12) * 3) {
                    ml_lift_fwd fw;
                    ml_lift_inv iv;
                    uint32_t c, t, j, k, g, gop = 1u << levels, ngop = (n + gop - 1) / gop;
                    int pass, mismatch = 0;
                    /* one channel in eight of another kind, so a frame's channels differ */
                    for (c = 0; c < W; c++)
                        for (t = 0; t < n; t++) sig[c][t] = value(&rng, c % 8 == 3 ? (kind + 2) % 5 : kind);
                    /* forward: streaming against the reference */
                    for (c = 0; c < W; c++) ml_lift_forward_reference(f, levels, sig[c], n, coef[c], scratch);
                    CHECK(ml_lift_fwd_init(&fw, &a, f, levels, W));
                    for (t = 0; t < n; t++) {
                        int32_t fr[W];
                        for (c = 0; c < W; c++) fr[c] = sig[c][t];
                        CHECK(ml_lift_fwd_push(&fw, fr));
                    }
                    CHECK(ml_lift_fwd_end(&fw));
                    for (k = 0; k < ml_lift_fwd_low_count(&fw); k++)
                        for (c = 0; c < W; c++)
                            if (ml_frame_ring_at(&fw.low, k)[c] != coef[c][k]) mismatch = 1;
                    for (j = 1; j <= levels; j++)
                        for (k = 0; k < ml_lift_fwd_high_count(&fw, j); k++)
                            for (c = 0; c < W; c++)
                                if (ml_frame_ring_at(&fw.stage[j - 1].high, k)[c] != coef[c][high_pos(n, j, k)])
                                    mismatch = 1;
                    CHECK_MSG(!mismatch, "streaming forward != reference: filter %d kind %d levels %u n %u",
                              fi, kind, levels, n);
                    ml_lift_fwd_free(&fw);
                    /* inverse: of the forward's coefficients, then of arbitrary ones */
                    for (pass = 0; pass < 2; pass++) {
                        if (pass == 1)
                            for (c = 0; c < W; c++)
                                for (t = 0; t < n; t++) coef[c][t] = value(&rng, kind);
                        for (c = 0; c < W; c++) ml_lift_inverse_reference(f, levels, coef[c], n, back[c], scratch);
                        CHECK(ml_lift_inv_init(&iv, &a, f, levels, W, 4096));
                        for (g = 0; g < ngop; g++) {
                            int32_t *slot = ml_lift_inv_low_slot(&iv);
                            for (c = 0; c < W; c++) slot[c] = coef[c][g];
                            for (j = levels; j >= 1; j--) {
                                uint32_t per = gop >> j, nd = ml_lift_low_length(n, j - 1) / 2;
                                for (k = g * per; k < (g + 1) * per && k < nd; k++) {
                                    slot = ml_lift_inv_high_slot(&iv, j);
                                    for (c = 0; c < W; c++) slot[c] = coef[c][high_pos(n, j, k)];
                                }
                            }
                            if (g + 1 == ngop) ml_lift_inv_end(&iv, n);
                            CHECK(ml_lift_inv_run(&iv, 4096));
                        }
                        CHECK(iv.out.end == n);
                        mismatch = 0;
                        for (t = 0; t < iv.out.end && t < n; t++)
                            for (c = 0; c < W; c++)
                                if (ml_frame_ring_at(&iv.out, t)[c] != back[c][t]) mismatch = 1;
                        if (pass == 0 && kind <= 1)   /* far from saturation the round trip is exact */
                            for (t = 0; t < n; t++)
                                for (c = 0; c < W; c++)
                                    if (back[c][t] != sig[c][t]) mismatch = 1;
                        CHECK_MSG(!mismatch, "streaming inverse != reference: filter %d kind %d levels %u n %u pass %d",
                                  fi, kind, levels, n, pass);
                        ml_lift_inv_free(&iv);
                    }
                }
            }
        }
    }
    TEST_MAIN_END("test_lift_fast");
}
