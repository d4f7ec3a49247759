#include "coef_store.h"

#include <string.h>

/* Dequantization in 32-bit unsigned arithmetic (exact: the magnitudes stay below
 * 2^30): blocks of 16 vertices with the per-axis constants laid out as the data
 * are, so the loop has a fixed trip count and vectorises (at -O2 too: GCC's cheap
 * cost model takes only such loops, and only without possible aliasing, hence
 * restrict and a separate in-place form). One body for every source width (the
 * values are the same whatever width held them). */
#define DEQ_BLOCK 48   /* values: 16 vertices */
#define DEQ_ONE(src, dst, j, k)                                                    \
    do {                                                                           \
        const uint32_t u = (uint32_t)(int32_t)(src)[j];                            \
        const uint32_t neg = u >> 31, m = neg ? 0u - u : u;                        \
        const int32_t r = (int32_t)(m * st[k] + of[k]);                            \
        (dst)[j] = u == 0 ? 0 : (neg ? -r : r);                                    \
    } while (0)
#define DEQ_LOOP(src, dst)                                                                          \
    do {                                                                                            \
        uint32_t st[DEQ_BLOCK], of[DEQ_BLOCK];                                                      \
        size_t i, b = 0;                                                                            \
        for (i = 0; i < DEQ_BLOCK; i++) { st[i] = step[i % 3]; of[i] = off[i % 3]; }                 \
        for (; b + DEQ_BLOCK <= n; b += DEQ_BLOCK)                                                  \
            for (i = 0; i < DEQ_BLOCK; i++) DEQ_ONE(src + b, dst + b, i, i);                        \
        for (i = 0; b + i < n; i++) DEQ_ONE(src + b, dst + b, i, i);                                \
    } while (0)
#define DEQ_FROM(name, type)                                                                        \
    static void name(const type *restrict src, int32_t *restrict dst, size_t n,                     \
                     const uint32_t step[3], const uint32_t off[3])                                 \
    {                                                                                               \
        DEQ_LOOP(src, dst);                                                                         \
    }
DEQ_FROM(deq_from_i8, int8_t)
DEQ_FROM(deq_from_i16, int16_t)
DEQ_FROM(deq_from_i32, int32_t)

void ml_dequantize3(int32_t *x, size_t n, const uint32_t step[3], const uint32_t off[3])
{
    DEQ_LOOP(x, x);
}

/* The largest magnitude's bits (|q| < 2^30 for every value), in blocks of a fixed
 * length so the loop vectorises. */
#define PACK_BLOCK 64
static uint32_t magnitude_bits(const int32_t *q, size_t n)
{
    uint32_t top = 0;
    size_t i, b = 0;
    for (; b + PACK_BLOCK <= n; b += PACK_BLOCK)
        for (i = 0; i < PACK_BLOCK; i++) {
            const uint32_t u = (uint32_t)q[b + i], sgn = 0u - (u >> 31);
            top |= (u ^ sgn) - sgn;
        }
    for (; b < n; b++) {
        const uint32_t u = (uint32_t)q[b], sgn = 0u - (u >> 31);
        top |= (u ^ sgn) - sgn;
    }
    return top;
}

#define NARROW_TO(name, type)                                                                       \
    static void name(const int32_t *restrict q, type *restrict d, size_t n)                         \
    {                                                                                               \
        size_t i, b = 0;                                                                            \
        for (; b + PACK_BLOCK <= n; b += PACK_BLOCK)                                                \
            for (i = 0; i < PACK_BLOCK; i++) d[b + i] = (type)q[b + i];                             \
        for (; b < n; b++) d[b] = (type)q[b];                                                       \
    }
NARROW_TO(narrow_to_i8, int8_t)
NARROW_TO(narrow_to_i16, int16_t)

void ml_coef_store_init(ml_coef_store *s, const ml_allocator *a, size_t count)
{
    s->allocator = a;
    s->count = count;
    s->free_list = NULL;
}

