/* A window of frames (each `width` int32 values) addressed by absolute index.
 * The lifting stages and the GOP assembly keep only the frames the transform still
 * needs; old ones are dropped, so memory follows the transform's window, never the
 * stream length. Capacity grows by doubling up to max_frames; each frame is a block
 * of its own, so growing copies no frame (a copy into new memory was 7% of a short
 * stream's decode) and the old frames are reused.
 *
 * Rings may share a pool of frames (ml_frame_pool): a dropped frame then goes back
 * to the pool for any ring of it to take, so the memory held is the most frames
 * the rings hold at once, not the sum of each ring's own peak rounded up to its
 * power-of-two capacity (the decoder's inverse transform once: 77 frames held at most
 * against 124 allocated on samba at 4 levels). */
#ifndef ML_FRAME_RING_H
#define ML_FRAME_RING_H

#include <stddef.h>
#include <stdint.h>
#include "memory.h"

/* Frames free for the rings that share the pool. free[] has room for every frame
 * the pool ever allocated, so giving one back cannot fail. */
typedef struct ml_frame_pool {
    int32_t **free;
    uint32_t free_count;
    uint32_t total;      /* frames allocated (held by rings or free) */
    uint32_t room;       /* entries of free[] */
    size_t width;
    const ml_allocator *allocator;
} ml_frame_pool;

void ml_frame_pool_init(ml_frame_pool *p, const ml_allocator *a, size_t width);
/* Frees the free frames; every ring of the pool must have been freed first. */
void ml_frame_pool_free(ml_frame_pool *p);
size_t ml_frame_pool_bytes(const ml_frame_pool *p);

typedef struct ml_frame_ring {
    int32_t **slot;      /* capacity places, each a frame block of its own or (with a
                          * pool, outside [begin, end)) NULL: growing moves pointers,
                          * never frames */
    size_t width;        /* int32 values per frame */
    uint32_t capacity;   /* frames allocated (a power of two) */
    uint32_t max_frames; /* growth limit */
    uint32_t begin;      /* oldest index held */
    uint32_t end;        /* one past the newest index held */
    const ml_allocator *allocator;
    ml_frame_pool *pool; /* NULL: the ring owns its frames */
} ml_frame_ring;

void ml_frame_ring_init(ml_frame_ring *r, const ml_allocator *a, size_t width, uint32_t max_frames);
/* As ml_frame_ring_init, the frames taken from and given back to pool (whose width
 * must be width). */
void ml_frame_ring_init_pooled(ml_frame_ring *r, ml_frame_pool *pool, uint32_t max_frames);
void ml_frame_ring_free(ml_frame_ring *r);
/* Forgets every frame and restarts indexing at `start`. Keeps the allocation (with
 * a pool: gives the frames back to it). */
void ml_frame_ring_reset(ml_frame_ring *r, uint32_t start);
/* Appends frame index r->end and returns its storage (uninitialised), or NULL when
 * memory runs out or max_frames would be exceeded. */
int32_t *ml_frame_ring_append(ml_frame_ring *r);
/* Makes room for `extra` appends without allocation, so they cannot fail for
 * memory. (A frame's storage never moves while it is held, even when the ring
 * grows.) Returns 0 on failure or beyond max_frames. */
int ml_frame_ring_reserve(ml_frame_ring *r, uint32_t extra);
/* Frame `index`, which must lie in [begin, end). */
static inline int32_t *ml_frame_ring_at(const ml_frame_ring *r, uint32_t index)
{
    return r->slot[index & (r->capacity - 1)];
}
static inline int ml_frame_ring_has(const ml_frame_ring *r, uint32_t index)
{
    return index >= r->begin && index < r->end;
}
/* Drops frames with index below `index` (with a pool: gives them back). */
void ml_frame_ring_drop_below(ml_frame_ring *r, uint32_t index);
/* Bytes currently allocated (with a pool: of the places only; the frames are the
 * pool's). */
size_t ml_frame_ring_bytes(const ml_frame_ring *r);

#endif
