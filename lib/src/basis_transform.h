/* The adaptive temporal basis mode's transform (issue 7; a draft for format
 * version 3, spec/format.md section 14): the basis
 * in fixed point, the encoder's coefficients against it, and the decoder's integer
 * reconstruction.
 *
 * A segment of S frames is the mean trajectory mean[0..n) (n = 3S, index
 * i = a * S + t) plus k basis vectors. Vector j is sent as b_j bits (4..16), an
 * exponent e_j (0..31) and n integers beta_j[i], |beta_j[i]| <= 2^(b_j-1) - 1, and
 * stands for beta_j / 2^e_j. With E = max_j e_j (0 when k = 0) the decoder uses
 * the scaled vectors B'_j[i] = beta_j[i] * 2^(E - e_j), valid only when
 * b_j + E - e_j <= 31 for every j (so |B'_j[i]| < 2^30); a segment breaking a rule
 * is invalid. Vertex v, with the dequantized coefficients c_j(v), is
 *
 *   acc   = sum_j c_j(v) * B'_j[i]           modulo 2^64 (two's complement)
 *   r     = floor(A / 2^E), A = (acc + floor(2^E / 2)) mod 2^64 as a signed value
 *   x_v[i] = clamp(mean[i] + r, -(2^24 - 1), 2^24 - 1)
 *
 * defined for any input (hostile streams included); the clamp never acts on a
 * stream a conforming encoder writes and is counted, so a decoder can report it. */
#ifndef ML_BASIS_TRANSFORM_H
#define ML_BASIS_TRANSFORM_H

#include <stddef.h>
#include <stdint.h>
#include "memory.h"
#include "basis_form16.h"

#define ML_BASIS_BITS_MIN 4
#define ML_BASIS_BITS_MAX 16
#define ML_BASIS_EXP_MAX 31
#define ML_BASIS_SCALED_BITS 31          /* b_j + E - e_j <= 31 */
#define ML_BASIS_GRID_MAX ((1 << 24) - 1) /* reconstructed |x| <= this */
#define ML_BASIS_COEF_MAX ((1 << 30) - 1) /* encoder coefficients are clamped to this */

/* Fixed point of the unit vector u (n doubles, finite) at `bits` bits (4..16):
 * beta[i] = floor(u[i] * 2^e + 1/2) with e the largest exponent in 0..31 such that
 * every |beta[i]| <= 2^(bits-1) - 1. Returns e. For a unit vector with n <= 3072,
 * e <= bits + 5 and e >= bits - 2, so b_j + E - e_j <= 23 always holds. */
int ml_basis_quantize_vector(const double *u, uint32_t n, uint32_t bits, int32_t *beta);

/* A segment's basis as the decoder uses it. */
typedef struct ml_basis {
    uint32_t frames;      /* S >= 1 */
    uint32_t n;           /* 3 S */
    uint32_t count;       /* k, 0..n */
    uint32_t shift;       /* E */
    int32_t *mean;        /* n */
    int32_t *scaled;      /* k x n, row j = B'_j */
    int32_t *beta;        /* k x n, as sent (the encoder's projections use it) */
    uint8_t *exps;        /* k: e_j */
    int64_t *norm2;       /* k: sum_i beta_j[i]^2 */
    uint32_t *scaled_max; /* k: max_i |B'_j[i]| */
    int form16;           /* 1: form 1 (ml_basis_form16): scaled holds W, shift G, and
                           * the coefficients are in units of step / 2^u, sums wrap
                           * modulo 2^32 */
} ml_basis;

/* Checks the fields and builds the scaled vectors: S frames (1..1024), k vectors
 * beta (k x n), bits[j] in 4..16, exps[j] in 0..31, |beta_j[i]| <= 2^(bits[j]-1) - 1,
 * bits[j] + E - exps[j] <= 31, |mean[i]| <= 2^24 - 1. Returns ML_OK,
 * ML_ERR_CORRUPT when a rule fails (an invalid stream), ML_ERR_OUT_OF_MEMORY.
 * The inputs are copied. */
int ml_basis_init(ml_basis *b, const ml_allocator *a, uint32_t S, uint32_t k, const int32_t *mean,
                  const int32_t *beta, const uint8_t *bits, const uint8_t *exps);
