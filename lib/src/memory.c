#include "memory.h"

#include <stdlib.h>
#include <string.h>

static void *default_alloc(void *user, size_t size) { (void)user; return malloc(size); }
static void default_free(void *user, void *ptr) { (void)user; free(ptr); }

ml_allocator ml_allocator_resolve(const ml_allocator *given)
{
    ml_allocator a;
    if (given && given->alloc && given->free) return *given;
    a.alloc = default_alloc;
    a.free = default_free;
    a.user = NULL;
    return a;
}

void *ml_alloc_array(const ml_allocator *a, size_t count, size_t size)
{
    size_t bytes;
    if (size != 0 && count > ((size_t)-1) / size) return NULL;
    bytes = count * size;
    return a->alloc(a->user, bytes ? bytes : 1);
}

void *ml_alloc_zeroed(const ml_allocator *a, size_t count, size_t size)
{
    void *p = ml_alloc_array(a, count, size);
    if (p) memset(p, 0, (count * size) != 0 ? count * size : 1);
    return p;
}

void ml_free(const ml_allocator *a, void *ptr)
{
    if (ptr) a->free(a->user, ptr);
}
