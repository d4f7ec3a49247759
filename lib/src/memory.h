/* Allocation through the caller's hooks. Every allocation of the library goes
 * through here so a custom allocator sees all of it and sizes are overflow-checked. */
#ifndef ML_MEMORY_H
#define ML_MEMORY_H

#include <stddef.h>
#include "meshlift.h"

/* Resolves NULL hooks to malloc/free. */
ml_allocator ml_allocator_resolve(const ml_allocator *given);

/* Returns count*size bytes, or NULL if the allocator fails or the product overflows.
 * Zero-sized requests return a valid (1-byte) block so NULL always means failure. */
void *ml_alloc_array(const ml_allocator *a, size_t count, size_t size);
void *ml_alloc_zeroed(const ml_allocator *a, size_t count, size_t size);
void ml_free(const ml_allocator *a, void *ptr);

#endif
