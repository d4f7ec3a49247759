/* The PCA coders' bitstream: Alexa & Mueller (basis + coefficients) and, with lpc
 * set, Karni & Gotsman (coefficients coded as second-order linear prediction
 * residuals along time, in closed loop).
 *
 * Quantizers are uniform, with steps chosen for equal distortion slope: the
 * coefficients share one step D; basis vector i (error weighted by lambda_i, the
 * energy of its coefficients) gets D * 2^(g/2) / sqrt(lambda_i), where g shifts
 * the basis precision in half bits; the mean (weighted by F) gets D / sqrt(F).
 * Coefficients are the frames minus the quantized mean projected on the basis, so
 * they absorb the part of the mean's error that the basis can represent.
 *
 * Stream: [u8 compressor: 0 zstd, 1 xz][u32 payload bytes][compressed payload];
 * payload: u32 n, u32 F, u32 k, u8 lpc, f32 mean step, f32 coefficient step,
 * k x f32 basis steps, (lpc: k x 2 f32 predictor weights), then zigzag varints:
 * n mean values (each minus the same axis of the previous vertex), k x n basis
 * values, k x F coefficient values (or prediction residuals). */
#ifndef PCA_STREAM_H
#define PCA_STREAM_H

#include <stddef.h>
#include <stdint.h>

#include "pca.h"

typedef struct pca_config {
    uint32_t k;        /* basis vectors, 1..kmax */
    double step;       /* coefficient step D */
    int g;             /* basis step offset in half bits */
    int lpc;           /* 1: Karni & Gotsman */
} pca_config;

/* Codes the animation xyz (F frames of n floats) analysed in p. compressor: 0 zstd
 * -19, 1 xz -9, -1 both and keep the smaller. Returns 0 and a malloc'd stream;
 * *seconds (if not NULL) receives the time of the quantization and coding plus the
 * kept compressor's time, i.e. what encoding with that compressor alone costs. */
int pca_encode(const pca *p, const float *xyz, const pca_config *c, int compressor,
               unsigned char **out, size_t *out_n, double *seconds);

/* Decodes a stream into out (F x n floats). Returns 0, or -1 if it is malformed or
 * its sizes differ from n and F. */
int pca_decode(const unsigned char *in, size_t in_n, uint32_t n, uint32_t F, float *out);

/* The closed-loop predictor both sides run: the prediction of coefficient t from
 * the reconstructed ones before it. */
static inline double pca_lpc_predict(const float w[2], const double *rec, uint32_t t)
{
    if (t == 0) return 0.0;
    if (t == 1) return (double)w[0] * rec[0];
    return (double)w[0] * rec[t - 1] + (double)w[1] * rec[t - 2];
}

/* Least-squares second-order predictor weights for one coefficient trajectory. */
void pca_lpc_fit(const double *c, uint32_t F, float w[2]);

#endif
