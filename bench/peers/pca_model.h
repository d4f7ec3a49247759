/* Fast rate-distortion model of the PCA coders, used only to choose which operating
 * points to encode for real (every row the harness reports is then measured on a
 * real stream and its decoded output).
 *
 * For each basis vector, the coefficients and the mean, at each quantizer step on a
 * half-bit grid, it records the squared error and the zeroth-order entropy of the
 * integers. Because the basis is orthonormal and quantization errors are nearly
 * uncorrelated with the signal, the total squared error of a configuration is close
 * to truncation (sum of the dropped eigenvalues) + the weighted quantization errors,
 * and its size close to the sum of the entropies: a sweep over k, the step and the
 * basis offset then costs additions only. */
#ifndef PCA_MODEL_H
#define PCA_MODEL_H

#include "pca.h"
#include "pca_stream.h"

#define PCA_LEVELS 44      /* coefficient steps d0 * 2^(-L/2), L = 0..43 (22 bits) */
#define PCA_G 4            /* basis offsets g = -4..4 half bits */

typedef struct pca_model {
    const pca *p;
    int lpc;
    double d0;             /* coarsest coefficient step: twice the largest |coefficient| */
    double deviation;      /* KG denominator ||G - E(G)||^2 */
    double *eu, *hu;       /* kmax x (PCA_LEVELS + 2 PCA_G): basis error^2 and bits */
    double *ep, *hp;       /* kmax x PCA_LEVELS: coefficient error^2 and bits */
    double em[PCA_LEVELS], hm[PCA_LEVELS];  /* mean */
} pca_model;

int pca_model_build(pca_model *m, const pca *p, const float *xyz, int lpc);
void pca_model_free(pca_model *m);

typedef struct pca_point { pca_config c; double bytes, kg; int level; } pca_point;

/* Chooses up to max points of the model's lower envelope, the cheapest that reach
 * each of a geometric series of KG targets from kg_hi down to kg_lo (percent).
 * Returns how many were written to out. */
int pca_model_select(const pca_model *m, double kg_hi, double kg_lo, int max, pca_point *out);

#endif