void ml_basis_free(ml_basis *b, const ml_allocator *a);

/* Turns an ml_basis_init'ed basis into form 1 (spec/format.md 14.3.1) with the
 * vectors' steps, u (0..4) and h (0..31): scaled becomes
 * W_j[i] = floor((step_j B'_j[i] + floor(2^h / 2)) / 2^h), shift G = E + u - h.
 * Returns ML_OK, or ML_ERR_CORRUPT (and the basis is unchanged) when a |W| passes
 * 32767 or G is outside 1..31. */
int ml_basis_form16(ml_basis *b, const uint32_t *steps, uint32_t u, uint32_t h);

/* Form 1's coefficient of a quantized value q with the vector's bias (0..15):
 * 0 for 0, else sign(q) (|q| 2^u + floor(bias 2^u / 16)). Written as selects the
 * compilers make without branches (a decoded value's sign and zeroness are
 * unpredictable: the branches were a third of the segment's parse). */
static inline int32_t ml_basis_form16_coef(int32_t q, uint32_t u, uint32_t bias)
{
    const uint32_t o = (bias << u) >> 4;
    const uint32_t m = q < 0 ? 0u - (uint32_t)q : (uint32_t)q;
    const int32_t c = (int32_t)((m << u) + (o & (0u - (uint32_t)(m != 0))));
    return q < 0 ? -c : c;
}
/* The largest |q| form 1 takes with u and the bias. */
static inline uint32_t ml_basis_form16_limit(uint32_t u, uint32_t bias)
{
    return (uint32_t)(ML_F16_MAX - (int32_t)((bias << u) >> 4)) >> u;
}

/* ---- encoder: coefficients ---- */

/* The dead-zone quantizer of one vector's coefficients (quantizer.h). */
typedef struct ml_basis_quant {
    uint32_t step;      /* 1..ML_STEP_MAX */
    uint32_t rounding;  /* encoder rounding, e.g. floor(step * 6 / 16) */
    uint32_t offset;    /* ml_dequant_offset(step, bias) */
    uint32_t bias;      /* 0..15, and u: form 1's coefficient (ml_basis_form16_coef) */
    uint32_t form16_u;
} ml_basis_quant;

/* The centred trajectories (frames minus the mean trajectory, in 64 bits) of vertices
 * v0 .. v0 + nb - 1, row r (n = 3S values, ax * S + t) for vertex v0 + r, read frame
 * by frame: a frame's vertices are contiguous, so a block of vertices reads each
 * frame once where one vertex at a time takes a cache miss per value. The encoder's
 * projections work through blocks of ML_BASIS_BLOCK vertices. */
#define ML_BASIS_BLOCK 16u
void ml_basis_centred_block(const int32_t *frames, uint32_t V, uint32_t S, const int32_t *mean, uint32_t v0,
                            uint32_t nb, int64_t *out);

/* Coefficients of every vertex of the segment (frames as in basis_pca.h, V vertices)
 * for the first k vectors of b (k <= b->count), out[j * V + v].
 * The projection of a residual r (n integers) on vector j is computed exactly in
 * integers: c = round(2^e_j * sum_i r[i] beta_j[i] / sum_i beta_j[i]^2) (the
 * least-squares coefficient against beta_j / 2^e_j; half away from zero; 0 for a
 * zero vector), clamped to +-ML_BASIS_COEF_MAX; residual entries are clamped to
 * +-2^26 first (only reachable with degenerate quantizers), so every sum fits
 * 64 bits. The result is the same on every platform.
 * quant NULL (open loop): r = x_v - mean for every vector, out = c (unquantized).
 * quant given (closed loop, as the probe recommends): vector by vector, out = the
 * quantized q = ml_quantize(c, step, rounding), and the residual becomes
 * x_v - mean - (the decoder's reconstruction from the dequantized q of vectors
 * 0..j), exactly the decoder's formula. Returns ML_OK, ML_ERR_OUT_OF_MEMORY,
 * ML_ERR_INVALID_ARGUMENT (k > count). */
int ml_basis_coefficients(const ml_allocator *a, const ml_basis *b, const int32_t *frames, uint32_t V,
                          uint32_t k, const ml_basis_quant *quant, int32_t *out);

/* ---- decoder: reconstruction ---- */

