/* basis_probe: the adaptive temporal basis mode (issue 7) measured before it enters
 * the format.
 *
 *   basis_probe IN [--topology OBJ] [--segment S[,S...]] [--variant 3s|s|both]
 *               [--kmax K] [--bits B] [--vertex-centring] [--quiet]
 *   basis_probe IN [--topology OBJ] --decode [--segment S]
 *   basis_probe IN [--topology OBJ] --timing [--vertices V] [--segment S[,S...]]
 *
 * Per segment of S frames (0 = the whole sequence; the frames are split into
 * ceil(F / S) segments of near-equal length), per vertex its trajectory on the
 * 16-bit grid meshlift uses (origin and step from the first frame, in the
 * connectivity coder's traversal order, as the encoder codes geometry):
 *   variant 3s  one 3L-dimensional trajectory per vertex (x block, y block, z block;
 *               CoDDyAC style): mean trajectory, top K eigenvectors of the 3L x 3L
 *               covariance, V coefficients per basis vector;
 *   variant s   one L-dimensional basis shared by the x, y and z trajectories (3V
 *               trajectories): 3 arrays of V coefficients per basis vector.
 * The eigenvectors come from Householder tridiagonalisation and implicit QL on the
 * covariance (written here; --timing compares it with cyclic Jacobi and times the
 * covariance itself for V vertices).
 *
 * Coding, as meshlift would:
 *   mean        the rounded mean trajectory (integers on the grid), coded as temporal
 *               differences per axis with the coefficient coder (ml_coef_cost);
 *   basis       vector j as integers beta_j = round(B_j * 2^e_j), e_j the largest
 *               exponent with max |beta_j| <= 2^(b_j - 1) - 1 (the per-vector scale
 *               is the power of two 2^-e_j); b_j in 4..16 chosen per vector;
 *               coded as temporal differences per axis block (ml_coef_cost);
 *   coefficients of vector j: one array per axis over the vertices (in traversal
 *               order), dead-zone quantized with step D_j (rounding 6/16, the wavelet
 *               mode's high-band rule, reconstruction bias per vector as
 *               ml_rd_best_bias), residuals of ml_predict over the already-coded
 *               neighbours, costed with ml_coef_cost (a fresh model per array, as a
 *               subband frame axis);
 *   vertex means (--vertex-centring) each vertex's mean position over the segment
 *               subtracted too (x = frame mean + vertex mean + basis part), coded as
 *               one spatially predicted integer array per axis with its own step;
 *   header      per segment 30 bytes + ceil(K / 8) (kept-vector mask) + 7 bytes per
 *               kept vector (step, bias, b_j, e_j); plus the fixed chunks (signature,
 *               HEAD, CONN with the permutation, END) of a real meshlift encode.
 * Reconstruction, integers only (E = max_j e_j over the kept vectors,
 * beta'_j = beta_j * 2^(E - e_j), c_j the dequantized coefficient):
 *   x[i] = mean[i] + floor((sum_j c_j * beta'_j[i] + 2^(E-1)) / 2^E)      (int64 sum)
 * The encoder computes c_j closed loop: projection of what is left of the trajectory
 * onto beta'_j / 2^E, quantized, its reconstruction subtracted, then the next vector.
 *
 * Allocation: per vector the step minimising D + lambda R (D: squared grid error of
 * the open-loop coefficients; R: the coder's bits), the precision b_j minimising the
 * basis error (energy of the vector times the squared deviation of the quantized
 * vector) + lambda (basis bits), or dropping the vector (D = its energy) when that is
 * cheaper. lambda swept on a half-octave grid; every point is then coded for real
 * (closed loop, integer reconstruction, KG error of the floats against the input,
 * cli/metrics.c, every bit counted). bpvf at KG 1%, 0.3%, 0.1% interpolated log-log
 * on the lower envelope. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "meshlift.h"
#include "metrics.h"
#include "seq_reader.h"
#include "grid.h"
#include "coef_coder.h"
#include "mesh_adjacency.h"
#include "connectivity.h"
#include "buffer.h"
#include "memory.h"

#define MAXC 112          /* step candidates per vector */
#define NB 13             /* basis precisions 4..16 */
#define BMIN 4
#define VEC_HDR_BITS 56.0 /* 7 bytes per kept vector */

static float cost_table[ML_COST_TABLE_SIZE];
static ml_adjacency adj;
static uint32_t V, F;
static int32_t *grid_xyz;   /* F x V x 3, coded vertex order */
static float *orig;         /* F x V x 3, coded vertex order */
static ml_grid grid;
static double fixed_bytes;  /* signature, HEAD, CONN, END of a real encode */

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (!p) { fprintf(stderr, "out of memory (%lu bytes)\n", (unsigned long)n); exit(1); }
    return p;
}

static void *xcalloc(size_t n, size_t s)
{
    void *p = calloc(n ? n : 1, s ? s : 1);
    if (!p) { fprintf(stderr, "out of memory\n"); exit(1); }
    return p;
}

/* ------------------------------------------------------------ eigen solvers */

/* C (n x n, lower triangle C[i*n + j], j <= i) += X^T X for a rows x n block. */
static void cov_accumulate(double *C, const double *X, uint32_t rows, uint32_t n)
{
    uint32_t i, j, u;
    for (i = 0; i < n; i++) {
        double *ci = C + (size_t)i * n;
        for (u = 0; u < rows; u++) {
            const double *x = X + (size_t)u * n;
            const double a = x[i];
            if (a == 0.0) continue;
            for (j = 0; j <= i; j++) ci[j] += a * x[j];
        }
    }
}

static void symmetrize(double *C, uint32_t n)
{
    uint32_t i, j;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++) C[(size_t)i * n + j] = C[(size_t)j * n + i];
}

/* Householder reduction of the symmetric z (n x n, row-major) to tridiagonal form:
 * d the diagonal, e the subdiagonal (e[i] couples i-1 and i), z the orthogonal
 * matrix (columns). Every inner loop runs along rows. */
static void tred2(double *z, uint32_t n, double *d, double *e, double *g_scratch)
{
    int i, j, k, l, N = (int)n;
    double scale, hh, h, g, f;
#define Z(r, c) z[(size_t)(r) * n + (size_t)(c)]
    for (i = N - 1; i > 0; i--) {
        l = i - 1;
        h = scale = 0.0;
        if (l > 0) {
            for (k = 0; k < i; k++) scale += fabs(Z(i, k));
            if (scale == 0.0) e[i] = Z(i, l);
            else {
                double *zi = z + (size_t)i * n;
                for (k = 0; k < i; k++) { zi[k] /= scale; h += zi[k] * zi[k]; }
                f = zi[l];
                g = f >= 0.0 ? -sqrt(h) : sqrt(h);
                e[i] = scale * g;
                h -= f * g;
                zi[l] = f - g;
                /* e = A u / h over the lower triangle, by rows */
                for (j = 0; j < i; j++) e[j] = 0.0;
                for (j = 0; j < i; j++) {
                    const double *zj = z + (size_t)j * n;
                    const double uj = zi[j];
                    double s = 0.0;
                    for (k = 0; k < j; k++) { s += zj[k] * zi[k]; e[k] += zj[k] * uj; }
                    e[j] += s + zj[j] * uj;
                }
                f = 0.0;
                for (j = 0; j < i; j++) {
                    Z(j, i) = zi[j] / h;
                    e[j] /= h;
                    f += e[j] * zi[j];
                }
                hh = f / (h + h);
                for (j = 0; j < i; j++) {
                    double *zj = z + (size_t)j * n;
                    f = zi[j];
                    e[j] = g = e[j] - hh * f;
                    for (k = 0; k <= j; k++) zj[k] -= (f * e[k] + g * zi[k]);
                }
            }
        } else e[i] = Z(i, l);
        d[i] = h;
    }
    d[0] = 0.0;
    e[0] = 0.0;
    for (i = 0; i < N; i++) {
        if (d[i] != 0.0) {
            /* g[j] = sum_k z[i][k] z[k][j]; z[k][j] -= g[j] z[k][i], by rows */
            for (j = 0; j < i; j++) g_scratch[j] = 0.0;
            for (k = 0; k < i; k++) {
                const double w = Z(i, k), *zk = z + (size_t)k * n;
                for (j = 0; j < i; j++) g_scratch[j] += w * zk[j];
            }
            for (k = 0; k < i; k++) {
                double *zk = z + (size_t)k * n;
                const double w = zk[i];
                for (j = 0; j < i; j++) zk[j] -= g_scratch[j] * w;
            }
        }
        d[i] = Z(i, i);
        Z(i, i) = 1.0;
        for (j = 0; j < i; j++) Z(j, i) = Z(i, j) = 0.0;
    }
#undef Z
}

