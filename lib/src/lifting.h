/* Integer-to-integer temporal lifting (Calderbank, Daubechies, Sweldens & Yeo 1998)
 * of the filters [2,0], [2,2], [4,2] and [6,2] of Payan & Antonini, with whole-sample
 * symmetric extension at segment boundaries.
 *
 * One level splits a signal x[0..n) into
 *   d[k] = x[2k+1] - P(k),  P(k) = floor((sum_i c_i (x[2k-2i] + x[2k+2+2i]) + 2^(sh-1)) / 2^sh)
 *   s[k] = x[2k]   + U(k),  U(k) = floor((d[k-1] + d[k] + 2) / 4)   (update length 2; none for [2,0])
 * where an index u outside [0,n) reads x[reflect(u,n)] (see ml_reflect). Since the
 * prediction reads only even samples and the update only odd ones, and reflection
 * keeps parity, every step is exactly invertible in integers.
 *
 * Two implementations: a whole-signal reference (tests, and the definition), and
 * streaming pipelines that see frames one at a time and keep only the transform's
 * window. The streaming output equals the reference exactly (tests/test_lifting.c). */
#ifndef ML_LIFTING_H
#define ML_LIFTING_H

#include <stdint.h>
#include "meshlift.h"
#include "frame_ring.h"

typedef struct ml_filter_info {
    int predict_pairs;       /* P: taps on each side of the predicted sample */
    int32_t predict_coef[3]; /* c_0..c_{P-1} */
    int predict_shift;       /* sh */
    int has_update;          /* update length 2 (1/4 weights) */
} ml_filter_info;

/* NULL for an unknown filter id. */
const ml_filter_info *ml_filter_get(ml_filter filter);

/* Whole-sample symmetric reflection of index u into [0, n). n >= 1. */
static inline uint32_t ml_reflect(int64_t u, uint32_t n)
{
    int64_t p;
    if (n == 1) return 0;
    p = 2 * (int64_t)(n - 1);
    u %= p;
    if (u < 0) u += p;
    if (u >= (int64_t)n) u = p - u;
    return (uint32_t)u;
}

/* floor(v / 2^sh) for any sign, without relying on >> of negative values. */
static inline int64_t ml_floor_shift(int64_t v, int sh)
{
    return v >= 0 ? (v >> sh) : -((-v + (((int64_t)1 << sh) - 1)) >> sh);
}

/* Number of samples of the low band after `level` levels from n samples:
 * ceil(n / 2^level). The high band at level j has floor(len_{j-1} / 2) samples. */
uint32_t ml_lift_low_length(uint32_t n, uint32_t level);

/* Reference transform of one signal of n samples, `levels` levels.
 * out receives [low_N | high_N | high_N-1 | ... | high_1], n values in total. */
void ml_lift_forward_reference(const ml_filter_info *f, uint32_t levels,
                               const int32_t *x, uint32_t n, int32_t *out, int32_t *scratch);
/* Exact inverse of ml_lift_forward_reference. scratch holds n values. */
void ml_lift_inverse_reference(const ml_filter_info *f, uint32_t levels,
                               const int32_t *coef, uint32_t n, int32_t *x, int32_t *scratch);

/* ---- streaming forward transform (encoder) ---- */

typedef struct ml_lift_fwd_stage {
    ml_frame_ring even, odd;  /* raw input samples of this level, by x-index / 2 */
    ml_frame_ring high;       /* d[k], kept until both the update and the consumer are done */
    uint32_t n_in;            /* input samples received */
    uint32_t n;               /* input length once ended */
    int ended;
    uint32_t next_d, next_s;  /* next high / low sample to compute */
    uint32_t high_consumed;   /* the consumer no longer needs high[k] below this */
} ml_lift_fwd_stage;

typedef struct ml_lift_fwd {
    const ml_filter_info *filter;
    uint32_t levels;
    size_t width;
    ml_lift_fwd_stage stage[ML_MAX_LEVELS];
    ml_frame_ring low;        /* low band of the last level (the input itself if levels == 0) */
    ml_frame_pool pool;       /* every ring's frames (the rings point here: the
                               * struct must not be moved once initialised) */
    uint32_t low_consumed;
    int failed;               /* out of memory */
} ml_lift_fwd;

int ml_lift_fwd_init(ml_lift_fwd *t, const ml_allocator *a, const ml_filter_info *f,
                     uint32_t levels, size_t width);
void ml_lift_fwd_free(ml_lift_fwd *t);
/* Starts a new segment: forgets every sample, indices restart at 0. */
void ml_lift_fwd_reset(ml_lift_fwd *t);
/* Feeds the next input frame of the segment and computes all it makes possible.
 * Returns 0 when out of memory. */
