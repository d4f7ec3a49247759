/* The BSEG chunk (basis_segment.h; spec/format.md section 14). */
#include "basis_segment.h"

#include <math.h>
#include <string.h>

#include "basis_pca.h"
#include "basis_project.h"
#include "bytes.h"
#include "coef_coder.h"
#include "cpu_features.h"
#include "predict_plan.h"
#include "quantizer.h"
#include "range_coder.h"
#include "rd_curve.h"

/* ------------------------------------------------------------------ decoder */

ml_status ml_bseg_parse_fixed(const uint8_t *p, uint32_t size, uint32_t version, ml_bseg_fixed *f)
{
    f->fixed = version >= 6 ? ML_BSEG_FIXED_V6 : ML_BSEG_FIXED;
    if (size < f->fixed) return ML_ERR_CORRUPT;
    f->gop_index = ml_get_u32(p);
    f->first_frame = ml_get_u32(p + 4);
    f->frames = ml_get_u16(p + 8);
    f->count = ml_get_u16(p + 10);
    f->form = f->u = f->h = 0;
    if (version >= 6) {
        /* version 6: the form (0 exact, 1 the 16-bit one) and its shifts */
        f->form = p[12];
        f->h = p[13] & 31u;
        f->u = p[13] >> 5;
        if (f->form > 1 || (f->form == 0 && p[13] != 0) || f->u > 4) return ML_ERR_CORRUPT;
    }
    if (f->frames < 1 || f->frames > ML_BSEG_MAX_FRAMES || f->count > 3 * f->frames) return ML_ERR_CORRUPT;
    /* the table, then at least the coded data's first byte */
    if ((uint64_t)f->fixed + (uint64_t)f->count * ML_BSEG_ENTRY_MIN + 1 > size) return ML_ERR_CORRUPT;
    return ML_OK;
}

/* ml_bseg_decode and ml_bseg_decode_rows: the coefficients into *coef_out (rows
 * NULL) or to rows, one row at a time. */
