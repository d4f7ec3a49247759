#include "frame_ring.h"

#include <string.h>

/* ------------------------------------------------------------------ pool */

void ml_frame_pool_init(ml_frame_pool *p, const ml_allocator *a, size_t width)
{
    p->free = NULL;
    p->free_count = p->total = p->room = 0;
    p->width = width;
    p->allocator = a;
}

void ml_frame_pool_free(ml_frame_pool *p)
{
    uint32_t i;
    for (i = 0; i < p->free_count; i++) ml_free(p->allocator, p->free[i]);
    ml_free(p->allocator, p->free);
    p->free = NULL;
    p->free_count = p->total = p->room = 0;
}

size_t ml_frame_pool_bytes(const ml_frame_pool *p)
{
    return (size_t)p->total * p->width * sizeof(int32_t) + (size_t)p->room * sizeof(int32_t *);
}

/* A free frame, or a new one (free[] first grows to hold it once it comes back). */
static int32_t *pool_take(ml_frame_pool *p)
{
    int32_t *f;
    if (p->free_count) return p->free[--p->free_count];
    if (p->total == p->room) {
        const uint32_t room = p->room ? 2 * p->room : 16;
        int32_t **n;
        if (room < p->room) return NULL;
        n = (int32_t **)ml_alloc_array(p->allocator, room, sizeof(int32_t *));
        if (!n) return NULL;
        if (p->free_count) memcpy(n, p->free, p->free_count * sizeof(int32_t *));
        ml_free(p->allocator, p->free);
        p->free = n;
        p->room = room;
    }
    if (!(f = (int32_t *)ml_alloc_array(p->allocator, p->width, sizeof(int32_t)))) return NULL;
    p->total++;
    return f;
}

static void pool_give(ml_frame_pool *p, int32_t *f)
{
    if (f) p->free[p->free_count++] = f;   /* room >= total: never full */
}

/* ------------------------------------------------------------------ ring */

void ml_frame_ring_init(ml_frame_ring *r, const ml_allocator *a, size_t width, uint32_t max_frames)
{
    r->slot = NULL;
    r->width = width;
    r->capacity = 0;
    r->max_frames = max_frames;
    r->begin = r->end = 0;
    r->allocator = a;
    r->pool = NULL;
}

void ml_frame_ring_init_pooled(ml_frame_ring *r, ml_frame_pool *pool, uint32_t max_frames)
{
    ml_frame_ring_init(r, pool->allocator, pool->width, max_frames);
    r->pool = pool;
}

static void free_frames(const ml_allocator *a, int32_t **slot, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++) ml_free(a, slot[i]);
}

/* With a pool: every frame of the ring back to it. */
static void give_all(ml_frame_ring *r)
{
    uint32_t i;
    for (i = 0; i < r->capacity; i++) {
        pool_give(r->pool, r->slot[i]);
        r->slot[i] = NULL;
    }
}

void ml_frame_ring_free(ml_frame_ring *r)
{
    if (r->slot) {
        if (r->pool) give_all(r);
        else free_frames(r->allocator, r->slot, r->capacity);
    }
    ml_free(r->allocator, r->slot);
    r->slot = NULL;
    r->capacity = 0;
}

void ml_frame_ring_reset(ml_frame_ring *r, uint32_t start)
{
    if (r->pool && r->slot) give_all(r);
    r->begin = r->end = start;
}

/* Doubles the capacity of a pooled ring: the held frames keep their storage at
 * their new places, the others go back to the pool. */
static int grow_pooled(ml_frame_ring *r)
{
    const uint32_t cap = r->capacity ? r->capacity * 2 : 4;
    uint32_t i;
    int32_t **p;
    if (cap > r->max_frames * 2u + 4u || cap < r->capacity) return 0;
    p = (int32_t **)ml_alloc_zeroed(r->allocator, cap, sizeof(int32_t *));
    if (!p) return 0;
    for (i = r->begin; i != r->end; i++) {
        int32_t **old = &r->slot[i & (r->capacity - 1)];
        p[i & (cap - 1)] = *old;
        *old = NULL;
    }
    if (r->slot) give_all(r);
    ml_free(r->allocator, r->slot);
    r->slot = p;
    r->capacity = cap;
    return 1;
}

