#include "mem_meter.h"

#include <string.h>

static void *meter_alloc(void *user, size_t size)
{
    ml_mem_meter *m = (ml_mem_meter *)user;
    unsigned char *p;
    if (size > ((size_t)-1) - ML_METER_HEADER || (uint64_t)size + ML_METER_HEADER > m->limit - m->used) {
        m->hit = 1;
        return NULL;
    }
    p = (unsigned char *)m->base.alloc(m->base.user, size + ML_METER_HEADER);
    if (!p) { m->base_failed = 1; return NULL; }
    memcpy(p, &size, sizeof(size));
    m->used += (uint64_t)size + ML_METER_HEADER;
    if (m->used > m->peak) m->peak = m->used;
    return p + ML_METER_HEADER;
}

static void meter_free(void *user, void *ptr)
{
    ml_mem_meter *m = (ml_mem_meter *)user;
    unsigned char *p;
    size_t size;
    if (!ptr) return;
    p = (unsigned char *)ptr - ML_METER_HEADER;
    memcpy(&size, p, sizeof(size));
    m->used -= (uint64_t)size + ML_METER_HEADER;
    m->base.free(m->base.user, p);
}

ml_allocator ml_mem_meter_allocator(ml_mem_meter *m)
{
    ml_allocator a;
    a.alloc = meter_alloc;
    a.free = meter_free;
    a.user = m;
    return a;
}

uint64_t ml_mem_meter_block_bytes(const void *block)
{
    size_t size;
    if (!block) return 0;
    memcpy(&size, (const unsigned char *)block - ML_METER_HEADER, sizeof(size));
    return (uint64_t)size + ML_METER_HEADER;
}