/* Implicit QL on the tridiagonal (d, e from tred2); zt holds the eigenvectors as
 * rows (the transpose of tred2's z). Returns 0 if it did not converge. */
static int tqli(double *d, double *e, uint32_t n, double *zt)
{
    int m, l, iter, i, N = (int)n;
    uint32_t k;
    double s, r, p, g, f, dd, c, b;
    for (i = 1; i < N; i++) e[i - 1] = e[i];
    e[N - 1] = 0.0;
    for (l = 0; l < N; l++) {
        iter = 0;
        do {
            for (m = l; m < N - 1; m++) {
                dd = fabs(d[m]) + fabs(d[m + 1]);
                if (fabs(e[m]) <= 2.2e-16 * dd) break;
            }
            if (m != l) {
                if (iter++ == 60) return 0;
                g = (d[l + 1] - d[l]) / (2.0 * e[l]);
                r = hypot(g, 1.0);
                g = d[m] - d[l] + e[l] / (g + (g >= 0.0 ? fabs(r) : -fabs(r)));
                s = c = 1.0;
                p = 0.0;
                for (i = m - 1; i >= l; i--) {
                    double *zi, *zi1;
                    f = s * e[i];
                    b = c * e[i];
                    e[i + 1] = (r = hypot(f, g));
                    if (r == 0.0) { d[i + 1] -= p; e[m] = 0.0; break; }
                    s = f / r;
                    c = g / r;
                    g = d[i + 1] - p;
                    r = (d[i] - g) * s + 2.0 * c * b;
                    d[i + 1] = g + (p = s * r);
                    g = c * r - b;
                    zi = zt + (size_t)i * n;
                    zi1 = zi + n;
                    for (k = 0; k < n; k++) {
                        f = zi1[k];
                        zi1[k] = s * zi[k] + c * f;
                        zi[k] = c * zi[k] - s * f;
                    }
                }
                if (r == 0.0 && i >= l) continue;
                d[l] -= p;
                e[l] = g;
                e[m] = 0.0;
            }
        } while (m != l);
    }
    return 1;
}

/* Top K eigenpairs of the symmetric C (n x n, full; destroyed): vectors as rows of
 * B (K x n), values descending in val. Tridiagonal QL. */
static void eigen_ql(double *C, uint32_t n, uint32_t K, double *B, double *val)
{
    double *d = xmalloc(n * sizeof(double)), *e = xmalloc(n * sizeof(double));
    double *g = xmalloc(n * sizeof(double)), *zt = xmalloc((size_t)n * n * sizeof(double));
    uint32_t *idx = xmalloc(n * sizeof(uint32_t)), i, j;
    tred2(C, n, d, e, g);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++) zt[(size_t)i * n + j] = C[(size_t)j * n + i];
    if (!tqli(d, e, n, zt)) fprintf(stderr, "warning: tqli did not converge\n");
    for (i = 0; i < n; i++) idx[i] = i;
    for (i = 0; i < K; i++) {   /* partial selection sort, descending */
        uint32_t best = i;
        for (j = i + 1; j < n; j++) if (d[idx[j]] > d[idx[best]]) best = j;
        j = idx[i]; idx[i] = idx[best]; idx[best] = j;
        val[i] = d[idx[i]];
        memcpy(B + (size_t)i * n, zt + (size_t)idx[i] * n, n * sizeof(double));
    }
    free(d); free(e); free(g); free(zt); free(idx);
}

/* Cyclic Jacobi (for the timing comparison): A (n x n, full; destroyed), vectors as
 * rows of W (n x n), values in val (unsorted). Returns the sweeps used. */
