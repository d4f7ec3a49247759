/* The basis encoder's closed loop, one vector's step (ml_basis_coefficients): the
 * residual after the decoder's reconstruction of vectors 0..j, and its dot product
 * with vector j + 1. Encoder only: the decoder never runs it. A plain kernel and,
 * where the processor has it, an AVX2 one; both compute the same integers. */
#ifndef ML_BASIS_RESIDUAL_H
#define ML_BASIS_RESIDUAL_H

#include <stdint.h>

/* The fixed-point pieces the closed loop shares with the reconstruction
 * (basis_transform.c): residual entries are clamped to +-ML_BASIS_RESIDUAL_MAX. */
#define ML_BASIS_RESIDUAL_MAX ((int64_t)1 << 26)

/* The signed value of u modulo 2^64 (two's complement, without an
 * implementation-defined conversion). */
static inline int64_t ml_to_signed64(uint64_t u)
{
    return u < ((uint64_t)1 << 63) ? (int64_t)u : -(int64_t)(~u) - 1;
}

/* floor(A / 2^E), A = (acc + floor(2^E / 2)) mod 2^64 as a signed value (E < 64). */
static inline int64_t ml_basis_shift_acc(uint64_t acc, uint32_t E)
{
    const uint64_t sign = (uint64_t)1 << 63, a = acc + (((uint64_t)1 << E) >> 1);
    return ml_to_signed64(((a ^ sign) >> E) - (sign >> E));
}

/* For i < n: acc[i] += ch * bs[i] (modulo 2^64); y = floor(A / 2^E) for A the signed
 * value of (acc[i] + floor(2^E / 2)) mod 2^64, clamped to +-2^32; r[i] = d[i] - y
 * clamped to +-2^26 (d[i] within it). Returns the sum of r[i] * next[i] (next is a
 * sent vector beta_{j+1}, |next[i]| < 2^15, so with |r| <= 2^26 and n <= 768 the sum
 * fits 64 bits). E < 64. isa: 0 the plain kernel, 1 the AVX2 one (only where
 * ml_cpu_avx2() says so), 2 the AVX-512F one (only where ml_cpu_avx512f() says so);
 * a build without the kernels takes the plain one. */
int64_t ml_basis_residual_update(uint64_t *acc, int32_t *r, const int32_t *d, const int32_t *bs, int32_t ch,
                                 uint32_t E, const int32_t *next, uint32_t n, int isa);

/* The fastest isa of ml_basis_residual_update this build and processor run. */
int ml_basis_residual_isa(void);

#endif