static ml_status bseg_decode(const ml_allocator *a, const uint8_t *p, uint32_t size, const ml_bseg_fixed *f,
                             uint32_t V, const ml_adjacency *adj, ml_basis *basis, int32_t **coef_out,
                             const ml_bseg_rows *rows)
{
    const uint32_t S = f->frames, k = f->count, n = 3 * S;
    uint8_t *bits = NULL, *exps = NULL, *bias = NULL;
    uint32_t *step = NULL, *offset = NULL, j, i, v, E = 0;
    int32_t *mean = NULL, *beta = NULL, *coef = NULL, *tmp = NULL, *x3 = NULL;
    ml_reader r;
    ml_range_decoder rc;
    ml_coef_model model;
    ml_status s = ML_ERR_CORRUPT;
    if (coef_out) *coef_out = NULL;
    memset(basis, 0, sizeof(*basis));
    if ((uint64_t)k * V > (uint64_t)((size_t)-1) / 8) return ML_ERR_OUT_OF_MEMORY;
    bits = (uint8_t *)ml_alloc_array(a, k + 1, 1);
    exps = (uint8_t *)ml_alloc_array(a, k + 1, 1);
    step = (uint32_t *)ml_alloc_array(a, k + 1, sizeof(uint32_t));
    offset = (uint32_t *)ml_alloc_array(a, k + 1, sizeof(uint32_t));
    bias = (uint8_t *)ml_alloc_array(a, k + 1, 1);
    if (!bits || !exps || !step || !offset || !bias) { s = ML_ERR_OUT_OF_MEMORY; goto done; }
    ml_reader_init(&r, p, size);
    r.pos = f->fixed;
    for (j = 0; j < k; j++) {
        const uint32_t packed = ml_read_u16(&r), b = (packed & 15u) + 4u, e = (packed >> 4) & 31u;
        step[j] = ml_read_varint(&r);
        bias[j] = ml_read_u8(&r);
        if (r.failed || (packed >> 9) || b > ML_BASIS_BITS_MAX || step[j] < 1 || step[j] > ML_STEP_MAX || bias[j] > 15)
            goto done;
        bits[j] = (uint8_t)b;
        exps[j] = (uint8_t)e;
        offset[j] = ml_dequant_offset(step[j], bias[j]);
        if (e > E) E = e;
    }
    for (j = 0; j < k; j++)
        if (bits[j] + E - exps[j] > ML_BASIS_SCALED_BITS) goto done;
    if (r.pos >= size || p[r.pos] != 0) goto done;   /* the encoder's initial cache byte */
    mean = (int32_t *)ml_alloc_array(a, n, sizeof(int32_t));
    beta = (int32_t *)ml_alloc_array(a, (size_t)k * n + 1, sizeof(int32_t));
    /* with rows, one row at a time */
    coef = (int32_t *)ml_alloc_array(a, (size_t)(rows ? 1 : k) * V + 1, sizeof(int32_t));
    tmp = (int32_t *)ml_alloc_array(a, n, sizeof(int32_t));
    /* three rows interleaved (and the vector undo's fourth lane read past the last) */
    x3 = k > 3 ? (int32_t *)ml_alloc_array(a, 3 * (size_t)V + 1, sizeof(int32_t)) : NULL;
    if (!mean || !beta || !coef || !tmp || (k > 3 && !x3)) { s = ML_ERR_OUT_OF_MEMORY; goto done; }
    ml_rdec_init(&rc, p + r.pos, size - r.pos);
    /* 1. the mean trajectory: temporal differences per axis block */
    for (i = 0; i < 3; i++) {
        int64_t acc = 0;
        uint32_t t;
        ml_coef_model_init(&model);
        if (!ml_coef_decode(&rc, &model, tmp, 1, S)) goto done;
        for (t = 0; t < S; t++) {
            acc += tmp[t];
            if (acc > ML_BASIS_GRID_MAX || acc < -(int64_t)ML_BASIS_GRID_MAX) goto done;
            mean[i * S + t] = (int32_t)acc;
        }
    }
    /* 2. the basis: temporal differences restarting at each axis block */
    for (j = 0; j < k; j++) {
        const int64_t lim = ((int64_t)1 << (bits[j] - 1)) - 1;
        int32_t *bj = beta + (size_t)j * n;
        int64_t acc = 0;
        uint32_t at = 0;   /* i % S */
        ml_coef_model_init(&model);
        if (!ml_coef_decode(&rc, &model, tmp, 1, n)) goto done;
        for (i = 0; i < n; i++) {
            /* (a counter, not i % S: a division per value was 5% of cow's decode) */
            acc = (at == 0 ? 0 : acc) + tmp[i];
            if (++at == S) at = 0;
            if (acc > lim || acc < -lim) goto done;
            bj[i] = (int32_t)acc;
        }
    }
    /* 3. the coefficients: spatial prediction residuals, chained for vector 0 */
    for (j = 0; j < k;) {
        const ml_predict_plan *plan = ml_predict_plan_of(adj, V);
        uint32_t lim3[3], g, c;
        for (g = 0; g < 3 && j + g < k; g++)
            lim3[g] = f->form ? ml_basis_form16_limit(f->u, bias[j + g]) : ml_dequant_limit(step[j + g], offset[j + g]);
        if (plan && j > 0 && j + 3 <= k && x3 && ml_predict_plan_applies(lim3)) {
            /* three unchained rows at once, interleaved as a frame's axes are: the
             * plan's vector undo takes them together where one row at a time waits
             * on each vertex's value before the next */
            for (g = 0; g < 3; g++) {
                ml_coef_model_init(&model);
                if (!ml_coef_decode(&rc, &model, x3 + g, 3, V)) goto done;
            }
            if (!ml_predict_plan_undo3(plan, adj, x3, 0, lim3)) goto done;
            c = 3;
        } else {
            int32_t *x = coef + (rows ? 0 : (size_t)j * V);
            ml_coef_model_init(&model);
            if (!ml_coef_decode(&rc, &model, x, 1, V)) goto done;
            if (plan) {
                if (!ml_predict_plan_undo1(plan, adj, x, j == 0, lim3[0])) goto done;
            } else {
                for (v = 0; v < V; v++) {
                    const int64_t q = (int64_t)x[v] + ml_predict(adj, x, 1, v, j == 0);
                    if (q > (int64_t)lim3[0] || q < -(int64_t)lim3[0]) goto done;
                    x[v] = (int32_t)q;
                }
            }
            c = 1;
        }
        for (g = 0; g < c; g++, j++) {
            /* the row's constants in locals: the stores to x could alias them */
            int32_t *x = coef + (rows ? 0 : (size_t)j * V);
            const uint32_t u = f->u, bj = bias[j], sj = step[j], oj = offset[j];
            if (c == 3) {
                const int32_t *from = x3 + g;
                if (f->form)
                    for (v = 0; v < V; v++) x[v] = ml_basis_form16_coef(from[3 * (size_t)v], u, bj);
                else
                    for (v = 0; v < V; v++) x[v] = ml_dequantize(from[3 * (size_t)v], sj, oj);
            } else if (f->form) {
                for (v = 0; v < V; v++) x[v] = ml_basis_form16_coef(x[v], u, bj);
            } else {
                for (v = 0; v < V; v++) x[v] = ml_dequantize(x[v], sj, oj);
            }
            if (rows && !rows->put(rows->user, j, x)) { s = ML_ERR_OUT_OF_MEMORY; goto done; }
        }
    }
    if (rc.overrun != 0 || rc.pos != rc.size) goto done;
    s = ml_basis_init(basis, a, S, k, mean, beta, bits, exps);
    if (s == ML_OK && f->form && (s = (ml_status)ml_basis_form16(basis, step, f->u, f->h)) != ML_OK)
        ml_basis_free(basis, a);
    if (s == ML_OK && coef_out) { *coef_out = coef; coef = NULL; }
done:
    ml_free(a, bits); ml_free(a, exps); ml_free(a, step); ml_free(a, offset); ml_free(a, bias);
    ml_free(a, mean); ml_free(a, beta); ml_free(a, coef); ml_free(a, tmp); ml_free(a, x3);
    return s;
}

