/* PCA through the Gram matrix (see pca.h). Sums are in double; the centred frames
 * are kept in float, which is what the input holds anyway. */
#include "pca.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "jacobi.h"

static double dot_f(const float *a, const float *b, uint32_t n)
{
    /* four partial sums: lets the compiler vectorise, and limits rounding drift */
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    uint32_t j = 0;
    for (; j + 4 <= n; j += 4) {
        s0 += (double)a[j] * b[j]; s1 += (double)a[j + 1] * b[j + 1];
        s2 += (double)a[j + 2] * b[j + 2]; s3 += (double)a[j + 3] * b[j + 3];
    }
    for (; j < n; j++) s0 += (double)a[j] * b[j];
    return s0 + s1 + s2 + s3;
}

int pca_analyse(const float *xyz, uint32_t n, uint32_t F, pca *p)
{
    float *xc = (float *)malloc((size_t)n * F * sizeof(float));
    double *g = (double *)malloc((size_t)F * F * sizeof(double));
    double *g0 = (double *)malloc((size_t)F * F * sizeof(double));
    double *w = (double *)malloc((size_t)F * F * sizeof(double));
    double *acc = (double *)malloc((size_t)n * sizeof(double));
    uint32_t s, t, i;
    size_t j;

    memset(p, 0, sizeof *p);
    p->n = n; p->F = F;
    p->mean = (double *)calloc(n, sizeof(double));
    p->lambda = (double *)calloc(F, sizeof(double));
    if (!xc || !g || !g0 || !w || !acc || !p->mean || !p->lambda) goto fail;

    for (t = 0; t < F; t++)
        for (j = 0; j < n; j++) p->mean[j] += xyz[(size_t)t * n + j];
    for (j = 0; j < n; j++) p->mean[j] /= F;
    for (t = 0; t < F; t++)
        for (j = 0; j < n; j++) xc[(size_t)t * n + j] = (float)(xyz[(size_t)t * n + j] - p->mean[j]);
    for (s = 0; s < F; s++)
        for (t = s; t < F; t++)
            g[(size_t)s * F + t] = g[(size_t)t * F + s] = dot_f(xc + (size_t)s * n, xc + (size_t)t * n, n);
    memcpy(g0, g, (size_t)F * F * sizeof(double));
    if (jacobi_eigen(g, F, p->lambda, w) < 0) goto fail;

    for (i = 0; i < F; i++) {
        if (p->lambda[i] < 0) p->lambda[i] = 0;
        p->total += p->lambda[i];
    }
    /* the centred matrix has rank < F; drop components lost in rounding */
    while (p->kmax < F - 1 && p->lambda[p->kmax] > 1e-13 * p->lambda[0]) p->kmax++;
    if (F == 1) p->kmax = 0;

    for (i = 0; i < p->kmax; i++) { /* self-check of the eigenpairs on the Gram matrix */
        for (s = 0; s < F; s++) {
            double r = -p->lambda[i] * w[(size_t)s * F + i];
            for (t = 0; t < F; t++) r += g0[(size_t)s * F + t] * w[(size_t)t * F + i];
            if (fabs(r) / p->lambda[0] > p->eig_residual) p->eig_residual = fabs(r) / p->lambda[0];
        }
    }

    p->basis = (float *)malloc((size_t)p->kmax * n * sizeof(float) + 1);
    p->coef = (double *)malloc((size_t)p->kmax * F * sizeof(double) + 1);
    if (!p->basis || !p->coef) goto fail;
    for (i = 0; i < p->kmax; i++) {
        double inv = 1.0 / sqrt(p->lambda[i]), norm = 0.0;
        memset(acc, 0, (size_t)n * sizeof(double));
        for (t = 0; t < F; t++) {
            double wt = w[(size_t)t * F + i];
            const float *x = xc + (size_t)t * n;
            for (j = 0; j < n; j++) acc[j] += wt * x[j];
        }
        for (j = 0; j < n; j++) norm += acc[j] * acc[j];
        /* normalise by the computed norm (equal to sqrt(lambda) up to rounding) */
        norm = norm > 0 ? 1.0 / sqrt(norm) : inv;
        for (j = 0; j < n; j++) p->basis[(size_t)i * n + j] = (float)(acc[j] * norm);
        for (t = 0; t < F; t++) p->coef[(size_t)i * F + t] = sqrt(p->lambda[i]) * w[(size_t)t * F + i];
    }
    free(xc); free(g); free(g0); free(w); free(acc);
    return 0;
fail:
    free(xc); free(g); free(g0); free(w); free(acc);
    pca_free(p);
    return -1;
}

void pca_free(pca *p)
{
    free(p->mean); free(p->lambda); free(p->basis); free(p->coef);
    memset(p, 0, sizeof *p);
}
