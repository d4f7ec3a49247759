#include "frame_ring.h"

#include <string.h>

void ml_frame_ring_init(ml_frame_ring *r, const ml_allocator *a, size_t width, uint32_t max_frames)
{
    r->data = NULL;
    r->width = width;
    r->capacity = 0;
    r->max_frames = max_frames;
    r->begin = r->end = 0;
    r->allocator = a;
}

void ml_frame_ring_free(ml_frame_ring *r)
{
    ml_free(r->allocator, r->data);
    r->data = NULL;
    r->capacity = 0;
}

void ml_frame_ring_reset(ml_frame_ring *r, uint32_t start)
{
    r->begin = r->end = start;
}

static int grow(ml_frame_ring *r)
{
    uint32_t cap = r->capacity ? r->capacity * 2 : 4;
    uint32_t i;
    int32_t *p;
    if (cap > r->max_frames * 2u + 4u || cap < r->capacity) return 0;
    if (r->width && cap > ((size_t)-1) / sizeof(int32_t) / r->width) return 0;   /* cap * width * 4 fits */
    p = (int32_t *)ml_alloc_array(r->allocator, (size_t)cap * r->width, sizeof(int32_t));
    if (!p) return 0;
    for (i = r->begin; i != r->end; i++)
        memcpy(p + (size_t)(i & (cap - 1)) * r->width, ml_frame_ring_at(r, i), r->width * sizeof(int32_t));
    ml_free(r->allocator, r->data);
    r->data = p;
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