/* Doubles the capacity: the held frames keep their storage at their new places,
 * the other old frames and cap - capacity new ones fill the remaining places. */
static int grow(ml_frame_ring *r)
{
    const uint32_t cap = r->capacity ? r->capacity * 2 : 4;
    uint32_t i, reuse = 0;
    int32_t **p, **fresh;
    if (r->pool) return grow_pooled(r);
    if (cap > r->max_frames * 2u + 4u || cap < r->capacity) return 0;
    p = (int32_t **)ml_alloc_array(r->allocator, cap, sizeof(int32_t *));
    if (!p) return 0;
    /* the new frames first, so a failure leaves the ring as it was */
    fresh = p + r->capacity;
    for (i = 0; i < cap - r->capacity; i++) {
        if (!(fresh[i] = (int32_t *)ml_alloc_array(r->allocator, r->width, sizeof(int32_t)))) {
            free_frames(r->allocator, fresh, i);
            ml_free(r->allocator, p);
            return 0;
        }
    }
    {
        /* fresh[] moves to the places after the held frames; those hold the
         * old frames not in use, then the fresh ones */
        int32_t **spare = (int32_t **)ml_alloc_array(r->allocator, cap, sizeof(int32_t *));
        uint32_t nspare = 0;
        if (!spare) {
            free_frames(r->allocator, fresh, cap - r->capacity);
            ml_free(r->allocator, p);
            return 0;
        }
        for (i = 0; i < r->capacity; i++) {
            const uint32_t index = r->begin + ((i - r->begin) & (r->capacity - 1));  /* the index at place i */
            if (!(index - r->begin < r->end - r->begin)) spare[nspare++] = r->slot[i];
        }
        for (i = 0; i < cap - r->capacity; i++) spare[nspare++] = fresh[i];
        for (i = r->begin; i != r->end; i++) p[i & (cap - 1)] = r->slot[i & (r->capacity - 1)];
        for (i = r->end; i != r->begin + cap; i++) p[i & (cap - 1)] = spare[reuse++];
        ml_free(r->allocator, spare);
    }
    ml_free(r->allocator, r->slot);
    r->slot = p;
    r->capacity = cap;
    return 1;
}

int ml_frame_ring_reserve(ml_frame_ring *r, uint32_t extra)
{
    const uint32_t held = r->end - r->begin;
    uint32_t i;
    if (extra > r->max_frames || held > r->max_frames - extra) return 0;
    while (held + extra > r->capacity)
        if (!grow(r)) return 0;
    if (r->pool)
        /* the frames themselves now (a failure leaves the ones taken as spares) */
        for (i = r->end; i != r->end + extra; i++) {
            int32_t **s = &r->slot[i & (r->capacity - 1)];
            if (!*s && !(*s = pool_take(r->pool))) return 0;
        }
    return 1;
}

int32_t *ml_frame_ring_append(ml_frame_ring *r)
{
    int32_t **s;
    if (r->end - r->begin >= r->max_frames) return NULL;
    if (r->end - r->begin == r->capacity && !grow(r)) return NULL;
    s = &r->slot[r->end & (r->capacity - 1)];
    if (!*s && !(*s = pool_take(r->pool))) return NULL;   /* NULL places only with a pool */
    r->end++;
    return *s;
}

void ml_frame_ring_drop_below(ml_frame_ring *r, uint32_t index)
{
    if (index > r->end) index = r->end;
    if (r->pool)
        for (; r->begin < index; r->begin++) {
            int32_t **s = &r->slot[r->begin & (r->capacity - 1)];
            pool_give(r->pool, *s);
            *s = NULL;
        }
    if (index > r->begin) r->begin = index;
}

size_t ml_frame_ring_bytes(const ml_frame_ring *r)
{
    if (r->pool) return (size_t)r->capacity * sizeof(int32_t *);
    return (size_t)r->capacity * r->width * sizeof(int32_t);
}