ml_status ml_bseg_decode(const ml_allocator *a, const uint8_t *p, uint32_t size, const ml_bseg_fixed *f,
                         uint32_t V, const ml_adjacency *adj, ml_basis *basis, int32_t **coef_out)
{
    return bseg_decode(a, p, size, f, V, adj, basis, coef_out, NULL);
}

ml_status ml_bseg_decode_rows(const ml_allocator *a, const uint8_t *p, uint32_t size, const ml_bseg_fixed *f,
                              uint32_t V, const ml_adjacency *adj, ml_basis *basis, const ml_bseg_rows *rows)
{
    return bseg_decode(a, p, size, f, V, adj, basis, NULL, rows);
}

/* ------------------------------------------------------------------ encoder */

#define NB (ML_BASIS_BITS_MAX - ML_BASIS_BITS_MIN + 1)
#define ML_BSEG_COV_VERTICES 16384u   /* vertices the covariance sums at most */
#define MAXC 96

typedef struct bcand { uint32_t step, bias; double R, D; } bcand;

typedef struct bvec {
    double energy;          /* sum over the vertices of the open-loop coefficient squared
                             * (the eigenvalue until the table is built) */
    uint32_t ncand;
    bcand c[MAXC];          /* quantizer steps, increasing */
    double Rb[NB], Db[NB];  /* basis precision b = 4 + index: bits and modelled error */
    double fit[NB];         /* ... and the share of the vector's energy its fixed point keeps */
    double rb_min;          /* the fewest bits any precision takes */
} bvec;

/* The vectors' coefficient tables are built lazily, as a prefix in eigenvalue
 * order: a vector whose energy is below lambda times the bits of its cheapest
 * basis and header can never be kept at lambda (keeping it costs more than the
 * error it removes), so at the slopes a lossy target asks for the small
 * eigenvalues (most of them: cow keeps 43 of 612 at KG 1%, 245 at 0.03%) need no
 * projection and no table. */
struct ml_bseg_enc {
    ml_allocator a;
    const int32_t *frames;
    const ml_adjacency *adj;
    const float *cost_table;
    uint32_t V, S, n, K;     /* K candidate vectors */
    uint32_t built;          /* tables of vectors 0 .. built-1 are complete */
    int failed;              /* a lazy build ran out of memory */
    int32_t *mean;
    double mean_bits;
    double *vec;             /* K x n unit eigenvectors */
    bvec *tab;
    double rest;             /* energy outside the candidates */
    int32_t *q, *res, *beta; /* scratch: V, max(V, n), n */
    int no_form16;           /* always form 0 (ml_bseg_enc_no_form16) */
    int v5;                  /* the payload of versions 3 to 5 (ml_bseg_enc_v5) */
};

void ml_bseg_enc_no_form16(ml_bseg_enc *s) { s->no_form16 = 1; }
void ml_bseg_enc_v5(ml_bseg_enc *s) { s->no_form16 = 1; s->v5 = 1; }

void ml_bseg_enc_free(ml_bseg_enc *s)
{
    ml_allocator a;
    if (!s) return;
    a = s->a;
    ml_free(&a, s->mean);
    ml_free(&a, s->vec);
    ml_free(&a, s->tab);
    ml_free(&a, s->q);
    ml_free(&a, s->res);
    ml_free(&a, s->beta);
    ml_free(&a, s);
}

static double fresh_cost(const float *table, const int32_t *v, uint32_t n)
{
    ml_coef_model m;
    ml_coef_model_init(&m);
    return ml_coef_cost(&m, table, v, 1, n, 1, 0);
}

/* beta's temporal differences within each axis block (S values each). */
static void block_diffs(const int32_t *x, uint32_t n, uint32_t S, int32_t *d)
{
    uint32_t i;
    for (i = 0; i < n; i++) d[i] = x[i] - (i % S ? x[i - 1] : 0);
}

static uint32_t varint_size(uint32_t v)
{
    uint32_t s = 1;
    while (v >= 0x80) { v >>= 7; s++; }
    return s;
}

/* Vector j's basis in fixed point at every precision: its bits and how much of the
 * vector's direction it keeps (no coefficient is needed). */
