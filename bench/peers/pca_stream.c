/* Encoder and decoder of the PCA coders' stream (see pca_stream.h). */
#include "pca_stream.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "compress.h"
#include "peer_common.h"
#include "varint.h"

void pca_lpc_fit(const double *c, uint32_t F, float w[2])
{
    double s11 = 0, s12 = 0, s22 = 0, b1 = 0, b2 = 0, det;
    uint32_t t;
    for (t = 2; t < F; t++) {
        s11 += c[t - 1] * c[t - 1]; s12 += c[t - 1] * c[t - 2]; s22 += c[t - 2] * c[t - 2];
        b1 += c[t] * c[t - 1]; b2 += c[t] * c[t - 2];
    }
    det = s11 * s22 - s12 * s12;
    if (F < 3 || fabs(det) <= 1e-12 * (s11 * s22 + 1e-300)) {
        w[0] = s11 > 0 ? (float)(b1 / s11) : 0.0f; /* first order when second is singular */
        w[1] = 0.0f;
        return;
    }
    w[0] = (float)((b1 * s22 - b2 * s12) / det);
    w[1] = (float)((b2 * s11 - b1 * s12) / det);
}

static int64_t qround(double v) { return (int64_t)floor(v + 0.5); }

int pca_encode(const pca *p, const float *xyz, const pca_config *c, int compressor,
               unsigned char **out, size_t *out_n, double *seconds)
{
    double t_start = peer_now(), t_common = 0, t_best = 0;
    const uint32_t n = p->n, F = p->F, k = c->k;
    bytebuf b = { 0, 0, 0, 0 };
    float mstep = (float)(c->step / sqrt((double)F)), cstep = (float)c->step;
    float *bstep = (float *)malloc((k + 1) * sizeof(float)), *w = (float *)malloc((2 * k + 1) * sizeof(float));
    float *ub = (float *)malloc(((size_t)k * n + 1) * sizeof(float)), *mq = (float *)malloc((size_t)n * sizeof(float));
    double *coef = (double *)malloc(((size_t)k * F + 1) * sizeof(double)), *rec = (double *)malloc((F + 1) * sizeof(double));
    int64_t prev[3] = { 0, 0, 0 };
    uint32_t i, t;
    size_t j;
    int best = -1, rc = -1, kk;

    *out = NULL; *out_n = 0;
    if (!bstep || !w || !ub || !mq || !coef || !rec || k == 0 || k > p->kmax) goto done;
    for (i = 0; i < k; i++) bstep[i] = (float)(c->step * pow(2.0, 0.5 * c->g) / sqrt(p->lambda[i]));

    bb_put_u32(&b, n); bb_put_u32(&b, F); bb_put_u32(&b, k);
    bb_put(&b, &(unsigned char){ (unsigned char)(c->lpc ? 1 : 0) }, 1);
    bb_put_f32(&b, mstep); bb_put_f32(&b, cstep);
    for (i = 0; i < k; i++) bb_put_f32(&b, bstep[i]);

    /* mean and basis first: the coefficients are fitted to their quantized values */
    {
        bytebuf body = { 0, 0, 0, 0 };
        for (j = 0; j < n; j++) {
            int64_t q = qround(p->mean[j] / mstep);
            bb_put_varint(&body, q - prev[j % 3]);
            prev[j % 3] = q;
            mq[j] = (float)q * mstep;
        }
        for (i = 0; i < k; i++)
            for (j = 0; j < n; j++) {
                int64_t q = qround(p->basis[(size_t)i * n + j] / bstep[i]);
                bb_put_varint(&body, q);
                ub[(size_t)i * n + j] = (float)q * bstep[i];
            }
        /* coefficients: the frames minus the quantized mean, projected on the exact
         * orthonormal basis (this absorbs the part of the mean's error that lies in
         * the basis; projecting on the quantized vectors instead would mix the
         * components once coarse quantization has broken their orthogonality) */
        for (i = 0; i < k; i++) {
            const float *u = p->basis + (size_t)i * n;
            for (t = 0; t < F; t++) {
                const float *x = xyz + (size_t)t * n;
                double d = 0;
                for (j = 0; j < n; j++) d += (double)u[j] * ((double)x[j] - mq[j]);
                coef[(size_t)i * F + t] = d;
            }
        }
        if (c->lpc)
            for (i = 0; i < k; i++) {
                pca_lpc_fit(coef + (size_t)i * F, F, w + 2 * i);
                bb_put_f32(&b, w[2 * i]); bb_put_f32(&b, w[2 * i + 1]);
            }
        for (i = 0; i < k; i++)
            for (t = 0; t < F; t++) {
                double pred = c->lpc ? pca_lpc_predict(w + 2 * i, rec, t) : 0.0;
                int64_t q = qround((coef[(size_t)i * F + t] - pred) / cstep);
                rec[t] = pred + (double)q * cstep;
                bb_put_varint(&body, q);
            }
        bb_put(&b, body.data, body.size);
        free(body.data);
        if (body.failed || b.failed) goto done;
    }

    /* compress, with one or both compressors; the time counts only the kept one */
    t_common = peer_now() - t_start;
    for (kk = 0; kk < 2; kk++) {
        unsigned char *z;
        size_t zn;
        double t0 = peer_now();
        if (compressor >= 0 && compressor != kk) continue;
        if (comp_compress(kk ? COMP_XZ : COMP_ZSTD, b.data, b.size, &z, &zn) != 0) goto done;
        t0 = peer_now() - t0;
        if (best < 0 || zn + 5 < *out_n) {
            t_best = t0;
            free(*out);
            *out = (unsigned char *)malloc(zn + 5);
            if (!*out) { free(z); goto done; }
            (*out)[0] = (unsigned char)kk;
            (*out)[1] = (unsigned char)b.size; (*out)[2] = (unsigned char)(b.size >> 8);
            (*out)[3] = (unsigned char)(b.size >> 16); (*out)[4] = (unsigned char)(b.size >> 24);
            memcpy(*out + 5, z, zn);
            *out_n = zn + 5;
            best = kk;
        }
        free(z);
    }
    if (seconds) *seconds = t_common + t_best;
    rc = 0;
done:
    free(b.data); free(bstep); free(w); free(ub); free(mq); free(coef); free(rec);
    return rc;
}

