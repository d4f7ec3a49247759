/* The basis encoder's open-loop projections (encoder only): the coefficient of each
 * centred trajectory of a block of vertices on each of a run of unit vectors, a dot
 * product in binary64 summed in index order (i = 0, 1, ..., n - 1, each product
 * rounded, then added), so that every kernel gives the same doubles as the plain
 * loop, and the encoder the same choices and bytes. A plain kernel and, where the
 * processor has it, an AVX2 one: four vertices in the lanes of a register, two
 * vectors at a time, eight independent sums (the plain loop's sums wait on each
 * other's additions). */
#ifndef ML_BASIS_PROJECT_H
#define ML_BASIS_PROJECT_H

#include <stddef.h>
#include <stdint.h>

/* Trajectories a call takes at most, and the doubles of scratch it needs for
 * trajectories of n values. */
#define ML_BASIS_PROJECT_ROWS 16u
#define ML_BASIS_PROJECT_SCRATCH(n) ((size_t)(n) * ML_BASIS_PROJECT_ROWS)

/* For the nb <= ML_BASIS_PROJECT_ROWS trajectories blk[r * n + i] (|value| < 2^53) and the vectors
 * vec[j * n + i], j0 <= j < j1: out[(j - j0) * out_stride + r] = (float) the dot
 * product of trajectory r and vector j. scratch: ML_BASIS_PROJECT_SCRATCH(n)
 * doubles. isa: 0 the plain kernel, 1 AVX2 (only where ml_cpu_avx2() says so). */
void ml_basis_project_block(const int64_t *blk, uint32_t nb, uint32_t n, const double *vec, uint32_t j0,
                            uint32_t j1, float *out, size_t out_stride, double *scratch, int isa);

#endif