static void basis_costs(ml_bseg_enc *s, uint32_t j)
{
    const uint32_t n = s->n;
    const double *u = s->vec + (size_t)j * n;
    bvec *tb = s->tab + j;
    uint32_t i, b;
    tb->rb_min = 1e300;
    for (b = 0; b < NB; b++) {
        const int ex = ml_basis_quantize_vector(u, n, ML_BASIS_BITS_MIN + b, s->beta);
        const double sc = ldexp(1.0, -ex);
        double dot = 0.0, nn = 0.0;
        for (i = 0; i < n; i++) { dot += u[i] * s->beta[i] * sc; nn += (s->beta[i] * sc) * (s->beta[i] * sc); }
        block_diffs(s->beta, n, s->S, s->res);
        tb->Rb[b] = fresh_cost(s->cost_table, s->res, n);
        tb->fit[b] = nn > 0.0 ? dot * dot / nn : -1.0;
        if (tb->Rb[b] < tb->rb_min) tb->rb_min = tb->Rb[b];
    }
}

/* Vector j's table from its open-loop coefficients c (V values). */
static void coef_table(ml_bseg_enc *s, uint32_t j, const float *c)
{
    const uint32_t V = s->V;
    const ml_predict_plan *plan = ml_predict_plan_of(s->adj, V);
    bvec *tb = s->tab + j;
    int32_t *q = s->q, *res = s->res;
    uint32_t v, b, prev = 0;
    int di;
    double e = 0.0;
    for (v = 0; v < V; v++) e += (double)c[v] * c[v];
    tb->energy = e;
    for (b = 0; b < NB; b++) {
        tb->Db[b] = tb->fit[b] >= 0.0 ? e * (1.0 - tb->fit[b]) : e;
        if (tb->Db[b] < 0.0) tb->Db[b] = 0.0;
    }
    tb->ncand = 0;
    for (di = 0; di < 4 * 24 && tb->ncand < MAXC; di++) {
        const uint32_t step = (uint32_t)floor(pow(2.0, di / 4.0) + 0.5);
        const double rnd = (double)(((uint64_t)step * ML_HIGH_ROUNDING_16) >> 4);
        double sume = 0.0, sume2 = 0.0, d0 = 0.0, off, bf;
        uint32_t nz = 0, bias;
        bcand *cd;
        if (step == prev || step > ML_STEP_MAX) continue;
        prev = step;
        for (v = 0; v < V; v++) {
            const double x = c[v], m = fabs(x), qm = floor((m + rnd) / step);
            q[v] = (int32_t)(x < 0 ? -qm : qm);
            if (qm > 0) {
                const double er = m - qm * step;
                sume += er; sume2 += er * er; nz++;
            } else {
                d0 += x * x;
            }
        }
        if (!nz) break;
        bf = floor(16.0 * sume / ((double)nz * step) + 0.5);
        bias = step <= 1 ? 0u : bf < 0 ? 0u : bf > 15 ? 15u : (uint32_t)bf;
        off = (double)(((uint64_t)step * bias) >> 4);
        if (plan) ml_predict_plan_residuals1(plan, s->adj, q, j == 0, res);
        else
            for (v = 0; v < V; v++) res[v] = q[v] - ml_predict(s->adj, q, 1, v, j == 0);
        cd = tb->c + tb->ncand++;
        cd->step = step;
        cd->bias = bias;
        cd->D = d0 + sume2 - 2.0 * off * sume + nz * off * off;
        cd->R = fresh_cost(s->cost_table, res, V);
    }
}

/* Can vector j be kept at lambda? Never when its energy is at most lambda times the
 * bits of its cheapest basis and smallest header (choose() drops it then, whatever
 * its coefficients cost); the eigenvalue stands in for the energy with a margin for
 * the open-loop coefficients' float rounding. */
static int may_keep(const ml_bseg_enc *s, uint32_t j, double lambda)
{
    const bvec *tb = s->tab + j;
    return tb->energy * 1.01 + 1.0 > lambda * (tb->rb_min + 8.0 * 4);
}

#define ML_BSEG_BUILD_AHEAD 8u

/* build_prefix hands the projections a block of trajectories at a time */
typedef char ml_block_fits_projection[ML_BASIS_BLOCK <= ML_BASIS_PROJECT_ROWS ? 1 : -1];

/* Builds the tables of vectors built .. J-1: their open-loop coefficients (the
 * projections of the centred trajectories, a block of vertices at a time:
 * basis_project.h), then each table. */
static int build_prefix(ml_bseg_enc *s, uint32_t J)
{
    const uint32_t V = s->V, S = s->S, n = s->n, J0 = s->built;
    const int isa = ml_cpu_avx2();
    float *coef;
    int64_t *blk;
    double *scratch;
    uint32_t v, j;
    if (J <= J0) return 1;
    if (s->failed) return 0;
    coef = (float *)ml_alloc_array(&s->a, (size_t)(J - J0) * V, sizeof(float));
    blk = (int64_t *)ml_alloc_array(&s->a, (size_t)n * ML_BASIS_BLOCK, sizeof(int64_t));
    scratch = (double *)ml_alloc_array(&s->a, ML_BASIS_PROJECT_SCRATCH(n), sizeof(double));
    if (!coef || !blk || !scratch) {
        ml_free(&s->a, coef); ml_free(&s->a, blk); ml_free(&s->a, scratch);
        s->failed = 1;
        return 0;
    }
    for (v = 0; v < V; v += ML_BASIS_BLOCK) {
        const uint32_t nb = V - v < ML_BASIS_BLOCK ? V - v : ML_BASIS_BLOCK;
        ml_basis_centred_block(s->frames, V, S, s->mean, v, nb, blk);
        ml_basis_project_block(blk, nb, n, s->vec, J0, J, coef + v, V, scratch, isa);
    }
    for (j = J0; j < J; j++) coef_table(s, j, coef + (size_t)(j - J0) * V);
    ml_free(&s->a, coef);
    ml_free(&s->a, blk);
    ml_free(&s->a, scratch);
    s->built = J;
    return 1;
}

