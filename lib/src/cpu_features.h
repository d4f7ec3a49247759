/* What the processor can run, for the kernels that dispatch at run time (the basis
 * mode's reconstructions, closed loop and projections). One place for all the
 * checks; every kernel keeps a plain path that gives the same results. */
#ifndef ML_CPU_FEATURES_H
#define ML_CPU_FEATURES_H

/* Builds where the AVX2 kernels exist beside the plain code: x86 with gcc's or
 * clang's target attribute, unless -DML_BASIS_NO_DISPATCH asks for the plain code
 * only. */
#if (defined(__x86_64__) || defined(__i386__)) && defined(__GNUC__) && !defined(ML_BASIS_NO_DISPATCH)
#define ML_CPU_DISPATCH 1
#endif

/* 1 when the processor runs AVX2 (and the build has the kernels), else 0. */
int ml_cpu_avx2(void);
/* ... AVX2 and FMA; AVX-512F (the double-path reconstruction's wider kernels). */
int ml_cpu_avx2_fma(void);
int ml_cpu_avx512f(void);
/* ... AVX-512 BW and VNNI (the 16-bit reconstruction's vpdpwssd kernel). */
int ml_cpu_avx512_vnni(void);

#endif
