/* Frame rings with and without a shared pool: frames keep their contents while
 * held (through growth, drops and resets of other rings), a dropped frame is
 * taken again by any ring of its pool instead of a new allocation, reserve makes
 * the reserved appends independent of the allocator, and the pool's accounting
 * (allocated = held + spare + free) holds after every operation of a random run
 * checked against a model of the ring contents. */
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "frame_ring.h"
#include "memory.h"

#define W 5
#define RINGS 3
#define MAXI 4096

/* An allocator that counts live blocks and can be told to fail. */
typedef struct hooks { long live, allocs; int fail; } hooks;
static void *h_alloc(void *u, size_t n)
{
    hooks *h = (hooks *)u;
    if (h->fail) return NULL;
    h->live++;
    h->allocs++;
    return malloc(n);
}
static void h_free(void *u, void *p)
{
    hooks *h = (hooks *)u;
    if (p) h->live--;
    free(p);
}

static void stamp(int32_t *f, uint32_t ring, uint32_t index)
{
    uint32_t i;
    for (i = 0; i < W; i++) f[i] = (int32_t)(ring * 1000003u + index * 7u + i);
}
static int stamped(const int32_t *f, uint32_t ring, uint32_t index)
{
    uint32_t i;
    for (i = 0; i < W; i++)
        if (f[i] != (int32_t)(ring * 1000003u + index * 7u + i)) return 0;
    return 1;
}

/* frames outside [begin, end) that a pooled ring still holds as spares */
static uint32_t spares(const ml_frame_ring *r)
{
    uint32_t i, n = 0;
    for (i = 0; i < r->capacity; i++) n += r->slot[i] != NULL;
    return n - (r->end - r->begin);
}

static void test_reuse(const ml_allocator *a, hooks *h)
{
    ml_frame_pool pool;
    ml_frame_ring x, y;
    int32_t *got[3];
    uint32_t i;
    ml_frame_pool_init(&pool, a, W);
    ml_frame_ring_init_pooled(&x, &pool, 64);
    ml_frame_ring_init_pooled(&y, &pool, 64);
    for (i = 0; i < 3; i++) {
        got[i] = ml_frame_ring_append(&x);
        CHECK(got[i] != NULL);
    }
    CHECK(pool.total == 3);
    ml_frame_ring_drop_below(&x, 3);
    CHECK(pool.free_count == 3);
    for (i = 0; i < 3; i++) {
        int32_t *f = ml_frame_ring_append(&y);
        /* one of x's frames, not a new one */
        CHECK(f == got[0] || f == got[1] || f == got[2]);
    }
    CHECK(pool.total == 3 && pool.free_count == 0);
    /* a reset gives a ring's frames back */
    ml_frame_ring_reset(&y, 10);
    CHECK(pool.free_count == 3 && y.begin == 10 && y.end == 10);
    /* reserved appends do not need the allocator */
    CHECK(ml_frame_ring_reserve(&x, 6));
    h->fail = 1;
    for (i = 0; i < 6; i++) CHECK(ml_frame_ring_append(&x) != NULL);
    /* the next one does, and fails cleanly */
    CHECK(ml_frame_ring_append(&x) == NULL);
    CHECK(x.end - x.begin == 6);
    CHECK(!ml_frame_ring_reserve(&y, 1) || y.end == 10);
    h->fail = 0;
    /* the window limit */
    {
        ml_frame_ring z;
        ml_frame_ring_init_pooled(&z, &pool, 2);
        CHECK(ml_frame_ring_append(&z) && ml_frame_ring_append(&z));
        CHECK(ml_frame_ring_append(&z) == NULL);
        CHECK(!ml_frame_ring_reserve(&z, 1));
        ml_frame_ring_free(&z);
    }
    ml_frame_ring_free(&x);
    ml_frame_ring_free(&y);
    CHECK(pool.free_count == pool.total);
    ml_frame_pool_free(&pool);
    CHECK(h->live == 0);
}

/* Random appends, drops, reserves, resets and abandoned reservations (the
 * decoder's forget_slots: end moved back) on RINGS rings of one pool, and the same
 * on private rings: every held frame keeps its stamp. */
static void test_random(const ml_allocator *a, hooks *h, int pooled, uint64_t seed)
{
    ml_frame_pool pool;
    ml_frame_ring r[RINGS];
    uint32_t step, k, peak_held = 0;
    ml_frame_pool_init(&pool, a, W);
    for (k = 0; k < RINGS; k++) {
        if (pooled) ml_frame_ring_init_pooled(&r[k], &pool, 40);
        else ml_frame_ring_init(&r[k], a, W, 40);
    }
    for (step = 0; step < 20000; step++) {
        const uint64_t x = test_rng_next(&seed);
        ml_frame_ring *q = &r[x % RINGS];
        const uint32_t ring = (uint32_t)(x % RINGS), op = (uint32_t)((x >> 8) % 100);
        uint32_t i, held = 0;
        if (op < 45) {
            int32_t *f = ml_frame_ring_append(q);
            if (f) stamp(f, ring, q->end - 1);
            CHECK(f != NULL || q->end - q->begin == 40);
        } else if (op < 85) {
            ml_frame_ring_drop_below(q, q->begin + (uint32_t)((x >> 16) % 6));
        } else if (op < 93) {
            const uint32_t n = (uint32_t)((x >> 16) % 9), end = q->end;
            if (ml_frame_ring_reserve(q, n)) {
                /* take some of them, then give them up as a failed GOP does */
                for (i = 0; i < n; i++) CHECK(ml_frame_ring_append(q) != NULL);
                if ((x >> 24) & 1) q->end = end;
                else for (i = end; i < q->end; i++) stamp(ml_frame_ring_at(q, i), ring, i);
            } else {
                CHECK(q->end - q->begin + n > 40);
            }
        } else if (op < 95) {
            ml_frame_ring_reset(q, (uint32_t)(x >> 32) % MAXI);
        }
        for (k = 0; k < RINGS; k++) {
            for (i = r[k].begin; i != r[k].end; i++) CHECK(stamped(ml_frame_ring_at(&r[k], i), k, i));
            held += r[k].end - r[k].begin;
        }
        if (held > peak_held) peak_held = held;
        if (pooled) {
            uint32_t spare = 0;
            for (k = 0; k < RINGS; k++) spare += spares(&r[k]);
            CHECK(pool.total == held + spare + pool.free_count);
        }
    }
    if (pooled) {
        /* reservations aside (at most 8 beyond a ring's frames), the pool holds no
         * more than the rings held at once */
        CHECK_MSG(pool.total <= peak_held + 8 * RINGS, "%u frames for a peak of %u", pool.total, peak_held);
    }
    for (k = 0; k < RINGS; k++) ml_frame_ring_free(&r[k]);
    ml_frame_pool_free(&pool);
    CHECK(h->live == 0);
}

int main(void)
{
    hooks h = { 0, 0, 0 };
    ml_allocator hook = { h_alloc, h_free, NULL };
    ml_allocator a;
    hook.user = &h;
    a = ml_allocator_resolve(&hook);
    test_reuse(&a, &h);
    test_random(&a, &h, 1, 0x9E3779B97F4A7C15ull);
    test_random(&a, &h, 0, 0x9E3779B97F4A7C15ull);
    test_random(&a, &h, 1, 12345);
    TEST_MAIN_END("test_frame_ring");
}