/* The tables every vector that may be kept at lambda needs. */
static int build_for(ml_bseg_enc *s, double lambda)
{
    uint32_t j, J = s->built;
    for (j = s->built; j < s->K; j++) if (may_keep(s, j, lambda)) J = j + 1;
    /* at least ML_BSEG_BUILD_AHEAD more at a time: each build reads every vertex's
     * trajectory, and the searches ask for a vector or two at each lambda. A vector
     * built ahead goes to choose() too, which drops it unless its coefficients hold
     * more energy than may_keep's margin over the eigenvalue (a subsampled
     * covariance's estimate can be that far off; a vector kept then pays its way,
     * as with one that may_keep had built): the 9 encodes compared when this came
     * in gave the same bytes */
    if (J > s->built && J < s->built + ML_BSEG_BUILD_AHEAD)
        J = s->built + ML_BSEG_BUILD_AHEAD < s->K ? s->built + ML_BSEG_BUILD_AHEAD : s->K;
    return build_prefix(s, J);
}

ml_status ml_bseg_analyse(const ml_allocator *a, const int32_t *frames, uint32_t V, uint32_t S,
                          const ml_adjacency *adj, const float *cost_table, ml_bseg_enc **out)
{
    const uint32_t n = 3 * S;
    ml_bseg_enc *s;
    double *C = NULL, *val = NULL, total = 0.0, kept = 0.0;
    uint32_t i, j, K;
    ml_status st = ML_ERR_OUT_OF_MEMORY;
    *out = NULL;
    if (S < 1 || S > ML_BSEG_MAX_FRAMES || V < 1) return ML_ERR_INVALID_ARGUMENT;
    s = (ml_bseg_enc *)ml_alloc_zeroed(a, 1, sizeof(*s));
    if (!s) return ML_ERR_OUT_OF_MEMORY;
    s->a = *a;
    s->frames = frames;
    s->adj = adj;
    s->cost_table = cost_table;
    s->V = V; s->S = S; s->n = n;
    s->mean = (int32_t *)ml_alloc_array(a, n, sizeof(int32_t));
    C = (double *)ml_alloc_array(a, (size_t)n * n, sizeof(double));
    val = (double *)ml_alloc_array(a, n, sizeof(double));
    s->vec = (double *)ml_alloc_array(a, (size_t)n * n, sizeof(double));
    s->res = (int32_t *)ml_alloc_array(a, (V > n ? V : n), sizeof(int32_t));
    s->q = (int32_t *)ml_alloc_array(a, V, sizeof(int32_t));
    s->beta = (int32_t *)ml_alloc_array(a, n, sizeof(int32_t));
    if (!s->mean || !C || !val || !s->vec || !s->res || !s->q || !s->beta) goto fail;
    ml_basis_mean(frames, V, S, s->mean);
    for (i = 0; i < 3; i++) {
        block_diffs(s->mean + i * S, S, S, s->res);
        s->mean_bits += fresh_cost(cost_table, s->res, S);
    }
    {
        /* Large meshes: the covariance from every m-th vertex, at most
         * ML_BSEG_COV_VERTICES of them (its cost is V n^2: 34 s for 100k vertices
         * and 256 frames; every 4th vertex captured 98.3-99.6% as much energy in
         * bench/basis_bench), scaled to the whole mesh so eigenvalues stay energies */
        const uint32_t m = (V + ML_BSEG_COV_VERTICES - 1) / ML_BSEG_COV_VERTICES;
        const uint32_t summed = ml_basis_covariance(a, frames, V, S, s->mean, m, C);
        double scale;
        if (!summed) goto fail;
        scale = (double)V / (double)summed;
        for (i = 0; i < n; i++) total += C[(size_t)i * n + i];
        total *= scale;
        if ((st = ml_basis_eigen(a, C, n, n, s->vec, val)) != ML_OK) goto fail;
        for (i = 0; i < n; i++) val[i] *= scale;
    }
    st = ML_ERR_OUT_OF_MEMORY;
    /* candidates: the vectors holding at least one squared grid step of energy over
     * the whole segment (one below that never pays for its header) */
    for (K = 0; K < n && val[K] > 1.0; K++) {}
    s->K = K;
    s->tab = (bvec *)ml_alloc_zeroed(a, K + 1, sizeof(bvec));
    if (!s->tab) goto fail;
    for (j = 0; j < K; j++) {
        /* the energy of vector j's coefficients is its eigenvalue (u' C u); the
         * table, when built, sums it from the coefficients themselves */
        s->tab[j].energy = val[j];
        basis_costs(s, j);
        kept += val[j];
    }
    s->rest = total > kept ? total - kept : 0.0;
    ml_free(a, C); ml_free(a, val);
    *out = s;
    return ML_OK;
fail:
    ml_free(a, C); ml_free(a, val);
    ml_bseg_enc_free(s);
    return st;
}

