/* Lagrangian bit allocation over subbands (Payan & Antonini section V): for a
 * multiplier lambda each subband takes the candidate step minimising
 *     w_b * SSE_b(step) + lambda * bits_b(step),
 * and lambda is found by bisection (in log scale) so that the total weighted
 * distortion, or the total rate, meets a target. Subbands are independent given
 * lambda, so the search costs (subbands x candidates) per bisection step. */
#ifndef ML_BIT_ALLOCATION_H
#define ML_BIT_ALLOCATION_H

#include <stdint.h>
#include "rd_curve.h"

typedef struct ml_alloc_result {
    double lambda;
    double bits;        /* estimated */
    double wsse;        /* estimated weighted squared error */
} ml_alloc_result;

/* choice[i] receives the chosen candidate index of subband i. */
void ml_alloc_at_lambda(const ml_rd_curve *curves, const double *weights, uint32_t n,
                        double lambda, uint32_t *choice, ml_alloc_result *r);

/* ml_alloc_at_lambda at each of L lambdas, adding each
 * allocation's totals to bits[l] and wsse[l] (bits may be NULL): the same choices
 * and the same sums to the bit, computed a candidate at a time over all the lambdas
 * (independent comparisons, which pipeline and vectorise, where one lambda at a
 * time is a chain of dependent ones). */
void ml_alloc_grid_add(const ml_rd_curve *curves, const double *weights, uint32_t n, const double *lambdas,
                       uint32_t L, double *bits, double *wsse);

/* The allocation with the largest total rate whose weighted distortion stays at or
 * below target_wsse (the coarsest if none does). */
void ml_alloc_for_distortion(const ml_rd_curve *curves, const double *weights, uint32_t n,
                             double target_wsse, uint32_t *choice, ml_alloc_result *r);

/* The allocation with the smallest distortion whose estimated rate stays at or
 * below target_bits (the coarsest if none does). */
void ml_alloc_for_rate(const ml_rd_curve *curves, const double *weights, uint32_t n,
                       double target_bits, uint32_t *choice, ml_alloc_result *r);

/* Greedy fine-tuning after a Lagrangian choice, for targets the ladder's steps
 * cannot meet closely with one slope: fill_rate moves single subbands one step
 * finer, the best distortion gain per bit first, while the rate stays within
 * target_bits; fill_distortion moves them one step coarser, the most bits saved
 * per unit of distortion first, while the distortion stays within target_wsse. */
void ml_alloc_fill_rate(const ml_rd_curve *curves, const double *weights, uint32_t n,
                        double target_bits, uint32_t *choice, ml_alloc_result *r);
void ml_alloc_fill_distortion(const ml_rd_curve *curves, const double *weights, uint32_t n,
                              double target_wsse, uint32_t *choice, ml_alloc_result *r);

#endif
