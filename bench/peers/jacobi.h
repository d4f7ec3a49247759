/* Eigen-decomposition of a small symmetric matrix by cyclic Jacobi rotations.
 * The PCA coders only need the F x F Gram matrix of the frames (F is at most a few
 * hundred), where Jacobi is simple, accurate and fast enough. */
#ifndef JACOBI_H
#define JACOBI_H

#include <stdint.h>

/* a: n x n symmetric, row-major, destroyed. On return evals[i] are the eigenvalues
 * in descending order and evecs[r * n + i] is component r of the unit eigenvector i.
 * Returns the number of sweeps used, or -1 if it did not converge in 60 sweeps. */
int jacobi_eigen(double *a, uint32_t n, double *evals, double *evecs);

#endif