/* One vector at lambda: -1 dropped, else its step candidate; *bsel its precision.
 * A vector whose table is not built cannot be kept at lambda (build_for). */
static int choose(const ml_bseg_enc *s, uint32_t j, double lambda, int *bsel, double *D, double *R)
{
    const bvec *tb = s->tab + j;
    uint32_t k;
    int b, bestc = -1, bestb = 0;
    double jc = 1e300, jb = 1e300, hdr;
    if (j >= s->built) { *bsel = 0; *D = tb->energy; *R = 0.0; return -1; }
    for (k = 0; k < tb->ncand; k++) {
        const double J = tb->c[k].D + lambda * tb->c[k].R;
        if (J < jc) { jc = J; bestc = (int)k; }
    }
    for (b = 0; b < NB; b++) {
        const double J = tb->Db[b] + lambda * tb->Rb[b];
        if (J < jb) { jb = J; bestb = b; }
    }
    *bsel = bestb;
    if (bestc < 0) { *D = tb->energy; *R = 0.0; return -1; }
    hdr = 8.0 * (3 + varint_size(tb->c[bestc].step));
    if (jc + jb + lambda * hdr >= tb->energy) { *D = tb->energy; *R = 0.0; return -1; }
    *D = tb->c[bestc].D + tb->Db[bestb];
    *R = tb->c[bestc].R + tb->Rb[bestb] + hdr;
    return bestc;
}

int ml_bseg_model(ml_bseg_enc *s, double lambda, double *distortion, double *bits, uint32_t *kept)
{
    double D = s->rest, R = 8.0 * ((s->v5 ? ML_BSEG_FIXED : ML_BSEG_FIXED_V6) + 5) + s->mean_bits;
    uint32_t j, k = 0;
    int ok = build_for(s, lambda);
    for (j = 0; j < s->K; j++) {
        double dj, rj;
        int b;
        if (choose(s, j, lambda, &b, &dj, &rj) >= 0) k++;
        D += dj;
        R += rj;
    }
    *distortion = D;
    *bits = R;
    if (kept) *kept = k;
    return ok;
}

/* Does the basis (form 0, its closed-loop q) fit form 1? u the largest that keeps
 * every |q| below form 1's limit, h the smallest that keeps every |W| <= 32767
 * (and G <= 31); then the closed loop again against the form-1 basis, and the
 * segment is reconstructed by form 1 (sums modulo 2^32), by the exact formula on
 * the same numbers, and by form 0: form 1 is taken only where the first two agree
 * on every value (no sum left 32 bits), no q met the limit, and its squared error
 * is within ML_FORM16_LOSS of form 0's (W keeps about 15 bits of the basis: at the
 * finest steps, samba at KG 0.1%, that alone would add 5%). On success *basis and
 * q are form 1's; returns 1, else 0 (basis and q as they were). */
#define ML_FORM16_LOSS 1.005

/* Is every quantized coefficient (k arrays of V) below form 1's limit with u? */
static int below_form16_limit(const int32_t *q, uint32_t V, uint32_t k, const ml_basis_quant *quant, uint32_t u)
{
    uint32_t j, v;
    for (j = 0; j < k; j++) {
        const uint32_t lim = ml_basis_form16_limit(u, quant[j].bias);
        for (v = 0; v < V; v++) {
            const int32_t x = q[(size_t)j * V + v];
            if ((uint32_t)(x < 0 ? -x : x) >= lim) return 0;
        }
    }
    return 1;
}

