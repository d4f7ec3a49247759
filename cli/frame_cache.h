/* The frames of one input kept in memory between the passes of an encode. The
 * default encode of a file reads its input several times (the bounds, each mode's
 * analysis and encode: seven reads for `--kg-error` in the auto mode); for a folder
 * of OBJ files each read parses every number again, which was 40% of such an
 * encode. The first complete read fills the cache, the later reads take the frames
 * from it. The cache holds at most `budget` bytes of frames: a larger input is
 * read again from its files as before. */
#ifndef FRAME_CACHE_H
#define FRAME_CACHE_H

#include <stddef.h>
#include <stdint.h>

typedef struct frame_cache frame_cache;

/* A cache of at most budget bytes; NULL when out of memory (the caller goes on
 * without one). */
frame_cache *frame_cache_create(size_t budget);
void frame_cache_free(frame_cache *c);

/* Frame i (3 * vertex_count floats) of the input named input, if the cache holds
 * it: 1 and xyz filled, else 0. */
int frame_cache_get(const frame_cache *c, const char *input, uint32_t vertex_count, uint32_t i, float *xyz);

/* Offers frame i of input just read: kept when it is the next frame the cache
 * lacks for that input and within the budget (the first input offered is the one
 * the cache serves; another one is ignored); a frame over the budget stops the
 * cache from taking more. */
void frame_cache_put(frame_cache *c, const char *input, uint32_t vertex_count, uint32_t i, const float *xyz);

#endif
