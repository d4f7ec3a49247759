/* Quantized coefficient frames held compactly until the inverse transform needs
 * them. The decoder decodes a whole GOP when its chunk arrives (a GOP that fails
 * part way must contribute nothing: spec/format.md section 13), but the streaming
 * inverse lifting takes a GOP's finer high bands only frames later, after the next
 * two GOPs' low bands: held as dequantized int32 frames they were 56 of the 80
 * frames samba's decoder held. Held here as their quantized values in the fewest
 * bytes that fit (nothing for an all-zero frame), they are dequantized into a
 * frame of the transform when it asks for them; the values are the same.
 *
 * A frame is xyz interleaved, 3 values a vertex; each axis has its own step and
 * reconstruction offset (quantizer.h). */
#ifndef ML_COEF_STORE_H
#define ML_COEF_STORE_H

#include <stddef.h>
#include <stdint.h>
#include "memory.h"

typedef struct ml_coef_frame {
    struct ml_coef_frame *next;   /* the queue's or the free list's link */
    size_t capacity;              /* bytes of data */
    uint32_t step[3], offset[3];
    unsigned bytes;               /* per value: 0 (all zero), 1, 2 or 4 */
    void *data;                   /* right after the struct, in the same block */
} ml_coef_frame;

/* Frames of `count` values each, allocated from `allocator` and recycled: a frame
 * given back is reused by a later pack that fits it. */
typedef struct ml_coef_store {
    const ml_allocator *allocator;
    size_t count;
    ml_coef_frame *free_list;
} ml_coef_store;

/* A first-in first-out queue of packed frames. */
typedef struct ml_coef_queue {
    ml_coef_frame *head, *tail;
    uint32_t length;
} ml_coef_queue;

void ml_coef_store_init(ml_coef_store *s, const ml_allocator *a, size_t count);
/* Frees the frames given back; every packed frame must have been given back. */
void ml_coef_store_free(ml_coef_store *s);

/* Packs the quantized frame q (count values; NULL: all zero) with its per-axis
 * steps and offsets. |q| must not exceed ml_dequant_limit for its axis. NULL when
 * out of memory. */
ml_coef_frame *ml_coef_pack(ml_coef_store *s, const int32_t *q, const uint32_t step[3], const uint32_t offset[3]);
/* Writes the frame's dequantized values (count int32). */
void ml_coef_unpack(const ml_coef_store *s, const ml_coef_frame *f, int32_t *out);
/* Gives a packed frame back for reuse. */
void ml_coef_release(ml_coef_store *s, ml_coef_frame *f);

void ml_coef_queue_push(ml_coef_queue *q, ml_coef_frame *f);
/* The oldest frame, taken off the queue; NULL when empty. */
ml_coef_frame *ml_coef_queue_pop(ml_coef_queue *q);
/* Gives every queued frame back to s. */
void ml_coef_queue_clear(ml_coef_queue *q, ml_coef_store *s);

/* Dequantizes a frame of quantized values in place (n values, xyz interleaved):
 * x = 0 for q = 0, else sign(q) * (|q| * step + offset), per axis. */
void ml_dequantize3(int32_t *x, size_t n, const uint32_t step[3], const uint32_t offset[3]);

#endif