static int try_form16(ml_bseg_enc *s, ml_basis *basis, const int32_t *beta, const uint8_t *bits, const uint8_t *exps,
                      ml_basis_quant *quant, uint32_t k, int32_t *q, uint32_t *u_out, uint32_t *h_out)
{
    const ml_allocator *a = &s->a;
    const uint32_t V = s->V, S = s->S, E = basis->shift;
    uint32_t *steps = NULL, u, h, j, v, t;
    int32_t *q1 = NULL, *c1 = NULL, *o1 = NULL, *o0 = NULL, *c0 = NULL, *of = NULL;
    ml_basis b1, exact;
    ml_basis_plan p1, p0, pf;
    double sse1 = 0.0, sse0 = 0.0;
    int ok = 0;
    memset(&b1, 0, sizeof b1);
    memset(&p1, 0, sizeof p1);
    memset(&p0, 0, sizeof p0);
    memset(&pf, 0, sizeof pf);
    if (k == 0) return 0;
    for (u = 4; !below_form16_limit(q, V, k, quant, u); u--)
        if (u == 0) return 0;
    for (h = E + u > 31 ? E + u - 31 : 0; h < E + u; h++) {
        int fits = 1;
        for (j = 0; j < k && fits; j++) {
            const uint64_t m = (uint64_t)quant[j].step * basis->scaled_max[j] + (((uint64_t)1 << h) >> 1);
            if ((m >> h) > ML_F16_MAX) fits = 0;
        }
        if (fits) break;
    }
    if (h >= E + u) return 0;
    steps = (uint32_t *)ml_alloc_array(a, k, sizeof(uint32_t));
    q1 = (int32_t *)ml_alloc_array(a, (size_t)k * V, sizeof(int32_t));
    c1 = (int32_t *)ml_alloc_array(a, (size_t)k * V, sizeof(int32_t));
    o1 = (int32_t *)ml_alloc_array(a, (size_t)ML_BASIS_BATCH * V * 3, sizeof(int32_t));
    o0 = (int32_t *)ml_alloc_array(a, (size_t)ML_BASIS_BATCH * V * 3, sizeof(int32_t));
    of = (int32_t *)ml_alloc_array(a, (size_t)ML_BASIS_BATCH * V * 3, sizeof(int32_t));
    c0 = (int32_t *)ml_alloc_array(a, (size_t)k * V, sizeof(int32_t));
    if (!steps || !q1 || !c1 || !o1 || !o0 || !of || !c0) goto done;
    for (j = 0; j < k; j++)
        for (v = 0; v < V; v++)
            c0[(size_t)j * V + v] = ml_dequantize(q[(size_t)j * V + v], quant[j].step, quant[j].offset);
    for (j = 0; j < k; j++) { steps[j] = quant[j].step; quant[j].form16_u = u; }
    if (ml_basis_init(&b1, a, S, k, s->mean, beta, bits, exps) != ML_OK || ml_basis_form16(&b1, steps, u, h) != ML_OK)
        goto done;
    if (ml_basis_coefficients(a, &b1, s->frames, V, k, quant, q1) != ML_OK) goto done;
    if (!below_form16_limit(q1, V, k, quant, u)) goto done;
    for (j = 0; j < k; j++)
        for (v = 0; v < V; v++)
            c1[(size_t)j * V + v] = ml_basis_form16_coef(q1[(size_t)j * V + v], u, quant[j].bias);
    /* the exact sums: the same numbers through form 0's paths (64-bit or binary64),
     * by a view of b1 that shares its arrays and is marked form 0 */
    exact = b1;
    exact.form16 = 0;
    if (ml_basis_plan_init(&p1, a, &b1, c1, V, V) != ML_OK || ml_basis_plan_init(&p0, a, &exact, c1, V, V) != ML_OK ||
        ml_basis_plan_init(&pf, a, basis, c0, V, V) != ML_OK)
        goto done;
    for (t = 0; t < S; t += ML_BASIS_BATCH) {
        const uint32_t t1 = S - t < ML_BASIS_BATCH ? S : t + ML_BASIS_BATCH;
        const size_t nv = (size_t)(t1 - t) * V * 3;
        const int32_t *x = s->frames + (size_t)t * V * 3;
        size_t i;
        ml_basis_reconstruct(&p0, t, t1, o0);
        ml_basis_reconstruct(&p1, t, t1, o1);
        if (memcmp(o0, o1, nv * sizeof(int32_t)) != 0) goto done;
        ml_basis_reconstruct(&pf, t, t1, of);
        for (i = 0; i < nv; i++) {
            const double e1 = (double)o1[i] - x[i], e0 = (double)of[i] - x[i];
            sse1 += e1 * e1;
            sse0 += e0 * e0;
        }
    }
    if (sse1 > ML_FORM16_LOSS * sse0) goto done;
    ok = 1;
    ml_basis_free(basis, a);
    *basis = b1;
    memset(&b1, 0, sizeof b1);
    memcpy(q, q1, (size_t)k * V * sizeof(int32_t));
    *u_out = u;
    *h_out = h;
done:
    if (!ok) for (j = 0; j < k; j++) quant[j].form16_u = 0;
    ml_basis_plan_free(&p1, a);
    ml_basis_plan_free(&p0, a);
    ml_basis_plan_free(&pf, a);
    ml_basis_free(&b1, a);
    ml_free(a, steps); ml_free(a, q1); ml_free(a, c1); ml_free(a, o1); ml_free(a, o0); ml_free(a, of); ml_free(a, c0);
    return ok;
}

