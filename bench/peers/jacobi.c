/* Cyclic Jacobi (see jacobi.h). Each rotation J (J_pp = J_qq = c, J_pq = s,
 * J_qp = -s) zeroes a[p][q] of J^T A J; the accumulated product of the rotations is
 * the eigenvector matrix. */
#include "jacobi.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void rotate(double *a, double *v, uint32_t n, uint32_t p, uint32_t q)
{
    double apq = a[(size_t)p * n + q], theta, t, c, s;
    uint32_t k;
    theta = (a[(size_t)q * n + q] - a[(size_t)p * n + p]) / (2.0 * apq);
    /* the smaller root of t^2 + 2 theta t - 1 = 0 keeps the rotation below 45 deg */
    t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
    c = 1.0 / sqrt(t * t + 1.0);
    s = t * c;
    for (k = 0; k < n; k++) { /* columns p and q: A J */
        double akp = a[(size_t)k * n + p], akq = a[(size_t)k * n + q];
        a[(size_t)k * n + p] = c * akp - s * akq;
        a[(size_t)k * n + q] = s * akp + c * akq;
    }
    for (k = 0; k < n; k++) { /* rows p and q: J^T (A J) */
        double apk = a[(size_t)p * n + k], aqk = a[(size_t)q * n + k];
        a[(size_t)p * n + k] = c * apk - s * aqk;
        a[(size_t)q * n + k] = s * apk + c * aqk;
    }
    a[(size_t)p * n + q] = a[(size_t)q * n + p] = 0.0;
    for (k = 0; k < n; k++) {
        double vkp = v[(size_t)k * n + p], vkq = v[(size_t)k * n + q];
        v[(size_t)k * n + p] = c * vkp - s * vkq;
        v[(size_t)k * n + q] = s * vkp + c * vkq;
    }
}

int jacobi_eigen(double *a, uint32_t n, double *evals, double *evecs)
{
    double *v = (double *)calloc((size_t)n * n, sizeof(double));
    uint32_t *order = (uint32_t *)malloc(n * sizeof(uint32_t));
    double diag = 0.0;
    uint32_t i, j, p, q;
    int sweep, used = -1;
    if (!v || !order) { free(v); free(order); return -1; }
    for (i = 0; i < n; i++) { v[(size_t)i * n + i] = 1.0; diag += a[(size_t)i * n + i] * a[(size_t)i * n + i]; }
    for (sweep = 0; sweep < 60; sweep++) {
        double off = 0.0;
        for (p = 0; p < n; p++)
            for (q = p + 1; q < n; q++) off += a[(size_t)p * n + q] * a[(size_t)p * n + q];
        if (off <= 1e-30 * diag) { used = sweep; break; }
        for (p = 0; p < n; p++)
            for (q = p + 1; q < n; q++)
                /* skip what is already negligible against both diagonal entries */
                if (fabs(a[(size_t)p * n + q]) > 1e-300 &&
                    fabs(a[(size_t)p * n + q]) > 1e-18 * sqrt(fabs(a[(size_t)p * n + p] * a[(size_t)q * n + q])))
                    rotate(a, v, n, p, q);
    }
    /* selection sort of the eigenpairs, descending: n is small */
    for (i = 0; i < n; i++) order[i] = i;
    for (i = 0; i < n; i++) {
        uint32_t best = i;
        for (j = i + 1; j < n; j++)
            if (a[(size_t)order[j] * n + order[j]] > a[(size_t)order[best] * n + order[best]]) best = j;
        j = order[i]; order[i] = order[best]; order[best] = j;
    }
    for (i = 0; i < n; i++) {
        evals[i] = a[(size_t)order[i] * n + order[i]];
        for (j = 0; j < n; j++) evecs[(size_t)j * n + i] = v[(size_t)j * n + order[i]];
    }
    free(v); free(order);
    return used;
}
