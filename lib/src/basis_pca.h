/* Encoder analysis of the adaptive temporal basis mode (issue 7, a draft for format
 * version 3: spec/format.md section 14): the mean trajectory of a segment and the
 * principal axes of its vertices' mean-removed trajectories.
 *
 * A segment holds S frames of V vertices on the integer grid, frame-major as the
 * encoder keeps them: frames[(t * V + v) * 3 + a]. Vertex v's trajectory is the
 * n = 3S vector x_v[i], i = a * S + t (the x block, then y, then z).
 *
 * Nothing here is normative: the decoder never sees the covariance or the double
 * eigenvectors, only their fixed point (basis_transform.h). The results are
 * deterministic for a given build (fixed summation order, no threads); across
 * compilers and libm they may differ in the last bits. */
#ifndef ML_BASIS_PCA_H
#define ML_BASIS_PCA_H

#include <stdint.h>
#include "memory.h"

/* Longest segment the analysis takes (n = 3S <= 3072). */
#define ML_BASIS_MAX_FRAMES 1024

/* mean[i] = floor(sum_v x_v[i] / V + 1/2), exact in 64-bit integers (|x| < 2^31,
 * V < 2^32). V >= 1, 1 <= S. */
void ml_basis_mean(const int32_t *frames, uint32_t V, uint32_t S, int32_t *mean);

/* C (n x n, row-major, full and symmetric) = sum of d d^T over the vertices
 * v = 0, step, 2 step, ... < V, d = x_v - mean, in double (products of integers
 * below 2^26 are exact; the sums round in a fixed order). step >= 1: step > 1
 * estimates the covariance from a subsample (bench/basis_bench measures what it
 * costs in captured energy). Blocked: 4 x 4 register tiles over packed panels of
 * up to 128 vertices. Returns the number of vertices summed, 0 when out of memory
 * (or S outside 1..ML_BASIS_MAX_FRAMES). */
uint32_t ml_basis_covariance(const ml_allocator *a, const int32_t *frames, uint32_t V, uint32_t S,
                             const int32_t *mean, uint32_t step, double *C);

/* The K largest eigenpairs of the symmetric C (n x n, row-major, overwritten):
 * Householder tridiagonalisation and implicit QL. val[0..K) descending (ties in
 * the solver's order), vec (K x n, row-major) the unit eigenvectors as rows, each
 * signed so that its entry of largest magnitude (the first one on a tie) is
 * positive. 1 <= K <= n. Returns ML_OK, ML_ERR_OUT_OF_MEMORY, or
 * ML_ERR_INVALID_ARGUMENT when QL does not converge (never seen on finite input)
 * or n is 0. */
int ml_basis_eigen(const ml_allocator *a, double *C, uint32_t n, uint32_t K, double *vec, double *val);

#endif