ml_status ml_bseg_encode(ml_bseg_enc *s, double lambda, uint32_t gop_index, uint32_t first_frame, ml_buffer *out)
{
    const ml_allocator *a = &s->a;
    const uint32_t V = s->V, S = s->S, n = s->n;
    uint32_t *sel = NULL, j, k = 0, i, v, form = 0, fu = 0, fh = 0;
    uint8_t *bits = NULL, *exps = NULL;
    int32_t *beta = NULL, *q = NULL, *res = NULL;
    ml_basis_quant *quant = NULL;
    ml_basis basis;
    ml_range_encoder rc;
    ml_coef_model model;
    ml_status st = ML_ERR_OUT_OF_MEMORY;
    memset(&basis, 0, sizeof(basis));
    sel = (uint32_t *)ml_alloc_array(a, s->K + 1, sizeof(uint32_t));
    bits = (uint8_t *)ml_alloc_array(a, s->K + 1, 1);
    exps = (uint8_t *)ml_alloc_array(a, s->K + 1, 1);
    quant = (ml_basis_quant *)ml_alloc_array(a, s->K + 1, sizeof(ml_basis_quant));
    beta = (int32_t *)ml_alloc_array(a, (size_t)s->K * n + 1, sizeof(int32_t));
    res = (int32_t *)ml_alloc_array(a, (V > n ? V : n), sizeof(int32_t));
    if (!sel || !bits || !exps || !quant || !beta || !res) goto done;
    if (!build_for(s, lambda)) goto done;
    for (j = 0; j < s->K; j++) {
        double dj, rj;
        int b, c = choose(s, j, lambda, &b, &dj, &rj);
        if (c < 0) continue;
        sel[k] = (uint32_t)c;
        bits[k] = (uint8_t)(ML_BASIS_BITS_MIN + b);
        exps[k] = (uint8_t)ml_basis_quantize_vector(s->vec + (size_t)j * n, n, bits[k], beta + (size_t)k * n);
        quant[k].step = s->tab[j].c[c].step;
        quant[k].rounding = (uint32_t)(((uint64_t)quant[k].step * ML_HIGH_ROUNDING_16) >> 4);
        quant[k].offset = ml_dequant_offset(quant[k].step, s->tab[j].c[c].bias);
        quant[k].bias = s->tab[j].c[c].bias;
        quant[k].form16_u = 0;
        sel[k] = s->tab[j].c[c].bias;   /* kept for the table */
        k++;
    }
    if ((st = ml_basis_init(&basis, a, S, k, s->mean, beta, bits, exps)) != ML_OK) {
        if (st == ML_ERR_CORRUPT) st = ML_ERR_INVALID_ARGUMENT;  /* not expected: the rules always hold */
        goto done;
    }
    st = ML_ERR_OUT_OF_MEMORY;
    q = (int32_t *)ml_alloc_array(a, (size_t)k * V + 1, sizeof(int32_t));
    if (!q) goto done;
    if ((st = (ml_status)ml_basis_coefficients(a, &basis, s->frames, V, k, quant, q)) != ML_OK) goto done;
    /* the 16-bit form where it fits: a decoder's reconstruction several times faster */
    if (!s->no_form16 && try_form16(s, &basis, beta, bits, exps, quant, k, q, &fu, &fh)) form = 1;
    ml_buffer_append_u32(out, gop_index);
    ml_buffer_append_u32(out, first_frame);
    ml_buffer_append_u16(out, S);
    ml_buffer_append_u16(out, k);
    if (!s->v5) {
        ml_buffer_append_u8(out, form);
        ml_buffer_append_u8(out, form ? fh | (fu << 5) : 0);
    }
    for (j = 0; j < k; j++) {
        ml_buffer_append_u16(out, (uint32_t)(bits[j] - ML_BASIS_BITS_MIN) | ((uint32_t)exps[j] << 4));
        ml_buffer_append_varint(out, quant[j].step);
        ml_buffer_append_u8(out, sel[j]);
    }
    ml_renc_init(&rc, out);
    for (i = 0; i < 3; i++) {
        block_diffs(s->mean + i * S, S, S, res);
        ml_coef_model_init(&model);
        ml_coef_encode(&rc, &model, res, 1, S);
    }
    for (j = 0; j < k; j++) {
        block_diffs(beta + (size_t)j * n, n, S, res);
        ml_coef_model_init(&model);
        ml_coef_encode(&rc, &model, res, 1, n);
    }
    for (j = 0; j < k; j++) {
        const int32_t *x = q + (size_t)j * V;
        for (v = 0; v < V; v++) res[v] = x[v] - ml_predict(s->adj, x, 1, v, j == 0);
        ml_coef_model_init(&model);
        ml_coef_encode(&rc, &model, res, 1, V);
    }
    ml_renc_flush(&rc);
    st = out->failed ? ML_ERR_OUT_OF_MEMORY : ML_OK;
done:
    ml_basis_free(&basis, a);
    ml_free(a, sel); ml_free(a, bits); ml_free(a, exps); ml_free(a, quant); ml_free(a, beta);
    ml_free(a, q); ml_free(a, res);
    return st;
}
