/* Lifting: perfect reconstruction of the reference on random integer signals of every
 * length 1..70 and level count 0..8, for each filter; the streaming forward and
 * inverse pipelines give exactly the reference's coefficients and samples when fed
 * the way the encoder and decoder feed them (frame by frame; GOP by GOP). */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "lifting.h"
#include "memory.h"

#define W 3
#define MAXN 70

static int32_t sig[W][MAXN], ref[W][MAXN], back[W][MAXN], scratch[MAXN];

static void fill(uint64_t *rng, uint32_t n, int smooth)
{
    uint32_t c, t;
    for (c = 0; c < W; c++) {
        int64_t v = (int64_t)(test_rng_next(rng) % 200000) - 100000;
        for (t = 0; t < n; t++) {
            if (smooth) v += (int64_t)(test_rng_next(rng) % 2001) - 1000;
            else v = (int64_t)(test_rng_next(rng) % (1u << 25)) - (1 << 24);
            sig[c][t] = (int32_t)v;
        }
    }
}

/* Position of coefficient (level j high index k) in the reference layout. */
static uint32_t high_pos(uint32_t n, uint32_t j, uint32_t k) { return ml_lift_low_length(n, j) + k; }

/* The deferred high coefficients of the test below: given from ref on request. */
typedef struct deferred { uint32_t n, next[ML_MAX_LEVELS + 1], calls; } deferred;

static int fill_from_ref(void *user, uint32_t j, int32_t *dst)
{
    deferred *q = (deferred *)user;
    uint32_t c;
    if (j < 1 || j > ML_MAX_LEVELS || q->next[j] >= ml_lift_low_length(q->n, j - 1) / 2) return 0;
    for (c = 0; c < W; c++) dst[c] = ref[c][high_pos(q->n, j, q->next[j])];
    q->next[j]++;
    q->calls++;
    return 1;
}

/* The inverse as the decoder drives it: high bands deferred (ml_lift_inv_defer_high,
 * asked for through the fill function), a GOP given only when no frame can be made
 * without it, frames taken one at a time. The same samples as the reference, every
 * high coefficient asked for once and in order, and the frames held bounded by the
 * filter's reach per level, not by the GOPs given. */
static void inverse_on_demand(const ml_allocator *a, const ml_filter_info *f, int fi, uint32_t levels, uint32_t n)
{
    const uint32_t gop = 1u << levels, ngop = (n + gop - 1) / gop;
    const uint32_t P = (uint32_t)f->predict_pairs;
    ml_lift_inv iv;
    deferred q;
    uint32_t g = 0, taken = 0, j, c, most = 0;
    int mismatch = 0;
    memset(&q, 0, sizeof(q));
    q.n = n;
    CHECK(ml_lift_inv_init(&iv, a, f, levels, W, 4096));
    ml_lift_inv_set_fill(&iv, fill_from_ref, &q);
    for (;;) {
        uint32_t held = 0;
        CHECK(ml_lift_inv_run(&iv, 1));
        if (iv.out.end > taken) {
            for (c = 0; c < W; c++)
                if (ml_frame_ring_at(&iv.out, taken)[c] != sig[c][taken]) mismatch = 1;
            taken++;
            ml_frame_ring_drop_below(&iv.out, taken);
        } else if (g < ngop) {
            uint32_t count[ML_MAX_LEVELS + 1] = { 0 };
            int32_t *slot = ml_lift_inv_low_slot(&iv);
            for (c = 0; c < W; c++) slot[c] = ref[c][g];
            for (j = 1; j <= levels; j++) {
                const uint32_t per = gop >> j, nd = ml_lift_low_length(n, j - 1) / 2;
                count[j] = g * per >= nd ? 0 : (g + 1) * per <= nd ? per : nd - g * per;
            }
            CHECK(ml_lift_inv_defer_high(&iv, count));
            if (++g == ngop) ml_lift_inv_end(&iv, n);
        } else {
            break;
        }
        held = iv.pool.total - iv.pool.free_count;
        if (held > most) most = held;
    }
    CHECK_MSG(taken == n && !mismatch, "on-demand inverse: %u of %u frames, mismatch %d (filter %d levels %u)",
              taken, n, mismatch, fi, levels);
    for (j = 1; j <= levels; j++)
        CHECK_MSG(q.next[j] == ml_lift_low_length(n, j - 1) / 2, "level %u: %u high coefficients asked for", j, q.next[j]);
    /* per level: the 2P even samples a prediction reads, the high ones near them and
     * the low ones awaited (a few each); the bound does not grow with n (keeping
     * P + 1 even samples behind the output instead of P - 1 breaks it) */
    CHECK_MSG(most <= levels * (2 * P + 4) + 2, "on-demand inverse held %u frames (filter %d levels %u n %u)",
              most, fi, levels, n);
    ml_lift_inv_free(&iv);
}