int ml_lift_fwd_push(ml_lift_fwd *t, const int32_t *frame);
/* Declares the segment's end and computes every remaining coefficient. */
int ml_lift_fwd_end(ml_lift_fwd *t);
/* Coefficients computed so far: high band of level j (1-based), and the low band. */
static inline uint32_t ml_lift_fwd_high_count(const ml_lift_fwd *t, uint32_t j) { return t->stage[j - 1].next_d; }
static inline uint32_t ml_lift_fwd_low_count(const ml_lift_fwd *t) { return t->low.end; }
/* Lets the transform drop coefficients the consumer has taken. */
void ml_lift_fwd_release(ml_lift_fwd *t, const uint32_t *high_below, uint32_t low_below);
size_t ml_lift_fwd_bytes(const ml_lift_fwd *t);

/* ---- streaming inverse transform (decoder) ---- */

typedef struct ml_lift_inv_stage {
    ml_frame_ring low_in;     /* s'[k]: updated low samples from the coarser level */
    ml_frame_ring high_in;    /* d[k] */
    ml_frame_ring even;       /* restored x[2k] (the odd samples are computed straight
                               * into the output, when their turn comes) */
    uint32_t n;               /* output length once ended */
    int ended;
    uint32_t next_s, next_o, next_out;
    uint32_t high_end;        /* high coefficients given so far, in high_in or held by
                               * the fill function (ml_lift_inv_defer_high) */
} ml_lift_inv_stage;

/* Writes the next deferred high coefficient of level j (1-based) into dst (the
 * transform's frame); returns 0 on failure. */
typedef int (*ml_lift_fill)(void *user, uint32_t j, int32_t *dst);

typedef struct ml_lift_inv {
    const ml_filter_info *filter;
    ml_lift_fill fill;        /* NULL: high coefficients only come through high slots */
    void *fill_user;
    uint32_t levels;
    size_t width;
    ml_lift_inv_stage stage[ML_MAX_LEVELS];
    ml_frame_ring out;        /* reconstructed frames of the segment, in order */
    ml_frame_pool pool;       /* every ring's frames (the rings point here: the
                               * struct must not be moved once initialised) */
    int failed;
} ml_lift_inv;

int ml_lift_inv_init(ml_lift_inv *t, const ml_allocator *a, const ml_filter_info *f,
                     uint32_t levels, size_t width, uint32_t max_frames);
void ml_lift_inv_free(ml_lift_inv *t);
void ml_lift_inv_reset(ml_lift_inv *t);
/* Storage for the next low-band coefficient of the last level (or frame, if
 * levels == 0) / the next high-band coefficient of level j (1-based). Fill it, then
 * call ml_lift_inv_run. NULL when out of memory or beyond the window limit. */
int32_t *ml_lift_inv_low_slot(ml_lift_inv *t);
int32_t *ml_lift_inv_high_slot(ml_lift_inv *t, uint32_t j);
/* Makes room for one low-band slot and count[j] high slots of each level j, so
 * the slots of one GOP can be held together. Returns 0 beyond the window limit. */
int ml_lift_inv_reserve(ml_lift_inv *t, const uint32_t *high_count);
/* Deferred high coefficients: the transform asks fill for them, in order, only when
 * a step needs them (so a GOP's finer bands need not be held as frames while the
 * next GOPs' coarse bands are awaited). ml_lift_inv_defer_high says high_count[j]
 * more of each level j (1-based) are held by fill, after those already given;
 * returns 0, changing nothing, when a level would pass the window limit. A level
 * takes its coefficients either way, not both. */
void ml_lift_inv_set_fill(ml_lift_inv *t, ml_lift_fill fill, void *user);
int ml_lift_inv_defer_high(ml_lift_inv *t, const uint32_t *high_count);
/* Makes room for one low-band slot only (the high bands deferred). */
int ml_lift_inv_reserve_low(ml_lift_inv *t);
/* The segment has n frames: its end is known. */
void ml_lift_inv_end(ml_lift_inv *t, uint32_t n);
/* Reconstructs frames from the coefficients received so far, appending them to
 * t->out until it holds out_cap frames (the caller drops frames it has taken) or
 * nothing more can be computed. Work is done on demand: call again after taking
 * frames. Returns 0 when out of memory. */
int ml_lift_inv_run(ml_lift_inv *t, uint32_t out_cap);
size_t ml_lift_inv_bytes(const ml_lift_inv *t);

#endif
