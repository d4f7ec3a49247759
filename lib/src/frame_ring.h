/* A window of frames (each `width` int32 values) addressed by absolute index.
 * The lifting stages and the GOP assembly keep only the frames the transform still
 * needs; old ones are dropped, so memory follows the transform's window, never the
 * stream length. Capacity grows by doubling up to max_frames; each frame is a block
 * of its own, so growing copies no frame (a copy into new memory was 7% of a short
 * stream's decode) and the old frames are reused. */
#ifndef ML_FRAME_RING_H
#define ML_FRAME_RING_H

#include <stddef.h>
#include <stdint.h>
#include "memory.h"

typedef struct ml_frame_ring {
    int32_t **slot;      /* capacity frames, each its own block: growing moves
                          * pointers, never frames */
    size_t width;        /* int32 values per frame */
    uint32_t capacity;   /* frames allocated (a power of two) */
    uint32_t max_frames; /* growth limit */
    uint32_t begin;      /* oldest index held */
    uint32_t end;        /* one past the newest index held */
    const ml_allocator *allocator;
} ml_frame_ring;

void ml_frame_ring_init(ml_frame_ring *r, const ml_allocator *a, size_t width, uint32_t max_frames);
void ml_frame_ring_free(ml_frame_ring *r);
/* Forgets every frame and restarts indexing at `start`. Keeps the allocation. */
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
/* Drops frames with index below `index`. */
void ml_frame_ring_drop_below(ml_frame_ring *r, uint32_t index);
/* Bytes currently allocated. */
size_t ml_frame_ring_bytes(const ml_frame_ring *r);

#endif
