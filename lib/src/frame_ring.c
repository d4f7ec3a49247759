#include "frame_ring.h"

#include <string.h>

void ml_frame_ring_init(ml_frame_ring *r, const ml_allocator *a, size_t width, uint32_t max_frames)
{
    r->slot = NULL;
    r->width = width;
    r->capacity = 0;
    r->max_frames = max_frames;
    r->begin = r->end = 0;
    r->allocator = a;
}

static void free_frames(const ml_allocator *a, int32_t **slot, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++) ml_free(a, slot[i]);
}

void ml_frame_ring_free(ml_frame_ring *r)
{
    if (r->slot) free_frames(r->allocator, r->slot, r->capacity);
    ml_free(r->allocator, r->slot);
    r->slot = NULL;
    r->capacity = 0;
}

void ml_frame_ring_reset(ml_frame_ring *r, uint32_t start)
{
    r->begin = r->end = start;
}

/* Doubles the capacity: the held frames keep their storage at their new places,
 * the other old frames and cap - capacity new ones fill the remaining places. */
static int grow(ml_frame_ring *r)
{
    const uint32_t cap = r->capacity ? r->capacity * 2 : 4;
    uint32_t i, reuse = 0;
    int32_t **p, **fresh;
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
    if (extra > r->max_frames || held > r->max_frames - extra) return 0;
    while (held + extra > r->capacity)
        if (!grow(r)) return 0;
    return 1;
}

int32_t *ml_frame_ring_append(ml_frame_ring *r)
{
    if (r->end - r->begin >= r->max_frames) return NULL;
    if (r->end - r->begin == r->capacity && !grow(r)) return NULL;
    return ml_frame_ring_at(r, r->end++);
}

void ml_frame_ring_drop_below(ml_frame_ring *r, uint32_t index)
{
    if (index > r->end) index = r->end;
    if (index > r->begin) r->begin = index;
}

size_t ml_frame_ring_bytes(const ml_frame_ring *r)
{
    return (size_t)r->capacity * r->width * sizeof(int32_t);
}