int pca_decode(const unsigned char *in, size_t in_n, uint32_t n, uint32_t F, float *out)
{
    bytereader r;
    unsigned char *raw;
    size_t raw_n, j;
    uint32_t k, i, t, t0;
    int lpc, rc = -1;
    float mstep, cstep, *bstep = NULL, *w = NULL, *ub = NULL, *mq = NULL, *cf = NULL;
    double *rec = NULL;
    int64_t prev[3] = { 0, 0, 0 };

    if (in_n < 5) return -1;
    raw_n = (size_t)in[1] | (size_t)in[2] << 8 | (size_t)in[3] << 16 | (size_t)in[4] << 24;
    if (!(raw = (unsigned char *)malloc(raw_n + 1))) return -1;
    if (comp_decompress(in[0] ? COMP_XZ : COMP_ZSTD, in + 5, in_n - 5, raw, raw_n) != 0) goto done;
    r.p = raw; r.n = raw_n; r.pos = 0; r.failed = 0;
    if (br_u32(&r) != n || br_u32(&r) != F) goto done;
    k = br_u32(&r);
    if (r.failed || r.pos >= raw_n || k == 0 || k > F) goto done;
    lpc = raw[r.pos++];
    mstep = br_f32(&r); cstep = br_f32(&r);
    bstep = (float *)malloc(k * sizeof(float));
    w = (float *)calloc(2 * (size_t)k, sizeof(float));
    ub = (float *)malloc((size_t)k * n * sizeof(float));
    mq = (float *)malloc((size_t)n * sizeof(float));
    cf = (float *)malloc((size_t)k * F * sizeof(float));
    rec = (double *)malloc(F * sizeof(double));
    if (!bstep || !w || !ub || !mq || !cf || !rec) goto done;
    for (i = 0; i < k; i++) bstep[i] = br_f32(&r);
    if (lpc)
        for (i = 0; i < 2 * k; i++) w[i] = br_f32(&r);
    for (j = 0; j < n; j++) {
        int64_t q = prev[j % 3] + br_varint(&r);
        prev[j % 3] = q;
        mq[j] = (float)q * mstep;
    }
    for (i = 0; i < k; i++)
        for (j = 0; j < n; j++) ub[(size_t)i * n + j] = (float)br_varint(&r) * bstep[i];
    for (i = 0; i < k; i++)
        for (t = 0; t < F; t++) {
            double pred = lpc ? pca_lpc_predict(w + 2 * i, rec, t) : 0.0;
            rec[t] = pred + (double)br_varint(&r) * cstep;
            cf[(size_t)i * F + t] = (float)rec[t];
        }
    if (r.failed || r.pos != raw_n) goto done;
    /* frames in blocks of 8, so each basis vector is read from cache 8 times */
    for (t0 = 0; t0 < F; t0 += 8) {
        uint32_t t1 = t0 + 8 < F ? t0 + 8 : F;
        for (t = t0; t < t1; t++) memcpy(out + (size_t)t * n, mq, (size_t)n * sizeof(float));
        for (i = 0; i < k; i++) {
            const float *u = ub + (size_t)i * n;
            for (t = t0; t < t1; t++) {
                float a = cf[(size_t)i * F + t], *o = out + (size_t)t * n;
                for (j = 0; j < n; j++) o[j] += a * u[j];
            }
        }
    }
    rc = 0;
done:
    free(raw); free(bstep); free(w); free(ub); free(mq); free(cf); free(rec);
    return rc;
}