int main(void)
{
    ml_allocator a = ml_allocator_resolve(NULL);
    uint64_t rng = 12345;
    int fi;
    for (fi = 0; fi < 4; fi++) {
        const ml_filter_info *f = ml_filter_get((ml_filter)fi);
        uint32_t levels, n;
        for (levels = 0; levels <= ML_MAX_LEVELS; levels++) {
            for (n = 1; n <= MAXN; n++) {
                ml_lift_fwd fw;
                ml_lift_inv iv;
                uint32_t c, t, j, k, g, gop = 1u << levels, ngop = (n + gop - 1) / gop;
                int mismatch = 0;
                fill(&rng, n, (n & 1) != 0);
                /* reference round trip */
                for (c = 0; c < W; c++) {
                    ml_lift_forward_reference(f, levels, sig[c], n, ref[c], scratch);
                    ml_lift_inverse_reference(f, levels, ref[c], n, back[c], scratch);
                    CHECK_MSG(memcmp(back[c], sig[c], n * sizeof(int32_t)) == 0,
                              "reference PR filter %d levels %u n %u", fi, levels, n);
                }
                /* streaming forward, one frame (all channels) at a time */
                CHECK(ml_lift_fwd_init(&fw, &a, f, levels, W));
                for (t = 0; t < n; t++) {
                    int32_t fr[W];
                    for (c = 0; c < W; c++) fr[c] = sig[c][t];
                    CHECK(ml_lift_fwd_push(&fw, fr));
                }
                CHECK(ml_lift_fwd_end(&fw));
                CHECK(ml_lift_fwd_low_count(&fw) == ml_lift_low_length(n, levels));
                for (k = 0; k < ml_lift_fwd_low_count(&fw); k++)
                    for (c = 0; c < W; c++)
                        if (ml_frame_ring_at(&fw.low, k)[c] != ref[c][k]) mismatch = 1;
                for (j = 1; j <= levels; j++) {
                    uint32_t nd = ml_lift_low_length(n, j - 1) / 2;
                    CHECK(ml_lift_fwd_high_count(&fw, j) == nd);
                    for (k = 0; k < nd && k < ml_lift_fwd_high_count(&fw, j); k++)
                        for (c = 0; c < W; c++)
                            if (ml_frame_ring_at(&fw.stage[j - 1].high, k)[c] != ref[c][high_pos(n, j, k)]) mismatch = 1;
                }
                CHECK_MSG(!mismatch, "streaming forward != reference: filter %d levels %u n %u", fi, levels, n);

                /* streaming inverse fed GOP by GOP, end announced with the last GOP */
                CHECK(ml_lift_inv_init(&iv, &a, f, levels, W, 4096));
                mismatch = 0;
                for (g = 0; g < ngop; g++) {
                    int32_t *slot = ml_lift_inv_low_slot(&iv);
                    for (c = 0; c < W; c++) slot[c] = ref[c][g];
                    for (j = levels; j >= 1; j--) {
                        uint32_t per = gop >> j, nd = ml_lift_low_length(n, j - 1) / 2;
                        for (k = g * per; k < (g + 1) * per && k < nd; k++) {
                            slot = ml_lift_inv_high_slot(&iv, j);
                            for (c = 0; c < W; c++) slot[c] = ref[c][high_pos(n, j, k)];
                        }
                    }
                    if (g + 1 == ngop) ml_lift_inv_end(&iv, n);
                    CHECK(ml_lift_inv_run(&iv, 4096));
                }
                CHECK_MSG(iv.out.end == n, "inverse produced %u of %u frames (filter %d levels %u)",
                          iv.out.end, n, fi, levels);
                for (t = 0; t < iv.out.end && t < n; t++)
                    for (c = 0; c < W; c++)
                        if (ml_frame_ring_at(&iv.out, t)[c] != sig[c][t]) mismatch = 1;
                CHECK_MSG(!mismatch, "streaming inverse wrong: filter %d levels %u n %u", fi, levels, n);
                ml_lift_inv_free(&iv);
                ml_lift_fwd_free(&fw);
                inverse_on_demand(&a, f, fi, levels, n);
            }
        }
    }
    {
        /* deferring past the window limit fails and changes nothing */
        ml_lift_inv iv;
        deferred q;
        uint32_t count[ML_MAX_LEVELS + 1] = { 0, 5, 3 };
        memset(&q, 0, sizeof(q));
        CHECK(ml_lift_inv_init(&iv, &a, ml_filter_get(ML_FILTER_4_2), 2, W, 8));
        CHECK(!ml_lift_inv_defer_high(&iv, count));   /* no fill function */
        ml_lift_inv_set_fill(&iv, fill_from_ref, &q);
        CHECK(ml_lift_inv_defer_high(&iv, count));
        CHECK(!ml_lift_inv_defer_high(&iv, count));   /* level 1: 10 > 8 */
        CHECK(iv.stage[0].high_end == 5 && iv.stage[1].high_end == 3);
        count[1] = 3;
        CHECK(ml_lift_inv_defer_high(&iv, count));    /* 8 and 6 */
        CHECK(iv.stage[0].high_end == 8 && iv.stage[1].high_end == 6);
        ml_lift_inv_free(&iv);
    }
    /* reflection */
    CHECK(ml_reflect(-1, 5) == 1 && ml_reflect(5, 5) == 3 && ml_reflect(-7, 2) == 1 && ml_reflect(9, 1) == 0);
    CHECK(ml_floor_shift(-1, 1) == -1 && ml_floor_shift(-2, 1) == -1 && ml_floor_shift(3, 1) == 1);
    TEST_MAIN_END("test_lifting");
}
