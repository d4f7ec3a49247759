#include "frame_cache.h"
#include "cli_common.h"

#include <stdlib.h>
#include <string.h>

struct frame_cache {
    char *input;          /* the input served (NULL until the first frame offered) */
    uint32_t vertex_count;
    uint32_t frames;      /* frames 1 .. frames of the input are held (0 unused) */
    float *xyz;           /* frames * 3 * vertex_count, frame i at (i - 1) */
    size_t capacity;      /* frames xyz has room for */
    size_t budget;
    int full;             /* the budget was reached: no more frames */
};

frame_cache *frame_cache_create(size_t budget)
{
    frame_cache *c = calloc(1, sizeof *c);
    if (c)
        c->budget = budget;
    return c;
}

void frame_cache_free(frame_cache *c)
{
    if (!c)
        return;
    free(c->input);
    free(c->xyz);
    free(c);
}

static int serves(const frame_cache *c, const char *input, uint32_t vertex_count)
{
    return c && c->input && vertex_count == c->vertex_count && strcmp(input, c->input) == 0;
}

int frame_cache_get(const frame_cache *c, const char *input, uint32_t vertex_count, uint32_t i, float *xyz)
{
    const size_t n = 3 * (size_t)vertex_count;
    if (!serves(c, input, vertex_count) || i == 0 || i > c->frames)
        return 0;
    memcpy(xyz, c->xyz + (size_t)(i - 1) * n, n * sizeof(float));
    return 1;
}

void frame_cache_put(frame_cache *c, const char *input, uint32_t vertex_count, uint32_t i, const float *xyz)
{
    const size_t n = 3 * (size_t)vertex_count;
    if (!c || c->full || vertex_count == 0 || i == 0)
        return;
    if (!c->input) {
        if (i != 1 || !(c->input = cli_copy_string(input)))
            return;
        c->vertex_count = vertex_count;
    }
    if (!serves(c, input, vertex_count) || i != c->frames + 1)
        return;
    if ((size_t)c->frames + 1 > c->capacity) {
        size_t cap = c->capacity ? 2 * c->capacity : 16;
        float *grown;
        if (cap > c->budget / (n * sizeof(float)))
            cap = c->budget / (n * sizeof(float));
        if (cap <= c->capacity) {
            c->full = 1;
            return;
        }
        grown = realloc(c->xyz, cap * n * sizeof(float));
        if (!grown) {
            c->full = 1;
            return;
        }
        c->xyz = grown;
        c->capacity = cap;
    }
    memcpy(c->xyz + (size_t)c->frames * n, xyz, n * sizeof(float));
    c->frames++;
}
