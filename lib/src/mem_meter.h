/* An allocator that counts what it hands out against a limit: the decoder's
 * max_memory_bytes. Each block carries its size in a header of ML_METER_HEADER
 * bytes (keeping the base allocator's alignment for any type), so a block can be
 * freed through any meter on the same base allocator: a decoder's connectivity
 * moves to an ml_mesh that way (mesh_share.c). */
#ifndef ML_MEM_METER_H
#define ML_MEM_METER_H

#include <stdint.h>
#include "meshlift.h"

#define ML_METER_HEADER 16u

typedef struct ml_mem_meter {
    ml_allocator base;
    uint64_t used, limit;
    uint64_t peak;            /* the most used has been */
    int hit;                  /* an allocation was refused for the limit */
    int base_failed;          /* the base allocator returned NULL */
} ml_mem_meter;

/* The allocator that goes through m (which must outlive it). */
ml_allocator ml_mem_meter_allocator(ml_mem_meter *m);

/* What a block of a meter's counts (its size and the header); 0 for NULL. */
uint64_t ml_mem_meter_block_bytes(const void *block);

#endif
