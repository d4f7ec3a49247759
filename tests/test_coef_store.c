/* coef_store: a packed frame unpacks to ml_dequantize of each value, whatever width
 * held it (all zero, 8, 16 or 32 bits; magnitudes at each width's edges and up to
 * the dequantization limit), frame lengths around the kernels' block; frames given
 * back are reused, a frame of values never takes a zero frame's smaller block, the
 * queue keeps its order, and the allocator sees every block freed. */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "coef_store.h"
#include "quantizer.h"

typedef struct counter { long live; } counter;
static void *count_alloc(void *user, size_t n) { ((counter *)user)->live++; return malloc(n); }
static void count_free(void *user, void *p) { if (p) ((counter *)user)->live--; free(p); }

/* A frame of n values whose largest magnitude is `top` (at a random place), the
 * others random below it, a fraction of them zero. */
static void make_frame(uint64_t *rng, int32_t *q, size_t n, uint32_t top, const uint32_t lim[3])
{
    size_t i;
    for (i = 0; i < n; i++) {
        const uint32_t cap = top < lim[i % 3] ? top : lim[i % 3];
        const uint32_t m = test_rng_next(rng) % 3 == 0 ? 0 : (uint32_t)(test_rng_next(rng) % ((uint64_t)cap + 1));
        q[i] = test_rng_next(rng) & 1 ? -(int32_t)m : (int32_t)m;
    }
    if (n && top) {
        i = (size_t)(test_rng_next(rng) % n);
        q[i] = test_rng_next(rng) & 1 ? -(int32_t)(top < lim[i % 3] ? top : lim[i % 3])
                                      : (int32_t)(top < lim[i % 3] ? top : lim[i % 3]);
    }
}

int main(void)
{
    static const uint32_t tops[] = { 0, 1, 127, 128, 32767, 32768, 1u << 20, 1u << 30 };
    static const size_t lengths[] = { 3, 45, 48, 51, 63, 64, 66, 3 * 1001 };
    counter c = { 0 };
    ml_allocator a;
    uint64_t rng = 99;
    size_t li;
    a.alloc = count_alloc;
    a.free = count_free;
    a.user = &c;
    for (li = 0; li < sizeof(lengths) / sizeof(lengths[0]); li++) {
        const size_t n = lengths[li];
        int32_t *q = (int32_t *)malloc(n * sizeof(int32_t)), *out = (int32_t *)malloc(n * sizeof(int32_t));
        int32_t *copy = (int32_t *)malloc(n * sizeof(int32_t));
        ml_coef_store s;
        size_t ti, i;
        ml_coef_store_init(&s, &a, n);
        for (ti = 0; ti < sizeof(tops) / sizeof(tops[0]); ti++) {
            int rep;
            for (rep = 0; rep < 4; rep++) {
                uint32_t step[3], off[3], lim[3], ax;
                ml_coef_frame *f;
                int bad = 0;
                for (ax = 0; ax < 3; ax++) {
                    step[ax] = rep == 0 ? 1 : 1 + (uint32_t)(test_rng_next(&rng) % (tops[ti] > 4096 ? 3 : 5000));
                    off[ax] = step[ax] == 1 ? 0 : ml_dequant_offset(step[ax], (uint32_t)(test_rng_next(&rng) % 16));
                    lim[ax] = ml_dequant_limit(step[ax], off[ax]);
                }
                make_frame(&rng, q, n, tops[ti], lim);
                memcpy(copy, q, n * sizeof(int32_t));
                f = ml_coef_pack(&s, q, step, off);
                CHECK(f != NULL);
                if (!f) continue;
                CHECK_MSG(memcmp(copy, q, n * sizeof(int32_t)) == 0, "pack changed its input");
                {
                    uint32_t top = 0;
                    for (i = 0; i < n; i++) {
                        const uint32_t m = q[i] < 0 ? 0u - (uint32_t)q[i] : (uint32_t)q[i];
                        if (m > top) top = m;
                    }
                    CHECK_MSG(f->bytes == (top == 0 ? 0u : top < 128 ? 1u : top < 32768 ? 2u : 4u),
                              "top %u held in %u bytes", top, f->bytes);
                }
                memset(out, 0x5a, n * sizeof(int32_t));
                ml_coef_unpack(&s, f, out);
                for (i = 0; i < n; i++)
                    if (out[i] != ml_dequantize(q[i], step[i % 3], off[i % 3])) bad = 1;
                CHECK_MSG(!bad, "unpack differs from ml_dequantize (n %zu top %u)", n, tops[ti]);
                /* the in-place form gives the same */
                ml_dequantize3(copy, n, step, off);
                CHECK(memcmp(copy, out, n * sizeof(int32_t)) == 0);
                ml_coef_release(&s, f);
            }
        }
        {
            /* reuse: after a zero frame and an 8-bit one are given back, an 8-bit
             * frame takes the 8-bit block, not the zero frame's empty one, and a
             * zero frame the empty one */
            const uint32_t step[3] = { 3, 3, 3 }, off[3] = { 1, 1, 1 }, lim[3] = { 100, 100, 100 };
            ml_coef_frame *z, *b8, *again, *zagain;
            long before;
            ml_coef_store_free(&s);
            ml_coef_store_init(&s, &a, n);
            z = ml_coef_pack(&s, NULL, step, off);
            make_frame(&rng, q, n, 100, lim);
            b8 = ml_coef_pack(&s, q, step, off);
            CHECK(z && b8 && z->bytes == 0 && b8->bytes == 1);
            ml_coef_release(&s, b8);
            ml_coef_release(&s, z);
            before = c.live;
            again = ml_coef_pack(&s, q, step, off);
            zagain = ml_coef_pack(&s, NULL, step, off);
            CHECK_MSG(again == b8 && zagain == z && c.live == before, "blocks not reused as they fit");
            ml_coef_unpack(&s, zagain, out);
            for (i = 0; i < n; i++) CHECK(out[i] == 0);
            ml_coef_release(&s, again);
            ml_coef_release(&s, zagain);
        }
        {
            /* the queue: first in, first out; cleared back into the store */
            ml_coef_queue qu = { NULL, NULL, 0 };
            ml_coef_frame *fr[5];
            const uint32_t step[3] = { 1, 1, 1 }, off[3] = { 0, 0, 0 };
            int k;
            for (k = 0; k < 5; k++) {
                for (i = 0; i < n; i++) q[i] = k;
                fr[k] = ml_coef_pack(&s, q, step, off);
                CHECK(fr[k] != NULL);
                if (fr[k]) ml_coef_queue_push(&qu, fr[k]);
            }
            CHECK(qu.length == 5);
            for (k = 0; k < 3; k++) {
                ml_coef_frame *f = ml_coef_queue_pop(&qu);
                CHECK(f == fr[k]);
                if (f) {
                    ml_coef_unpack(&s, f, out);
                    CHECK(out[0] == k && out[n - 1] == k);
                    ml_coef_release(&s, f);
                }
            }
            ml_coef_queue_clear(&qu, &s);
            CHECK(qu.length == 0 && qu.head == NULL && ml_coef_queue_pop(&qu) == NULL);
        }
        ml_coef_store_free(&s);
        CHECK_MSG(c.live == 0, "%ld blocks not freed", c.live);
        free(q);
        free(out);
        free(copy);
    }
    TEST_MAIN_END("test_coef_store");
}