/* The scalar reference: the formula above value by value, frames t0 <= t < t1
 * (t1 <= S) of all V vertices into out[((t - t0) * V + v) * 3 + a], with the k
 * dequantized coefficient arrays coef[j * stride + v] (any int32 values). Returns
 * the number of values clamped. */
uint64_t ml_basis_reconstruct_reference(const ml_basis *b, const int32_t *coef, size_t stride, uint32_t V,
                                        uint32_t t0, uint32_t t1, int32_t *out);

/* The fast path: per segment, a plan checks a bound on |acc| once,
 * bound = sum_j max_v |c_j(v)| * max_i |B'_j[i]| + floor(2^E / 2), and picks
 *   ML_BASIS_PATH_32:     bound < 2^31: 32-bit wrapping sums, exact;
 *   ML_BASIS_PATH_DOUBLE: bound < 2^53: sums in double, every one exact;
 *   ML_BASIS_PATH_64:     otherwise, 64-bit wrapping sums (always the formula);
 * lays the coefficients (vertex-blocked) and the basis out once in that path's
 * type, then reconstructs any frame range from them in register blocks of
 * vertices x axes x frames. Output and clamp count equal the reference's for every
 * input. Reconstructing several frames per call (ML_BASIS_BATCH) is what lets a
 * block of coefficients serve several frames from L1. */
enum { ML_BASIS_PATH_64 = 0, ML_BASIS_PATH_DOUBLE = 1, ML_BASIS_PATH_32 = 2, ML_BASIS_PATH_16 = 3 };
#define ML_BASIS_BATCH 8   /* frames a decoder reconstructs per call */

typedef struct ml_basis_plan {
    const ml_basis *basis;
    const int32_t *coef;
    size_t stride;
    uint32_t V;
    int path;             /* the fastest exact path; a caller may set a slower one */
    int isa;              /* the double path's kernel: 0 the build's own, 1 AVX2 + FMA,
                           * 2 AVX-512 (x86, chosen by the processor); a caller may
                           * lower it, as path */
    int layout_path;      /* the path and isa scratch is laid out for */
    int layout_isa;
    uint64_t bound;       /* saturated at 2^63 */
    int exact_shift;      /* the double path may shift by a lifted truncation:
                           * bound < 2^(30+E), bound + 2^(30+E) < 2^53 */
    void *scratch;        /* the basis (6 S k 8-byte slots), one block of coefficients
                           * for the double path (16 k doubles), then, for the
                           * integer paths, all of them blocked (16 ceil(V / 16) k
                           * 8-byte slots) */
    uint64_t *basis_slots;
    double *cblock;       /* the double path's block being computed */
    uint64_t *coef_slots; /* NULL when only the double path may run */
    ml_form16_plan f16;   /* form 1: its own layout (path ML_BASIS_PATH_16, the only one) */
} ml_basis_plan;

/* One pass over the k x V coefficients, one over the basis. Returns ML_OK or
 * ML_ERR_OUT_OF_MEMORY. coef must stay valid while the plan is used. */
int ml_basis_plan_init(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, const int32_t *coef,
                       size_t stride, uint32_t V);
/* As ml_basis_plan_init, with room for a caller to choose any path (tests and
 * benchmarks): a plan from ml_basis_plan_init whose path was set to an integer one
 * it has no room for reconstructs by the reference's loop. */
int ml_basis_plan_init_all_paths(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, const int32_t *coef,
                                 size_t stride, uint32_t V);
/* The plan of a basis in the 16-bit form (b->form16) from its coefficient pairs
 * (ml_form16_pairs_alloc, filled by ml_form16_pairs_put), which it takes (freed with
 * the plan, or on failure): the k x V int32 coefficients are never needed. */
int ml_basis_plan_init_pairs(ml_basis_plan *p, const ml_allocator *a, const ml_basis *b, uint32_t *cp, uint32_t V);
void ml_basis_plan_free(ml_basis_plan *p, const ml_allocator *a);
/* As ml_basis_reconstruct_reference, by the plan's path (when the caller changed
 * p->path, the operands are laid out again first). */
uint64_t ml_basis_reconstruct(ml_basis_plan *p, uint32_t t0, uint32_t t1, int32_t *out);

#endif