void ml_coef_store_free(ml_coef_store *s)
{
    while (s->free_list) {
        ml_coef_frame *f = s->free_list;
        s->free_list = f->next;
        ml_free(s->allocator, f);
    }
}

/* The struct rounded up to 16 bytes, then the data. */
#define FRAME_HEAD ((sizeof(ml_coef_frame) + 15u) & ~(size_t)15u)

static ml_coef_frame *frame_get(ml_coef_store *s, size_t bytes)
{
    ml_coef_frame **p, **best = NULL, *f;
    /* the smallest free frame that fits (an all-zero frame takes the smallest, not
     * one a later frame of values would need); nearly every frame of a stream takes
     * the same width, so an exact fit ends the search early */
    for (p = &s->free_list; *p; p = &(*p)->next)
        if ((*p)->capacity >= bytes && (!best || (*p)->capacity < (*best)->capacity)) {
            best = p;
            if ((*p)->capacity == bytes) break;
        }
    if (best) {
        f = *best;
        *best = f->next;
        return f;
    }
    if (bytes > (size_t)-1 - FRAME_HEAD) return NULL;
    f = (ml_coef_frame *)ml_alloc_array(s->allocator, 1, FRAME_HEAD + bytes);
    if (!f) return NULL;
    f->capacity = bytes;
    f->data = (unsigned char *)f + FRAME_HEAD;
    return f;
}

ml_coef_frame *ml_coef_pack(ml_coef_store *s, const int32_t *q, const uint32_t step[3], const uint32_t offset[3])
{
    const size_t n = s->count;
    unsigned bytes = 0;
    ml_coef_frame *f;
    size_t i;
    if (q) {
        const uint32_t top = magnitude_bits(q, n);
        bytes = top == 0 ? 0 : top < 128 ? 1 : top < 32768 ? 2 : 4;
    }
    f = frame_get(s, bytes * n);
    if (!f) return NULL;
    f->next = NULL;
    f->bytes = bytes;
    for (i = 0; i < 3; i++) { f->step[i] = step[i]; f->offset[i] = offset[i]; }
    if (bytes == 1) {
        narrow_to_i8(q, (int8_t *)f->data, n);
    } else if (bytes == 2) {
        narrow_to_i16(q, (int16_t *)f->data, n);
    } else if (bytes == 4) {
        memcpy(f->data, q, n * sizeof(int32_t));
    }
    return f;
}

void ml_coef_unpack(const ml_coef_store *s, const ml_coef_frame *f, int32_t *out)
{
    const size_t n = s->count;
    switch (f->bytes) {
    case 1: deq_from_i8((const int8_t *)f->data, out, n, f->step, f->offset); break;
    case 2: deq_from_i16((const int16_t *)f->data, out, n, f->step, f->offset); break;
    case 4: deq_from_i32((const int32_t *)f->data, out, n, f->step, f->offset); break;
    default: memset(out, 0, n * sizeof(int32_t)); break;
    }
}

void ml_coef_release(ml_coef_store *s, ml_coef_frame *f)
{
    f->next = s->free_list;
    s->free_list = f;
}

void ml_coef_queue_push(ml_coef_queue *q, ml_coef_frame *f)
{
    f->next = NULL;
    if (q->tail) q->tail->next = f; else q->head = f;
    q->tail = f;
    q->length++;
}

ml_coef_frame *ml_coef_queue_pop(ml_coef_queue *q)
{
    ml_coef_frame *f = q->head;
    if (!f) return NULL;
    q->head = f->next;
    if (!q->head) q->tail = NULL;
    q->length--;
    return f;
}

void ml_coef_queue_clear(ml_coef_queue *q, ml_coef_store *s)
{
    ml_coef_frame *f;
    while ((f = ml_coef_queue_pop(q)) != NULL) ml_coef_release(s, f);
}