static int eigen_jacobi(double *A, uint32_t n, double *W, double *val)
{
    uint32_t p, q, k;
    int sweep;
    for (p = 0; p < n; p++)
        for (q = 0; q < n; q++) W[(size_t)p * n + q] = p == q;
    for (sweep = 0; sweep < 50; sweep++) {
        double off = 0.0, diag = 0.0;
        for (p = 0; p < n; p++) {
            diag += A[(size_t)p * n + p] * A[(size_t)p * n + p];
            for (q = p + 1; q < n; q++) off += A[(size_t)p * n + q] * A[(size_t)p * n + q];
        }
        if (off <= 1e-30 * diag) break;
        for (p = 0; p + 1 < n; p++)
            for (q = p + 1; q < n; q++) {
                double apq = A[(size_t)p * n + q], app, aqq, th, t, c, s;
                double *ap = A + (size_t)p * n, *aq = A + (size_t)q * n;
                double *wp = W + (size_t)p * n, *wq = W + (size_t)q * n;
                if (fabs(apq) < 1e-300 || apq * apq <= 1e-32 * fabs(ap[p] * aq[q])) continue;
                app = ap[p]; aqq = aq[q];
                th = (aqq - app) / (2.0 * apq);
                t = (th >= 0.0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                c = 1.0 / sqrt(t * t + 1.0);
                s = t * c;
                for (k = 0; k < n; k++) {   /* rows p, q */
                    const double x = ap[k], y = aq[k];
                    ap[k] = c * x - s * y;
                    aq[k] = s * x + c * y;
                }
                for (k = 0; k < n; k++) {   /* columns p, q */
                    double *ak = A + (size_t)k * n;
                    const double x = ak[p], y = ak[q];
                    ak[p] = c * x - s * y;
                    ak[q] = s * x + c * y;
                }
                for (k = 0; k < n; k++) {
                    const double x = wp[k], y = wq[k];
                    wp[k] = c * x - s * y;
                    wq[k] = s * x + c * y;
                }
            }
    }
    for (p = 0; p < n; p++) val[p] = A[(size_t)p * n + p];
    return sweep;
}

/* ------------------------------------------------------------ coding helpers */

/* Bits of one coefficient array (quantized, coded vertex order) after the spatial
 * prediction, a fresh model. */
static double array_bits(const int32_t *q, int chain, int32_t *res)
{
    ml_coef_model m;
    uint32_t v;
    for (v = 0; v < V; v++) res[v] = q[v] - ml_predict(&adj, q, 1, v, chain);
    ml_coef_model_init(&m);
    return ml_coef_cost(&m, cost_table, res, 1, V, 1, 0);
}

/* Bits of a sequence of n integers coded as differences (the first from 0), a
 * fresh model per call. */
static double diff_bits(const int32_t *x, uint32_t n, int32_t *scr)
{
    ml_coef_model m;
    uint32_t i;
    for (i = 0; i < n; i++) scr[i] = x[i] - (i ? x[i - 1] : 0);
    ml_coef_model_init(&m);
    return ml_coef_cost(&m, cost_table, scr, 1, n, 1, 0);
}

static int32_t quant(double c, uint32_t step)
{
    const double a = fabs(c), rnd = (double)((step * 6u) >> 4);
    const double q = floor((a + rnd) / step);
    return (int32_t)(c < 0 ? -q : q);
}

static int32_t dequant(int32_t q, uint32_t step, uint32_t bias)
{
    const int64_t off = ((int64_t)step * bias) >> 4;
    int64_t m;
    if (!q) return 0;
    m = (int64_t)(q < 0 ? -(int64_t)q : q) * step + off;
    return (int32_t)(q < 0 ? -m : m);
}

/* floor((acc + 2^(E-1)) / 2^E) without >> on a negative value: |acc| < 2^60. */
static inline int32_t round_shift(int64_t acc, unsigned E)
{
    const uint64_t bias = (uint64_t)1 << 61;
    return (int32_t)((int64_t)(((uint64_t)acc + bias + ((uint64_t)1 << (E - 1))) >> E) - (int64_t)(bias >> E));
}

/* Fixed point of a unit vector at precision b: beta (n ints), returns e. */
static int basis_fixed(const double *B, uint32_t n, int b, int32_t *beta)
{
    double M = 0.0, lim = (double)((1 << (b - 1)) - 1);
    uint32_t i;
    int e = 0;
    for (i = 0; i < n; i++) if (fabs(B[i]) > M) M = fabs(B[i]);
    if (M == 0.0) M = 1.0;
    while (M * ldexp(1.0, e + 1) <= lim) e++;
    while (e > 0 && floor(M * ldexp(1.0, e) + 0.5) > lim) e--;
    for (i = 0; i < n; i++) beta[i] = (int32_t)floor(B[i] * ldexp(1.0, e) + 0.5);
    return e;
}

/* ------------------------------------------------------------ segments */

typedef struct cand { uint32_t step, bias; double R, D; } cand;

typedef struct vtab {
    double energy;
    uint32_t ncand;
    cand c[MAXC];
    double Rb[NB], Db[NB];
} vtab;

typedef struct segment {
    uint32_t t0, L, n, U, K;
    int32_t *T;          /* V x 3L grid trajectories: T[v*3L + a*L + t] */
    int32_t *mean;       /* 3L */
    double mean_bits;
    double *B, *eig;     /* K x n, K */
    vtab *tab;
    double total_energy, rest_energy;
    double t_cov, t_eig, t_tab;
    int32_t *mu;         /* V x 3: each vertex's own mean over the segment (vertex centring), or 0 */
    uint32_t nmu;
    cand mucand[48];     /* its quantizer steps: D (weighted by L), R */
} segment;

static int vcenter = 0;  /* --vertex-centring: subtract each vertex's mean position over the segment too */

static int variant3;     /* current variant: 1 = 3S, 0 = S */

/* unit u: 3S: vertex u, mean offset 0; S: (vertex u/3, axis u%3) */
static const int32_t *unit_traj(const segment *s, uint32_t u) { return s->T + (size_t)u * s->n; }
static const int32_t *unit_mean(const segment *s, uint32_t u) { return variant3 ? s->mean : s->mean + (u % 3) * s->L; }
/* the vertex mean of unit u at trajectory index i, from the array mu (V x 3) */
static int32_t unit_mu(const segment *s, const int32_t *mu, uint32_t u, uint32_t i) { return variant3 ? mu[3 * u + i / s->L] : mu[u]; }

/* The vertex means' step at lambda: -1 when there is no vertex centring. */
static int choose_mu(const segment *s, double lambda, double *D, double *R)
{
    uint32_t d;
    int best = -1;
    double jb = 1e300;
    *D = *R = 0;
    for (d = 0; d < s->nmu; d++) {
        const double J = s->mucand[d].D + lambda * s->mucand[d].R;
        if (J < jb) { jb = J; best = (int)d; }
    }
    if (best >= 0) { *D = s->mucand[best].D; *R = s->mucand[best].R; }
    return best;
}

static int32_t round_div(int32_t x, uint32_t step)
{
    const int64_t m = x < 0 ? -(int64_t)x : x, q = (m + step / 2) / step;
    return (int32_t)(x < 0 ? -q : q);
}

static void build_segment(segment *s, uint32_t t0, uint32_t L, uint32_t Kmax)
{
    const uint32_t n = variant3 ? 3 * L : L, U = variant3 ? V : 3 * V, R = 32;
    uint32_t v, a, t, u, i, j, r;
    double *C, *X, *coef, tt;
    int32_t *scr = xmalloc((V + 3 * L + 8) * sizeof(int32_t)), *q = xmalloc(3 * (size_t)V * sizeof(int32_t));
    memset(s, 0, sizeof *s);
    s->t0 = t0; s->L = L; s->n = n; s->U = U; s->K = Kmax < n ? Kmax : n;
    s->T = xmalloc((size_t)V * 3 * L * sizeof(int32_t));
    for (t = 0; t < L; t++)
        for (v = 0; v < V; v++)
            for (a = 0; a < 3; a++) s->T[(size_t)v * 3 * L + a * L + t] = grid_xyz[((size_t)(t0 + t) * V + v) * 3 + a];
    s->mean = xmalloc(3 * L * sizeof(int32_t));
    for (i = 0; i < 3 * L; i++) {
        int64_t sum = 0;
        for (v = 0; v < V; v++) sum += s->T[(size_t)v * 3 * L + i];
        s->mean[i] = (int32_t)floor((double)sum / V + 0.5);
    }
    s->mean_bits = 0;
    for (a = 0; a < 3; a++) s->mean_bits += diff_bits(s->mean + a * L, L, scr);
    s->mu = xcalloc(3 * (size_t)V, sizeof(int32_t));
    s->nmu = 0;
    if (vcenter) {
        int di;
        uint32_t prev = 0;
        for (v = 0; v < V; v++)
            for (a = 0; a < 3; a++) {
                int64_t sum = 0;
                for (t = 0; t < L; t++) sum += s->T[(size_t)v * 3 * L + a * L + t] - s->mean[a * L + t];
                s->mu[3 * v + a] = (int32_t)floor((double)sum / L + 0.5);
            }
        for (di = 0; di < 4 * 17 && s->nmu < 48; di += 2) {
            const uint32_t step = (uint32_t)floor(pow(2.0, di / 4.0) + 0.5);
            cand *cd;
            uint32_t nz = 0;
            if (step == prev) continue;
            prev = step;
            cd = s->mucand + s->nmu++;
            cd->step = step; cd->bias = 0; cd->D = 0; cd->R = 0;
            for (a = 0; a < 3; a++) {
                for (v = 0; v < V; v++) {
                    const int32_t x = s->mu[3 * v + a], qq = round_div(x, step);
                    const double e = (double)x - (double)qq * step;
                    q[v] = qq;
                    nz += qq != 0;
                    cd->D += L * e * e;
                }
                cd->R += array_bits(q, 1, scr);
            }
            if (!nz) break;
        }
    }
    /* covariance of the centred trajectories */
    tt = now();
    C = xcalloc((size_t)n * n, sizeof(double));
    X = xmalloc((size_t)R * n * sizeof(double));
    s->total_energy = 0;
    for (u = 0; u < U; u += R) {
        uint32_t rows = U - u < R ? U - u : R;
        for (r = 0; r < rows; r++) {
            const int32_t *p = unit_traj(s, u + r), *m = unit_mean(s, u + r);
            for (i = 0; i < n; i++) {
                X[(size_t)r * n + i] = (double)p[i] - m[i] - unit_mu(s, s->mu, u + r, i);
                s->total_energy += X[(size_t)r * n + i] * X[(size_t)r * n + i];
            }
        }
        cov_accumulate(C, X, rows, n);
    }
    symmetrize(C, n);
    s->t_cov = now() - tt;
    tt = now();
    s->B = xmalloc((size_t)s->K * n * sizeof(double));
    s->eig = xmalloc(s->K * sizeof(double));
    eigen_ql(C, n, s->K, s->B, s->eig);
    s->t_eig = now() - tt;
    free(C);
    /* open-loop coefficients */
    tt = now();
    coef = xmalloc((size_t)U * s->K * sizeof(double));
    for (u = 0; u < U; u++) {
        const int32_t *p = unit_traj(s, u), *m = unit_mean(s, u);
        for (i = 0; i < n; i++) X[i] = (double)p[i] - m[i] - unit_mu(s, s->mu, u, i);
        for (j = 0; j < s->K; j++) {
            const double *b = s->B + (size_t)j * n;
            double c = 0;
            for (i = 0; i < n; i++) c += X[i] * b[i];
            coef[(size_t)u * s->K + j] = c;
        }
    }
    free(X);
    s->tab = xcalloc(s->K, sizeof(vtab));
    s->rest_energy = s->total_energy;
    for (j = 0; j < s->K; j++) {
        vtab *tb = s->tab + j;
        double e = 0, prev_step = 0;
        int32_t *beta = xmalloc(n * sizeof(int32_t));
        int bb, di;
        for (u = 0; u < U; u++) e += coef[(size_t)u * s->K + j] * coef[(size_t)u * s->K + j];
        tb->energy = e;
        s->rest_energy -= e;
        for (bb = 0; bb < NB; bb++) {
            const double *B = s->B + (size_t)j * n;
            int ex = basis_fixed(B, n, BMIN + bb, beta);
            double dot = 0, nn = 0, sc = ldexp(1.0, -ex);
            tb->Rb[bb] = 0;
            for (a = 0; a < n / L; a++) tb->Rb[bb] += diff_bits(beta + a * L, L, scr);
            for (i = 0; i < n; i++) { dot += B[i] * beta[i] * sc; nn += (beta[i] * sc) * (beta[i] * sc); }
            tb->Db[bb] = e * (1.0 - dot * dot / nn);
            if (tb->Db[bb] < 0) tb->Db[bb] = 0;
        }
        free(beta);
        tb->ncand = 0;
        for (di = 0; di < 4 * 24 && tb->ncand < MAXC; di++) {
            uint32_t step = (uint32_t)floor(pow(2.0, di / 4.0) + 0.5), nz = 0, bias;
            double sume = 0, sume2 = 0, d0 = 0, off, D, Rt = 0;
            cand *cd;
            if ((double)step == prev_step) continue;
            prev_step = step;
            for (u = 0; u < U; u++) {
                const double c = coef[(size_t)u * s->K + j];
                const int32_t qq = quant(c, step);
                q[u] = qq;
                if (qq) {
                    double er = fabs(c) - (double)(qq < 0 ? -qq : qq) * step;
                    sume += er; sume2 += er * er; nz++;
                } else d0 += c * c;
            }
            if (!nz) break;
            {
                double bf = floor(16.0 * sume / ((double)nz * step) + 0.5);
                bias = step <= 1 ? 0 : (bf < 0 ? 0u : bf > 15 ? 15u : (uint32_t)bf);
            }
            off = (double)(((uint64_t)step * bias) >> 4);
            D = d0 + sume2 - 2.0 * off * sume + nz * off * off;
            if (variant3) Rt = array_bits(q, j == 0, scr);
            else {
                int32_t *tmp = xmalloc(V * sizeof(int32_t));
                for (a = 0; a < 3; a++) {
                    for (v = 0; v < V; v++) tmp[v] = q[3 * v + a];
                    Rt += array_bits(tmp, 0, scr);
                }
                free(tmp);
            }
            cd = tb->c + tb->ncand++;
            cd->step = step; cd->bias = bias; cd->R = Rt; cd->D = D;
        }
    }
    s->t_tab = now() - tt;
    free(coef); free(scr); free(q);
}

static void free_segment(segment *s)
{
    free(s->T); free(s->mean); free(s->B); free(s->eig); free(s->tab); free(s->mu);
}

/* The choice for one vector at lambda: -1 dropped, else the candidate index; *bsel
 * the precision index. force_b < 0: free. */
static int choose(const vtab *tb, double lambda, int force_b, int *bsel, double *D, double *R)
{
    uint32_t d;
    int b, bestd = -1, bestb = 0;
    double jd = 1e300, jb = 1e300;
    for (d = 0; d < tb->ncand; d++) {
        double J = tb->c[d].D + lambda * tb->c[d].R;
        if (J < jd) { jd = J; bestd = (int)d; }
    }
    for (b = 0; b < NB; b++) {
        double J;
        if (force_b >= 0 && b != force_b) continue;
        J = tb->Db[b] + lambda * tb->Rb[b];
        if (J < jb) { jb = J; bestb = b; }
    }
    *bsel = bestb;
    if (bestd < 0 || jd + jb + lambda * VEC_HDR_BITS >= tb->energy) { *D = tb->energy; *R = 0; return -1; }
    *D = tb->c[bestd].D + tb->Db[bestb];
    *R = tb->c[bestd].R + tb->Rb[bestb] + VEC_HDR_BITS;
    return bestd;
}

/* per segment: 30 bytes (chunk framing, index, frame count, K, E, the vertex means'
 * step, range coder flush) and the kept-vector mask; the kept vectors' 7 bytes are counted apart */
static double seg_header_bits(const segment *s) { return 8.0 * (30 + (s->K + 7) / 8); }

typedef struct point {
    double lambda, bpvf, kg_model, kg, bits_basis, bits_mean, bits_coef, bits_hdr, k_avg, b_avg;
    int bfirst[4];   /* b of the first segment's vectors 0..3 (0: dropped) */
    double acc_max;  /* largest |sum_j c_j beta'_j[i]| of the reconstruction */
    int E_max;
} point;

/* Codes every segment for real at lambda; recon: F x V x 3 ints. */
static point code_real(segment *segs, uint32_t nseg, double lambda, int force_b, int32_t *recon, double dev2)
{
    point pt;
    uint32_t si, j, u, i, a, v;
    double kept_total = 0, b_total = 0, Dmodel = 0;
    memset(&pt, 0, sizeof pt);
    pt.lambda = lambda;
    for (si = 0; si < nseg; si++) {
        segment *s = segs + si;
        const uint32_t n = s->n, L = s->L, U = s->U;
        uint32_t kept = 0, *idx = xmalloc(s->K * sizeof(uint32_t)), *step = xmalloc(s->K * sizeof(uint32_t));
        uint32_t *bias = xmalloc(s->K * sizeof(uint32_t));
        int *ex = xmalloc(s->K * sizeof(int)), E = 1;
        int32_t *beta = xmalloc((size_t)s->K * n * sizeof(int32_t)), *scr = xmalloc((V + n + 8) * sizeof(int32_t));
        int32_t *q = xmalloc((size_t)s->K * U * sizeof(int32_t)), *chat = xmalloc((size_t)s->K * sizeof(int32_t));
        double *Bh = xmalloc((size_t)s->K * n * sizeof(double)), *nrm = xmalloc(s->K * sizeof(double)), *r = xmalloc(n * sizeof(double));
        int32_t *muq = xcalloc(3 * (size_t)V, sizeof(int32_t));
        Dmodel += s->rest_energy;
        {
            double Dm, Rm;
            const int dm = choose_mu(s, lambda, &Dm, &Rm);
            if (dm >= 0) {
                const uint32_t st = s->mucand[dm].step;
                int32_t *tmp = xmalloc(V * sizeof(int32_t));
                Dmodel += Dm;
                for (a = 0; a < 3; a++) {
                    for (v = 0; v < V; v++) { tmp[v] = round_div(s->mu[3 * v + a], st); muq[3 * v + a] = tmp[v] * (int32_t)st; }
                    pt.bits_mean += array_bits(tmp, 1, scr);
                }
                free(tmp);
            }
        }
        for (j = 0; j < s->K; j++) {
            int bs, d;
            double D, R;
            d = choose(s->tab + j, lambda, force_b, &bs, &D, &R);
            Dmodel += D;
            if (si == 0 && j < 4) pt.bfirst[j] = d < 0 ? 0 : BMIN + bs;
            if (d < 0) continue;
            idx[kept] = j; step[kept] = s->tab[j].c[d].step; bias[kept] = s->tab[j].c[d].bias;
            ex[kept] = basis_fixed(s->B + (size_t)j * n, n, BMIN + bs, beta + (size_t)kept * n);
            for (a = 0; a < n / L; a++) pt.bits_basis += diff_bits(beta + (size_t)kept * n + a * L, L, scr);
            if (ex[kept] > E) E = ex[kept];
            b_total += BMIN + bs;
            kept++;
        }
        kept_total += kept;
        for (j = 0; j < kept; j++) {
            double nn = 0;
            for (i = 0; i < n; i++) {
                beta[(size_t)j * n + i] *= (int32_t)1 << (E - ex[j]);   /* beta' */
                Bh[(size_t)j * n + i] = ldexp((double)beta[(size_t)j * n + i], -E);
                nn += Bh[(size_t)j * n + i] * Bh[(size_t)j * n + i];
            }
            nrm[j] = nn;
        }
        pt.bits_mean += s->mean_bits;
        pt.bits_hdr += seg_header_bits(s) + VEC_HDR_BITS * kept;
        /* closed loop per unit, then the integer reconstruction */
        for (u = 0; u < U; u++) {
            const int32_t *p = unit_traj(s, u), *m = unit_mean(s, u);
            const uint32_t vv = variant3 ? u : u / 3, aa = variant3 ? 0 : u % 3;
            for (i = 0; i < n; i++) r[i] = (double)p[i] - m[i] - unit_mu(s, muq, u, i);
            for (j = 0; j < kept; j++) {
                const double *b = Bh + (size_t)j * n;
                double c = 0;
                int32_t qq, ch;
                for (i = 0; i < n; i++) c += r[i] * b[i];
                qq = quant(c / nrm[j], step[j]);
                ch = dequant(qq, step[j], bias[j]);
                q[(size_t)j * U + u] = qq;
                chat[j] = ch;
                if (ch) for (i = 0; i < n; i++) r[i] -= ch * b[i];
            }
            for (i = 0; i < n; i++) {
                int64_t acc = 0;
                uint32_t t, ax;
                for (j = 0; j < kept; j++) acc += (int64_t)chat[j] * beta[(size_t)j * n + i];
                if ((acc < 0 ? -acc : acc) > pt.acc_max) pt.acc_max = (double)(acc < 0 ? -acc : acc);
                if (variant3) { ax = i / L; t = i % L; } else { ax = aa; t = i; }
                recon[((size_t)(s->t0 + t) * V + vv) * 3 + ax] = m[i] + unit_mu(s, muq, u, i) + round_shift(acc, (unsigned)E);
            }
        }
        for (j = 0; j < kept; j++) {
            if (variant3) pt.bits_coef += array_bits(q + (size_t)j * U, idx[j] == 0, scr);
            else {
                int32_t *tmp = xmalloc(V * sizeof(int32_t));
                for (a = 0; a < 3; a++) {
                    for (v = 0; v < V; v++) tmp[v] = q[(size_t)j * U + 3 * v + a];
                    pt.bits_coef += array_bits(tmp, 0, scr);
                }
                free(tmp);
            }
        }
        if (E > pt.E_max) pt.E_max = E;
        free(muq);
        free(idx); free(step); free(bias); free(ex); free(beta); free(scr); free(q); free(chat); free(Bh); free(nrm); free(r);
    }
    {
        metrics mt;
        metrics_result mr;
        float *f = xmalloc((size_t)V * 3 * sizeof(float));
        uint32_t t;
        metrics_init(&mt, V);
        for (t = 0; t < F; t++) {
            ml_grid_dequantize(&grid, recon + (size_t)t * V * 3, V, f);
            metrics_add_frame(&mt, orig + (size_t)t * V * 3, f);
        }
        metrics_get(&mt, &mr);
        free(f);
        pt.kg = mr.kg_error_percent;
    }
    pt.kg_model = 100.0 * sqrt((Dmodel + F * (double)V * 3.0 / 12.0) * (double)grid.step * grid.step / dev2);
    pt.k_avg = kept_total / nseg;
    pt.b_avg = kept_total ? b_total / kept_total : 0;
    pt.bpvf = (pt.bits_basis + pt.bits_mean + pt.bits_coef + pt.bits_hdr + 8.0 * fixed_bytes) / ((double)V * F);
    return pt;
}

/* bpvf at KG target on the lower envelope (points sorted by rate, each kept when
 * its KG is below every cheaper one's), log-log between neighbours. flag 1: the
 * cheapest point already meets the target (its bpvf), 2: none does (the largest). */
static double bpvf_at(const point *p, int np, double kg, int *flag)
{
    int i, j, ne = 0, *ord = xmalloc((size_t)(np + 1) * sizeof(int)), *env = xmalloc((size_t)(np + 1) * sizeof(int));
    double best = -1;
    *flag = 0;
    for (i = 0; i < np; i++) ord[i] = i;
    for (i = 1; i < np; i++)
        for (j = i; j > 0 && p[ord[j]].bpvf < p[ord[j - 1]].bpvf; j--) { int x = ord[j]; ord[j] = ord[j - 1]; ord[j - 1] = x; }
    for (i = 0; i < np; i++)
        if (!ne || p[ord[i]].kg < p[env[ne - 1]].kg) env[ne++] = ord[i];
    if (!ne) best = 0;
    else if (p[env[0]].kg <= kg) { best = p[env[0]].bpvf; *flag = 1; }
    else if (p[env[ne - 1]].kg > kg) { best = p[env[ne - 1]].bpvf; *flag = 2; }
    else
        for (i = 0; i + 1 < ne; i++) {
            const point *a = p + env[i], *b = p + env[i + 1];
            if (a->kg >= kg && b->kg <= kg) {
                best = exp(log(a->bpvf) + (log(b->bpvf) - log(a->bpvf)) * (log(kg) - log(a->kg)) / (log(b->kg) - log(a->kg)));
                break;
            }
        }
    free(ord); free(env);
    return best;
}

/* ------------------------------------------------------------ setup */

typedef struct mem { unsigned char *d; size_t n, cap; } mem;

static int mem_write(void *u, const void *data, size_t size)
{
    mem *m = (mem *)u;
    if (m->n + size > m->cap) {
        size_t cap = m->cap ? m->cap * 2 : 1 << 20;
        while (cap < m->n + size) cap *= 2;
        if (!(m->d = (unsigned char *)realloc(m->d, cap))) return 1;
        m->cap = cap;
    }
    memcpy(m->d + m->n, data, size);
    m->n += size;
    return 0;
}

static double gop_bytes;
static void on_chunk(void *user, const char type[4], uint64_t offset, uint32_t payload_size)
{
    (void)user; (void)offset;
    if (!memcmp(type, "GOPD", 4)) gop_bytes += payload_size + 12.0;
}

/* Fixed bytes (everything but GOP chunks) of a real default encode. */
static double real_fixed_bytes(const float *seq_in, uint32_t nv, const uint32_t *tri, uint32_t ntri, uint32_t nf)
{
    ml_encoder_config cfg;
    ml_encoder *e;
    ml_decoder_config dc;
    ml_decoder *d;
    mem m = {NULL, 0, 0};
    size_t pos = 0, used;
    uint32_t t;
    float *f = xmalloc((size_t)nv * 12);
    ml_encoder_config_default(&cfg);
    cfg.write = mem_write; cfg.write_user = &m; cfg.frame_count = nf;
    if (ml_encoder_create(&cfg, nv, tri, ntri, &e) != ML_OK) { fprintf(stderr, "encoder create failed\n"); exit(1); }
    for (t = 0; t < nf; t++) ml_encoder_push_frame(e, seq_in + (size_t)t * nv * 3);
    ml_encoder_finish(e);
    ml_encoder_destroy(e);
    ml_decoder_config_default(&dc);
    dc.on_chunk = on_chunk;
    gop_bytes = 0;
    ml_decoder_create(&dc, &d);
    while (pos < m.n) {
        if (ml_decoder_push(d, m.d + pos, m.n - pos, &used) < 0) break;
        pos += used;
        while (ml_decoder_pull_frame(d, f, NULL) == ML_OK) {}
        if (!used) break;
    }
    ml_decoder_destroy(d);
    free(f);
    free(m.d);
    return (double)m.n - gop_bytes;
}

/* ------------------------------------------------------------ decode speed */

static void decode_speed(uint32_t Sreq)
{
    const uint32_t L = Sreq && Sreq < F ? Sreq : F, ks[5] = {8, 16, 32, 64, 128};
    int vi, ki;
    float *out = xmalloc((size_t)V * L * 3 * sizeof(float)), *src = xmalloc((size_t)V * L * 3 * sizeof(float));
    double tm, tmem = 1e30;
    int rep, reps;
    memset(src, 1, (size_t)V * L * 12);
    reps = (int)(2e7 / ((double)V * L)) + 1;
    for (rep = 0; rep < 5; rep++) {
        int k2;
        tm = now();
        for (k2 = 0; k2 < reps; k2++) { memcpy(out, src, (size_t)V * L * 12); src[k2 % 7] += out[(k2 * 13) % 11]; }
        tm = (now() - tm) / reps;
        if (tm < tmem) tmem = tm;
    }
    printf("decode speed, segment of %u frames, %u vertices: memcpy of the output %.1f M vertex-frames/s\n",
           L, V, V * (double)L / tmem / 1e6);
    printf("M vertex-frames/s (fraction of memcpy): frame-major per-coordinate dot, int64 | the same, 32-bit wrapping |\n"
           "vertex-major row updates over the trajectory, int64 | the same, 32-bit wrapping\n");
    printf("| variant | k | dot int64 | dot int32 wrap | rows int64 | rows int32 wrap |\n|---|---|---|---|---|---|\n");
    for (vi = 1; vi >= 0; vi--) {
        segment s;
        variant3 = vi;
        build_segment(&s, 0, L, 128);
        for (ki = 0; ki < 5 && ks[ki] <= s.K; ki++) {
            const uint32_t k = ks[ki], n = s.n, U = s.U;
            int32_t *bT = xmalloc((size_t)n * k * sizeof(int32_t)), *c = xmalloc((size_t)U * k * sizeof(int32_t));
            int32_t *mean = s.mean;
            uint32_t i, j, u, t, v, a;
            const unsigned E = 12;
            double best = 1e30, best4 = 1e30, ck = 0;
            for (j = 0; j < k; j++) {
                int32_t *beta = xmalloc(n * sizeof(int32_t));
                basis_fixed(s.B + (size_t)j * n, n, 16, beta);
                for (i = 0; i < n; i++) bT[(size_t)i * k + j] = beta[i] / 16;   /* about 2^11: sums stay below 2^31 */
                free(beta);
            }
            for (u = 0; u < U; u++)
                for (j = 0; j < k; j++) c[(size_t)u * k + j] = (int32_t)((u * 2654435761u + j * 40503u) % 2001) - 1000;
            for (rep = 0; rep < 3; rep++) {
                tm = now();
                /* the decode loop: frame by frame, vertex by vertex, a k-term dot
                 * product per coordinate, then the grid to float */
                for (t = 0; t < L; t++) {
                    float *o = out + (size_t)t * V * 3;
                    for (v = 0; v < V; v++)
                        for (a = 0; a < 3; a++) {
                            const int32_t *cv = c + (size_t)(variant3 ? v : 3 * v + a) * k;
                            const uint32_t row = variant3 ? a * L + t : t;
                            const int32_t *b = bT + (size_t)row * k;
                            int64_t acc = 0;
                            int32_t g;
                            for (j = 0; j < k; j++) acc += (int64_t)cv[j] * b[j];
                            g = mean[a * L + t] + round_shift(acc, E);
                            o[3 * v + a] = (float)((double)grid.origin[a] + (double)g * grid.step);
                        }
                }
                tm = now() - tm;
                if (tm < best) best = tm;
            }
            for (i = 0; i < (uint32_t)V * L * 3; i += 97) ck += out[i];
            /* frame by frame with 32-bit wrapping accumulators: per frame the
             * k x 3 slice of the basis, per vertex three k-term sums */
            {
                int32_t *slice = xmalloc((size_t)k * 3 * sizeof(int32_t));
                double ck4 = 0;
                for (rep = 0; rep < 3; rep++) {
                    tm = now();
                    for (t = 0; t < L; t++) {
                        float *o = out + (size_t)t * V * 3;
                        int32_t mt[3];
                        for (a = 0; a < 3; a++) {
                            const uint32_t row = variant3 ? a * L + t : t;
                            mt[a] = mean[a * L + t];
                            for (j = 0; j < k; j++) slice[a * k + j] = bT[(size_t)row * k + j];
                        }
                        for (v = 0; v < V; v++)
                            for (a = 0; a < 3; a++) {
                                const int32_t *cv = c + (size_t)(variant3 ? v : 3 * v + a) * k, *b = slice + a * k;
                                uint32_t w = 0;
                                int64_t sv;
                                for (j = 0; j < k; j++) w += (uint32_t)cv[j] * (uint32_t)b[j];
                                sv = w < 0x80000000u ? (int64_t)w : (int64_t)w - ((int64_t)1 << 32);
                                o[3 * v + a] = (float)((double)grid.origin[a] + (double)(mt[a] + round_shift(sv, E)) * grid.step);
                            }
                    }
                    tm = now() - tm;
                    if (tm < best4) best4 = tm;
                }
                for (i = 0; i < (uint32_t)V * L * 3; i += 97) ck4 += out[i];
                if (fabs(ck4 - ck) > 1e-3 * fabs(ck)) fprintf(stderr, "warning: frame-major int32 checksum differs\n");
                free(slice);
            }
            /* the same product vertex by vertex as row updates (axpy over the
             * trajectory), int64 accumulators, then with 32-bit wrapping
             * accumulators (exact when the encoder keeps |sum| < 2^31) */
            {
                const uint32_t per = variant3 ? 1 : 3, nn = n;
                int32_t *brow = xmalloc((size_t)k * nn * sizeof(int32_t));
                int64_t *acc = xmalloc(nn * sizeof(int64_t));
                uint32_t *acc32 = xmalloc(nn * sizeof(uint32_t));
                double best2 = 1e30, best3 = 1e30, ck2 = 0, ck3 = 0;
                int pass;
                for (j = 0; j < k; j++) for (i = 0; i < nn; i++) brow[(size_t)j * nn + i] = bT[(size_t)i * k + j];
                for (pass = 0; pass < 2; pass++)
                    for (rep = 0; rep < 3; rep++) {
                        tm = now();
                        for (v = 0; v < V; v++)
                            for (a = 0; a < per; a++) {
                                const int32_t *cv = c + (size_t)(variant3 ? v : 3 * v + a) * k;
                                const int32_t *mn = mean + (variant3 ? 0 : a * L);
                                if (pass == 0) {
                                    memset(acc, 0, nn * sizeof(int64_t));
                                    for (j = 0; j < k; j++) {
                                        const int64_t cj = cv[j];
                                        const int32_t *b = brow + (size_t)j * nn;
                                        for (i = 0; i < nn; i++) acc[i] += cj * b[i];
                                    }
                                    for (i = 0; i < nn; i++) {
                                        const uint32_t ax = variant3 ? i / L : a, tt = variant3 ? i % L : i;
                                        const int32_t g = mn[i] + round_shift(acc[i], E);
                                        out[((size_t)tt * V + v) * 3 + ax] = (float)((double)grid.origin[ax] + (double)g * grid.step);
                                    }
                                } else {
                                    memset(acc32, 0, nn * sizeof(uint32_t));
                                    for (j = 0; j < k; j++) {
                                        const uint32_t cj = (uint32_t)cv[j];
                                        const int32_t *b = brow + (size_t)j * nn;
                                        for (i = 0; i < nn; i++) acc32[i] += cj * (uint32_t)b[i];
                                    }
                                    for (i = 0; i < nn; i++) {
                                        const uint32_t ax = variant3 ? i / L : a, tt = variant3 ? i % L : i;
                                        const uint32_t w = acc32[i];
                                        const int64_t sv = w < 0x80000000u ? (int64_t)w : (int64_t)w - ((int64_t)1 << 32);
                                        const int32_t g = mn[i] + round_shift(sv, E);
                                        out[((size_t)tt * V + v) * 3 + ax] = (float)((double)grid.origin[ax] + (double)g * grid.step);
                                    }
                                }
                            }
                        tm = now() - tm;
                        if (pass == 0 && tm < best2) best2 = tm;
                        if (pass == 1 && tm < best3) best3 = tm;
                        for (i = 0; i < (uint32_t)V * L * 3; i += 97) { if (pass == 0) ck2 += out[i]; else ck3 += out[i]; }
                    }
                printf("| %s | %u | %.1f (%.3f) | %.1f (%.3f) | %.1f (%.3f) | %.1f (%.3f) |   (checksums %.6g %.6g %.6g)\n", vi ? "3S" : "S", k,
                       V * (double)L / best / 1e6, tmem / best, V * (double)L / best4 / 1e6, tmem / best4,
                       V * (double)L / best2 / 1e6, tmem / best2,
                       V * (double)L / best3 / 1e6, tmem / best3, ck, ck2 / 3, ck3 / 3);
                free(brow); free(acc); free(acc32);
            }
            free(bT); free(c);
        }
        free_segment(&s);
    }
    free(out); free(src);
}

/* ------------------------------------------------------------ solver timing */

static void timing(uint32_t Vt, const uint32_t *Slist, int ns)
{
    int si;
    printf("eigen timing, V = %u (the sequence tiled; frames ping-pong), seconds on this machine\n", Vt);
    printf("| S | variant | n | covariance s | tridiagonal QL s | Jacobi s (sweeps) | projection k=32 s |\n|---|---|---|---|---|---|---|\n");
    for (si = 0; si < ns; si++) {
        const uint32_t S = Slist[si];
        int vi;
        for (vi = 1; vi >= 0; vi--) {
            const uint32_t n = vi ? 3 * S : S, U = vi ? Vt : 3 * Vt, R = 32;
            double *C = xcalloc((size_t)n * n, sizeof(double)), *C2, *X = xmalloc((size_t)R * n * sizeof(double));
            double *B = xmalloc((size_t)n * n * sizeof(double)), *val = xmalloc(n * sizeof(double));
            double tc, tq, tj = -1, tp, sink = 0;
            int sweeps = 0;
            uint32_t u, r, i, j;
            tc = now();
            for (u = 0; u < U; u += R) {
                uint32_t rows = U - u < R ? U - u : R;
                for (r = 0; r < rows; r++) {
                    const uint32_t uu = u + r, v = (vi ? uu : uu / 3) % V, copy = (vi ? uu : uu / 3) / V;
                    for (i = 0; i < n; i++) {
                        const uint32_t a = vi ? i / S : uu % 3, tt = vi ? i % S : i;
                        const uint32_t period = 2 * F - 2, ph = (tt + 7 * copy) % (period ? period : 1), f = ph < F ? ph : period - ph;
                        X[(size_t)r * n + i] = (double)grid_xyz[((size_t)f * V + v) * 3 + a] + 37.0 * copy;
                    }
                }
                cov_accumulate(C, X, rows, n);
            }
            symmetrize(C, n);
            tc = now() - tc;
            C2 = xmalloc((size_t)n * n * sizeof(double));
            memcpy(C2, C, (size_t)n * n * sizeof(double));
            tq = now();
            eigen_ql(C, n, n < 64 ? n : 64, B, val);
            tq = now() - tq;
            if (n <= 400) {
                double *W = xmalloc((size_t)n * n * sizeof(double)), *jv = xmalloc(n * sizeof(double)), mx = 0;
                tj = now();
                sweeps = eigen_jacobi(C2, n, W, jv);
                tj = now() - tj;
                for (i = 0; i < n; i++) if (jv[i] > mx) mx = jv[i];
                if (fabs(mx - val[0]) > 1e-6 * fabs(val[0])) fprintf(stderr, "warning: Jacobi %g vs QL %g\n", mx, val[0]);
                free(W); free(jv);
            }
            free(C2);
            /* projection of every unit onto 32 vectors (the coefficients) */
            tp = now();
            for (u = 0; u < U; u++) {
                const uint32_t v = (vi ? u : u / 3) % V;
                for (i = 0; i < n; i++) X[i] = (double)grid_xyz[((size_t)(i % F) * V + v) * 3 + (vi ? i / S % 3 : u % 3)];
                for (j = 0; j < 32 && j < n; j++) {
                    const double *b = B + (size_t)j * n;
                    double c = 0;
                    for (i = 0; i < n; i++) c += X[i] * b[i];
                    sink += c;
                }
            }
            tp = now() - tp;
            if (tj >= 0) printf("| %u | %s | %u | %.2f | %.3f | %.2f (%d) | %.2f |\n", S, vi ? "3S" : "S", n, tc, tq, tj, sweeps, tp);
            else printf("| %u | %s | %u | %.2f | %.3f | not run | %.2f |\n", S, vi ? "3S" : "S", n, tc, tq, tp);
            if (sink == 12345.678) printf(" ");
            free(C); free(X); free(B); free(val);
        }
    }
}

/* ------------------------------------------------------------ main */

int main(int argc, char **argv)
{
    const char *in = NULL, *topo = NULL;
    uint32_t Slist[8] = {0, 64, 128, 256}, Kmax3 = 100000, KmaxS = 100000, ntri, t, v, Vt = 100000;
    int ns = 4, vmask = 3, force_b = -1, quiet = 0, do_decode = 0, do_timing = 0, i;
    seq_reader *rd;
    char err[512];
    const uint32_t *tri;
    float *seq;
    uint32_t cap = 64;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--topology") && i + 1 < argc) topo = argv[++i];
        else if (!strcmp(argv[i], "--segment") && i + 1 < argc) {
            char *p = argv[++i];
            ns = 0;
            while (*p && ns < 8) { Slist[ns++] = (uint32_t)strtoul(p, &p, 10); if (*p == ',') p++; else break; }
        } else if (!strcmp(argv[i], "--variant") && i + 1 < argc) {
            i++;
            vmask = !strcmp(argv[i], "3s") ? 1 : !strcmp(argv[i], "s") ? 2 : 3;
        } else if (!strcmp(argv[i], "--kmax") && i + 1 < argc) Kmax3 = KmaxS = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--bits") && i + 1 < argc) force_b = atoi(argv[++i]) - BMIN;
        else if (!strcmp(argv[i], "--vertices") && i + 1 < argc) Vt = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--quiet")) quiet = 1;
        else if (!strcmp(argv[i], "--vertex-centring")) vcenter = 1;
        else if (!strcmp(argv[i], "--decode")) do_decode = 1;
        else if (!strcmp(argv[i], "--timing")) do_timing = 1;
        else if (!in && argv[i][0] != '-') in = argv[i];
        else { in = NULL; break; }
    }
    if (!in || force_b >= NB || force_b < -1) {
        fprintf(stderr, "usage: basis_probe IN [--topology OBJ] [--segment S,...] [--variant 3s|s|both] [--kmax K]\n"
                        "                   [--bits B] [--vertex-centring] [--quiet] | --decode [--segment S] | --timing [--vertices V]\n");
        return 2;
    }
    if (seq_reader_open(in, topo, 0, &rd, err, sizeof err) != 0) { fprintf(stderr, "%s\n", err); return 1; }
    ml_coef_cost_table_init(cost_table);
    V = seq_reader_vertex_count(rd);
    tri = seq_reader_triangles(rd, &ntri);
    seq = xmalloc((size_t)cap * V * 3 * sizeof(float));
    for (F = 0;;) {
        int got;
        if (F == cap) { cap *= 2; seq = realloc(seq, (size_t)cap * V * 3 * sizeof(float)); if (!seq) return 1; }
        got = seq_reader_next(rd, seq + (size_t)F * V * 3, err, sizeof err);
        if (got < 0) { fprintf(stderr, "%s\n", err); return 1; }
        if (!got) break;
        F++;
    }
    /* the connectivity coder's traversal order and triangles, as the encoder has them */
    {
        ml_allocator al0 = {NULL, NULL, NULL}, al = ml_allocator_resolve(&al0);
        ml_buffer buf;
        ml_conn_coded conn;
        float mn[3], mx[3];
        ml_buffer_init(&buf, &al);
        if (ml_conn_encode_mesh(tri, ntri, V, 0, 0, &buf, &conn, &al) != ML_OK) { fprintf(stderr, "conn failed\n"); return 1; }
        if (!ml_adjacency_build(&adj, &al, V, conn.tri ? conn.tri : tri, ntri)) return 1;
        orig = xmalloc((size_t)F * V * 3 * sizeof(float));
        for (t = 0; t < F; t++)
            for (v = 0; v < V; v++)
                memcpy(orig + ((size_t)t * V + (conn.order ? conn.order[v] : v)) * 3, seq + ((size_t)t * V + v) * 3, 3 * sizeof(float));
        ml_conn_coded_free(&conn, &al);
        ml_buffer_free(&buf);
        ml_bounds_of(orig, V, mn, mx);
        ml_grid_from_bounds(&grid, 16, mn, mx);
        grid_xyz = xmalloc((size_t)F * V * 3 * sizeof(int32_t));
        for (t = 0; t < F; t++)
            if (!ml_grid_quantize(&grid, orig + (size_t)t * V * 3, V, grid_xyz + (size_t)t * V * 3)) { fprintf(stderr, "grid\n"); return 1; }
    }
    if (do_timing) {
        uint32_t def[2] = {128, 256};
        if (ns == 4 && Slist[0] == 0) timing(Vt, def, 2);
        else timing(Vt, Slist, ns);
    } else if (do_decode) decode_speed(ns ? Slist[0] : 128);
    else {
        fixed_bytes = real_fixed_bytes(seq, V, tri, ntri, F);
        {
            double dev2 = 0;
            int si, vi;
            int32_t *recon = xmalloc((size_t)F * V * 3 * sizeof(int32_t));
            for (t = 0; t < F; t++) {
                const float *a = orig + (size_t)t * V * 3;
                double m[3] = {0, 0, 0};
                int c;
                for (v = 0; v < V; v++) for (c = 0; c < 3; c++) m[c] += a[3 * v + c];
                for (c = 0; c < 3; c++) m[c] /= V;
                for (v = 0; v < V; v++) for (c = 0; c < 3; c++) dev2 += (a[3 * v + c] - m[c]) * (a[3 * v + c] - m[c]);
            }
            printf("# %s: %u vertices, %u frames; fixed chunks of a real encode %.0f bytes (%.4f bpvf)\n",
                   in, V, F, fixed_bytes, 8.0 * fixed_bytes / ((double)V * F));
            for (si = 0; si < ns; si++) {
                const uint32_t S = Slist[si] && Slist[si] < F ? Slist[si] : F;
                const uint32_t nseg = (F + S - 1) / S;
                if (si > 0 && S == F && (Slist[si - 1] == 0 || Slist[si - 1] >= F)) continue;   /* same as whole */
                for (vi = 1; vi >= 0; vi--) {
                    segment *segs;
                    uint32_t k, Kmax;
                    point pts[128];
                    int np = 0, li, flag;
                    double tcov = 0, teig = 0, ttab = 0, tt = now(), tr;
                    if (!((vi ? 1 : 2) & vmask)) continue;
                    variant3 = vi;
                    Kmax = vi ? Kmax3 : KmaxS;
                    segs = xcalloc(nseg, sizeof(segment));
                    for (k = 0; k < nseg; k++) {
                        const uint32_t t0 = (uint32_t)((uint64_t)F * k / nseg), t1 = (uint32_t)((uint64_t)F * (k + 1) / nseg);
                        build_segment(segs + k, t0, t1 - t0, Kmax);
                        tcov += segs[k].t_cov; teig += segs[k].t_eig; ttab += segs[k].t_tab;
                    }
                    tr = now();
                    if (!quiet) {
                        printf("\n## variant %s, S = %u (%u segments), Kmax %u%s\n", vi ? "3S" : "S", S, nseg, segs[0].K,
                               force_b >= 0 ? " (fixed basis precision)" : "");
                        printf("analysis: covariance %.2f s, eigen %.2f s, tables %.2f s\n", tcov, teig, ttab);
                        printf("| lambda | k avg | b avg | b of v0..v3 | E, log2 max acc | basis | means | coef | header+fixed | bpvf | KG model | KG real |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
                    }
                    for (li = -8; li <= 60 && np < 128; li++) {
                        const double lambda = pow(2.0, li / 2.0);
                        double Dm = 0, kgm;
                        uint32_t j;
                        point pt;
                        for (k = 0; k < nseg; k++) {
                            double Dv, Rv;
                            choose_mu(segs + k, lambda, &Dv, &Rv);
                            Dm += segs[k].rest_energy + Dv;
                            for (j = 0; j < segs[k].K; j++) { int bs; double D, R; choose(segs[k].tab + j, lambda, force_b, &bs, &D, &R); Dm += D; }
                        }
                        kgm = 100.0 * sqrt((Dm + F * (double)V * 3.0 / 12.0) * (double)grid.step * grid.step / dev2);
                        if (kgm < 0.05) continue;   /* lambda grows: the error only grows */
                        if (kgm > 3.0) break;
                        pt = code_real(segs, nseg, lambda, force_b, recon, dev2);
                        pts[np++] = pt;
                        if (!quiet) {
                            const double vf = (double)V * F;
                            printf("| %.3g | %.1f | %.1f | %d %d %d %d | %d, %.1f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f |\n", pt.lambda, pt.k_avg, pt.b_avg,
                                   pt.bfirst[0], pt.bfirst[1], pt.bfirst[2], pt.bfirst[3], pt.E_max, log2(pt.acc_max + 1),
                                   pt.bits_basis / vf, pt.bits_mean / vf, pt.bits_coef / vf, (pt.bits_hdr + 8.0 * fixed_bytes) / vf,
                                   pt.bpvf, pt.kg_model, pt.kg);
                        }
                    }
                    {
                        const double tg[3] = {1.0, 0.3, 0.1};
                        int g;
                        printf("RESULT %s S=%u variant=%s%s%s bpvf at KG 1/0.3/0.1%%:", in, S, vi ? "3S" : "S", force_b >= 0 ? " fixed-b" : "",
                               vcenter ? " vertex-centred" : "");
                        for (g = 0; g < 3; g++) {
                            double b = bpvf_at(pts, np, tg[g], &flag);
                            printf(" %s%.3f", flag == 1 ? "<=" : flag == 2 ? ">" : "", b);
                        }
                        printf("   (analysis %.1f s, %d coded points %.1f s)\n", tr - tt, np, now() - tr);
                    }
                    for (k = 0; k < nseg; k++) free_segment(segs + k);
                    free(segs);
                }
            }
            free(recon);
        }
    }
    {
        ml_allocator al0 = {NULL, NULL, NULL}, al = ml_allocator_resolve(&al0);
        ml_adjacency_free(&adj, &al);
    }
    seq_reader_close(rd);
    free(seq); free(orig); free(grid_xyz);
    return 0;
}
