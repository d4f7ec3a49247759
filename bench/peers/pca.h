/* Principal component analysis of an animation, the analysis step of the coders of
 * Alexa & Mueller (2000) and Karni & Gotsman (2004): each frame is a column of n = 3V
 * coordinates, the per-coordinate temporal mean is subtracted, and the centred
 * n x F matrix X is decomposed as X = U diag(sqrt(lambda)) W^T through the small
 * F x F Gram matrix X^T X = W diag(lambda) W^T (U = X W diag(1/sqrt(lambda))). */
#ifndef PCA_H
#define PCA_H

#include <stdint.h>

typedef struct pca {
    uint32_t n, F, kmax;   /* kmax: components with a usable eigenvalue (< F) */
    double *mean;          /* n */
    double *lambda;        /* F eigenvalues of X^T X, descending */
    float *basis;          /* kmax x n: unit basis vectors U_i */
    double *coef;          /* kmax x F: coefficients sqrt(lambda_i) W_i(t) */
    double total;          /* ||X||^2 = sum of lambda */
    double eig_residual;   /* max |X^T X w - lambda w| / lambda_1, a self-check */
} pca;

/* xyz: F frames of n floats. Returns 0, or -1 (out of memory, no convergence). */
int pca_analyse(const float *xyz, uint32_t n, uint32_t F, pca *p);
void pca_free(pca *p);

#endif
