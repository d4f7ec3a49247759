#include "lifting.h"

#include <string.h>

static const ml_filter_info filters[4] = {
    /* [2,0]: linear prediction, no update */
    { 1, { 1, 0, 0 }, 1, 0 },
    /* [2,2]: linear prediction, update 1/4 (the 5/3 wavelet) */
    { 1, { 1, 0, 0 }, 1, 1 },
    /* [4,2]: cubic prediction (9, -1)/16, update 1/4 */
    { 2, { 9, -1, 0 }, 4, 1 },
    /* [6,2]: quintic prediction (150, -25, 3)/256, update 1/4 */
    { 3, { 150, -25, 3 }, 8, 1 },
};

const ml_filter_info *ml_filter_get(ml_filter filter)
{
    if ((int)filter < 0 || (int)filter > 3) return NULL;
    return &filters[filter];
}

uint32_t ml_lift_low_length(uint32_t n, uint32_t level)
{
    uint32_t j;
    for (j = 0; j < level; j++) n = n - n / 2;
    return n;
}

/* ---------------------------------------------------------------- kernels */

/* Valid streams never leave int32 (the encoder bounds its input); hostile ones may,
 * and then the spec defines saturation rather than an implementation-defined cast. */
static inline int32_t clamp32(int64_t v)
{
    return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : (int32_t)v);
}

/* out = base - P (sign < 0, analysis) or base + P (sign > 0, synthesis), where
 * ev[2i] and ev[2i+1] are the even neighbours at distance 2i+1 left and right. */
static void predict_kernel(const ml_filter_info *f, int32_t *out, const int32_t *base,
                           const int32_t *const *ev, size_t width, int sign)
{
    const int sh = f->predict_shift;
    const int64_t bias = (int64_t)1 << (sh - 1);
    size_t w;
    if (f->predict_pairs == 1) {
        const int32_t *a = ev[0], *b = ev[1];
        for (w = 0; w < width; w++) {
            int64_t p = ml_floor_shift((int64_t)a[w] + b[w] + bias, sh);
            out[w] = clamp32(sign < 0 ? base[w] - p : base[w] + p);
        }
    } else if (f->predict_pairs == 2) {
        const int32_t *a0 = ev[0], *b0 = ev[1], *a1 = ev[2], *b1 = ev[3];
        const int64_t c0 = f->predict_coef[0], c1 = f->predict_coef[1];
        for (w = 0; w < width; w++) {
            int64_t acc = c0 * ((int64_t)a0[w] + b0[w]) + c1 * ((int64_t)a1[w] + b1[w]) + bias;
            int64_t p = ml_floor_shift(acc, sh);
            out[w] = clamp32(sign < 0 ? base[w] - p : base[w] + p);
        }
    } else {
        int i;
        for (w = 0; w < width; w++) {
            int64_t acc = bias, p;
            for (i = 0; i < f->predict_pairs; i++)
                acc += (int64_t)f->predict_coef[i] * ((int64_t)ev[2 * i][w] + ev[2 * i + 1][w]);
            p = ml_floor_shift(acc, sh);
            out[w] = clamp32(sign < 0 ? base[w] - p : base[w] + p);
        }
    }
}

/* out = base + U (sign > 0, analysis) or base - U (sign < 0, synthesis). */
static void update_kernel(int32_t *out, const int32_t *base, const int32_t *dl,
                          const int32_t *dr, size_t width, int sign)
{
    size_t w;
    for (w = 0; w < width; w++) {
        int64_t u = ml_floor_shift((int64_t)dl[w] + dr[w] + 2, 2);
        out[w] = clamp32(sign > 0 ? base[w] + u : base[w] - u);
    }
}

/* ---------------------------------------------------------------- fast kernels */

/* The streaming pipelines run these on whole frames. They compute in 32-bit
 * unsigned arithmetic (wrapping, so never undefined), in blocks of ML_LIFT_BLOCK
 * with a fixed trip count that compilers vectorise even at -O2, and OR together
 * every input offset by the bound B: when all inputs lie in [-B, B), no
 * intermediate leaves (-2^31, 2^31) and every result lies in (-2^30, 2^30), so the
 * wrapped arithmetic equals the exact one and the saturation above never applies.
 * B is the largest power of two for which that holds with the filter's taps. Valid
 * streams stay far inside (grid coordinates are below 2^24; [6,2], the widest
 * filter, allows 2^22 per sample). When an input is out of range the frame is
 * computed again by the exact kernels above, so the output is the definition's
 * either way (tests/test_lift_fast.c checks both paths against the reference). */
#define ML_LIFT_BLOCK 16

/* floor(acc / 2^sh) for acc in (-2^31, 2^31) held as uint32 (two's complement):
 * acc + 2^31 is then nonnegative and below 2^32, its shift is exact, and the
 * result is below 2^31, so the conversion is well defined. */
#define FLOOR_SHIFT_U32(acc, sh) ((int32_t)(((acc) + 0x80000000u) >> (sh)) - (int32_t)(0x80000000u >> (sh)))
/* v (held as uint32) back to int32 when it lies in [-2^30, 2^30): well defined for
 * any bits (the masked value is below 2^31). */
#define TO_I32(v) ((int32_t)(((v) + 0x40000000u) & 0x7FFFFFFFu) - 0x40000000)

/* True when every value OR-ed into acc (each as x + B) had x in [-B, B), B = 2^logb. */
static int in_bound(uint32_t acc, int logb) { return (acc >> (logb + 1)) == 0; }

#define PREDICT_BODY1(i)                                                                    \
    do {                                                                                    \
        const uint32_t ua = (uint32_t)a[i], ub = (uint32_t)b[i], ux = (uint32_t)base[i];    \
        const uint32_t acc = ua + ub + bias;                                                \
        const uint32_t p = (uint32_t)FLOOR_SHIFT_U32(acc, sh);                              \
        out[i] = TO_I32(sign < 0 ? ux - p : ux + p);                                        \
        bad |= (ua + B) | (ub + B) | (ux + B);                                              \
    } while (0)

#define PREDICT_BODY2(i)                                                                    \
    do {                                                                                    \
        const uint32_t ua0 = (uint32_t)a0[i], ub0 = (uint32_t)b0[i];                        \
        const uint32_t ua1 = (uint32_t)a1[i], ub1 = (uint32_t)b1[i], ux = (uint32_t)base[i]; \
        const uint32_t acc = c0 * (ua0 + ub0) + c1 * (ua1 + ub1) + bias;                    \
        const uint32_t p = (uint32_t)FLOOR_SHIFT_U32(acc, sh);                              \
        out[i] = TO_I32(sign < 0 ? ux - p : ux + p);                                        \
        bad |= (ua0 + B) | (ub0 + B) | (ua1 + B) | (ub1 + B) | (ux + B);                    \
    } while (0)

#define PREDICT_BODY3(i)                                                                    \
    do {                                                                                    \
        const uint32_t ua0 = (uint32_t)a0[i], ub0 = (uint32_t)b0[i];                        \
        const uint32_t ua1 = (uint32_t)a1[i], ub1 = (uint32_t)b1[i];                        \
        const uint32_t ua2 = (uint32_t)a2[i], ub2 = (uint32_t)b2[i], ux = (uint32_t)base[i]; \
        const uint32_t acc = c0 * (ua0 + ub0) + c1 * (ua1 + ub1) + c2 * (ua2 + ub2) + bias; \
        const uint32_t p = (uint32_t)FLOOR_SHIFT_U32(acc, sh);                              \
        out[i] = TO_I32(sign < 0 ? ux - p : ux + p);                                        \
        bad |= (ua0 + B) | (ub0 + B) | (ua1 + B) | (ub1 + B) | (ua2 + B) | (ub2 + B) | (ux + B); \
    } while (0)

/* The blocks, then the tail; `sign` is a compile-time constant in each caller. */
#define BLOCKED(BODY)                                                                       \
    do {                                                                                    \
        size_t w0 = 0, i;                                                                   \
        for (; w0 + ML_LIFT_BLOCK <= width; w0 += ML_LIFT_BLOCK) {                          \
            for (i = w0; i < w0 + ML_LIFT_BLOCK; i++) BODY(i);                              \
        }                                                                                   \
        for (i = w0; i < width; i++) BODY(i);                                               \
    } while (0)

static int predict_fast1(int32_t *restrict out, const int32_t *restrict base, const int32_t *restrict a,
                         const int32_t *restrict b, size_t width, int sh, int sign)
{
    const uint32_t B = 1u << 29, bias = 1u << (sh - 1);
    uint32_t bad = 0;
    if (sign < 0) BLOCKED(PREDICT_BODY1); else { sign = 1; BLOCKED(PREDICT_BODY1); }
    return in_bound(bad, 29);
}

static int predict_fast2(int32_t *restrict out, const int32_t *restrict base, const int32_t *restrict a0,
                         const int32_t *restrict b0, const int32_t *restrict a1, const int32_t *restrict b1,
                         size_t width, uint32_t c0, uint32_t c1, int sh, int sign)
{
    const uint32_t B = 1u << 26, bias = 1u << (sh - 1);
    uint32_t bad = 0;
    if (sign < 0) BLOCKED(PREDICT_BODY2); else { sign = 1; BLOCKED(PREDICT_BODY2); }
    return in_bound(bad, 26);
}

static int predict_fast3(int32_t *restrict out, const int32_t *restrict base, const int32_t *restrict a0,
                         const int32_t *restrict b0, const int32_t *restrict a1, const int32_t *restrict b1,
                         const int32_t *restrict a2, const int32_t *restrict b2, size_t width,
                         uint32_t c0, uint32_t c1, uint32_t c2, int sh, int sign)
{
    const uint32_t B = 1u << 22, bias = 1u << (sh - 1);
    uint32_t bad = 0;
    if (sign < 0) BLOCKED(PREDICT_BODY3); else { sign = 1; BLOCKED(PREDICT_BODY3); }
    return in_bound(bad, 22);
}

/* predict_kernel on a frame, through the fast path when the inputs allow. */
static void predict_frame(const ml_filter_info *f, int32_t *out, const int32_t *base,
                          const int32_t *const *ev, size_t width, int sign)
{
    const int sh = f->predict_shift;
    int ok = 0;
    if (f->predict_pairs == 1 && sh >= 1 && sh <= 8)
        ok = predict_fast1(out, base, ev[0], ev[1], width, sh, sign);
    else if (f->predict_pairs == 2 && sh >= 1 && sh <= 8)
        ok = predict_fast2(out, base, ev[0], ev[1], ev[2], ev[3], width, (uint32_t)f->predict_coef[0],
                           (uint32_t)f->predict_coef[1], sh, sign);
    else if (f->predict_pairs == 3 && sh >= 1 && sh <= 8)
        ok = predict_fast3(out, base, ev[0], ev[1], ev[2], ev[3], ev[4], ev[5], width,
                           (uint32_t)f->predict_coef[0], (uint32_t)f->predict_coef[1],
                           (uint32_t)f->predict_coef[2], sh, sign);
    if (!ok) predict_kernel(f, out, base, ev, width, sign);
}

#define UPDATE_BODY(i)                                                                      \
    do {                                                                                    \
        const uint32_t ul = (uint32_t)dl[i], ur = (uint32_t)dr[i], ux = (uint32_t)base[i];  \
        const uint32_t u = (uint32_t)FLOOR_SHIFT_U32(ul + ur + 2u, 2);                      \
        out[i] = TO_I32(sign > 0 ? ux + u : ux - u);                                        \
        bad |= (ul + B) | (ur + B) | (ux + B);                                              \
    } while (0)

static int update_fast(int32_t *restrict out, const int32_t *restrict base, const int32_t *restrict dl,
                       const int32_t *restrict dr, size_t width, int sign)
{
    const uint32_t B = 1u << 29;
    uint32_t bad = 0;
    if (sign > 0) BLOCKED(UPDATE_BODY); else { sign = -1; BLOCKED(UPDATE_BODY); }
    return in_bound(bad, 29);
}

/* update_kernel on a frame, through the fast path when the inputs allow. */
static void update_frame(int32_t *out, const int32_t *base, const int32_t *dl, const int32_t *dr,
                         size_t width, int sign)
{
    if (!update_fast(out, base, dl, dr, width, sign)) update_kernel(out, base, dl, dr, width, sign);
}

/* ---------------------------------------------------------------- reference */

/* One analysis level of signal a[0..m) into low[0..ceil(m/2)) and high[0..m/2). */
static void ref_forward_level(const ml_filter_info *f, const int32_t *a, uint32_t m,
                              int32_t *low, int32_t *high)
{
    uint32_t k;
    int i;
    for (k = 0; k < m / 2; k++) {
        const int32_t *ev[6];
        int64_t t = 2 * (int64_t)k + 1;
        for (i = 0; i < f->predict_pairs; i++) {
            ev[2 * i] = &a[ml_reflect(t - 1 - 2 * i, m)];
            ev[2 * i + 1] = &a[ml_reflect(t + 1 + 2 * i, m)];
        }
        predict_kernel(f, &high[k], &a[t], ev, 1, -1);
    }
    for (k = 0; k < m - m / 2; k++) {
        if (f->has_update && m > 1) {
            uint32_t l = ml_reflect(2 * (int64_t)k - 1, m), r = ml_reflect(2 * (int64_t)k + 1, m);
            update_kernel(&low[k], &a[2 * k], &high[(l - 1) / 2], &high[(r - 1) / 2], 1, +1);
        } else {
            low[k] = a[2 * k];
        }
    }
}

void ml_lift_forward_reference(const ml_filter_info *f, uint32_t levels,
                               const int32_t *x, uint32_t n, int32_t *out, int32_t *scratch)
{
    uint32_t j, m = n;
    memcpy(scratch, x, n * sizeof(int32_t));
    for (j = 1; j <= levels; j++) {
        uint32_t low_len = m - m / 2;
        /* high_j lands at offset low_len (= len_j) of out, the low band at 0 of scratch */
        ref_forward_level(f, scratch, m, out, out + low_len);
        memcpy(scratch, out, low_len * sizeof(int32_t));
        m = low_len;
    }
    memcpy(out, scratch, m * sizeof(int32_t));
}

void ml_lift_inverse_reference(const ml_filter_info *f, uint32_t levels,
                               const int32_t *coef, uint32_t n, int32_t *x, int32_t *scratch)
{
    uint32_t j, k;
    int i;
    /* x holds the current low band; scratch the restored even samples */
    memcpy(x, coef, ml_lift_low_length(n, levels) * sizeof(int32_t));
    for (j = levels; j >= 1; j--) {
        uint32_t m = ml_lift_low_length(n, j - 1);
        uint32_t low_len = m - m / 2;
        const int32_t *high = coef + low_len;
        for (k = 0; k < low_len; k++) {
            if (f->has_update && m > 1) {
                uint32_t l = ml_reflect(2 * (int64_t)k - 1, m), r = ml_reflect(2 * (int64_t)k + 1, m);
                update_kernel(&scratch[k], &x[k], &high[(l - 1) / 2], &high[(r - 1) / 2], 1, -1);
            } else {
                scratch[k] = x[k];
            }
        }
        for (k = 0; k < low_len; k++) x[2 * k] = scratch[k];
        for (k = 0; k < m / 2; k++) {
            const int32_t *ev[6];
            int64_t t = 2 * (int64_t)k + 1;
            for (i = 0; i < f->predict_pairs; i++) {
                ev[2 * i] = &scratch[ml_reflect(t - 1 - 2 * i, m) / 2];
                ev[2 * i + 1] = &scratch[ml_reflect(t + 1 + 2 * i, m) / 2];
            }
            predict_kernel(f, &x[t], &high[k], ev, 1, +1);
        }
    }
}

/* ---------------------------------------------------------------- streaming */

/* Resolves sample index u of a level whose length is known (ended) or not yet: before
 * the end only the left reflection can apply; a right-side index then is used as is
 * and the caller checks that the sample exists. */
static int64_t resolve_index(int64_t u, int ended, uint32_t n)
{
    if (ended) return ml_reflect(u, n);
    return u < 0 ? -u : u;
}

static uint32_t sat_sub(uint32_t a, uint32_t b) { return a > b ? a - b : 0; }
static uint32_t min_u32(uint32_t a, uint32_t b) { return a < b ? a : b; }

static int ring_ok(const ml_frame_ring *r, int64_t index)
{
    return index >= 0 && index < (int64_t)r->end && (uint32_t)index >= r->begin;
}

int ml_lift_fwd_init(ml_lift_fwd *t, const ml_allocator *a, const ml_filter_info *f,
                     uint32_t levels, size_t width)
{
    uint32_t j;
    /* Window limits well above what the dependency cone can hold (checked in tests). */
    const uint32_t lim = 64u + (8u << levels);
    if (!f || levels > ML_MAX_LEVELS) return 0;
    memset(t, 0, sizeof(*t));
    t->filter = f;
    t->levels = levels;
    t->width = width;
    ml_frame_pool_init(&t->pool, a, width);
    for (j = 0; j < levels; j++) {
        ml_frame_ring_init_pooled(&t->stage[j].even, &t->pool, lim);
        ml_frame_ring_init_pooled(&t->stage[j].odd, &t->pool, lim);
        ml_frame_ring_init_pooled(&t->stage[j].high, &t->pool, lim);
    }
    ml_frame_ring_init_pooled(&t->low, &t->pool, lim);
    return 1;
}

void ml_lift_fwd_free(ml_lift_fwd *t)
{
    uint32_t j;
    for (j = 0; j < t->levels; j++) {
        ml_frame_ring_free(&t->stage[j].even);
        ml_frame_ring_free(&t->stage[j].odd);
        ml_frame_ring_free(&t->stage[j].high);
    }
    ml_frame_ring_free(&t->low);
    ml_frame_pool_free(&t->pool);
}

void ml_lift_fwd_reset(ml_lift_fwd *t)
{
    uint32_t j;
    for (j = 0; j < t->levels; j++) {
        ml_lift_fwd_stage *st = &t->stage[j];
        ml_frame_ring_reset(&st->even, 0);
        ml_frame_ring_reset(&st->odd, 0);
        ml_frame_ring_reset(&st->high, 0);
        st->n_in = st->n = 0;
        st->ended = 0;
        st->next_d = st->next_s = 0;
        st->high_consumed = 0;
    }
    ml_frame_ring_reset(&t->low, 0);
    t->low_consumed = 0;
    t->failed = 0;
}

/* Storage for the next input sample of stage i, or of the low band after the last. */
static int32_t *fwd_input_slot(ml_lift_fwd *t, uint32_t i)
{
    ml_lift_fwd_stage *st;
    int32_t *slot;
    if (i == t->levels) return ml_frame_ring_append(&t->low);
    st = &t->stage[i];
    slot = ml_frame_ring_append((st->n_in & 1) ? &st->odd : &st->even);
    if (slot) st->n_in++;
    return slot;
}

static int fwd_stage_step(ml_lift_fwd *t, uint32_t i);

static void fwd_stage_gc(ml_lift_fwd *t, ml_lift_fwd_stage *st)
{
    const uint32_t P = (uint32_t)t->filter->predict_pairs;
    ml_frame_ring_drop_below(&st->even, sat_sub(min_u32(st->next_s, st->next_d), P + 1));
    ml_frame_ring_drop_below(&st->odd, st->next_d);
    ml_frame_ring_drop_below(&st->high, t->filter->has_update
        ? min_u32(st->high_consumed, sat_sub(st->next_s, 1)) : st->high_consumed);
}

static int fwd_stage_step(ml_lift_fwd *t, uint32_t i)
{
    ml_lift_fwd_stage *st = &t->stage[i];
    const ml_filter_info *f = t->filter;
    const int P = f->predict_pairs;
    int progress = 1;
    while (progress) {
        const uint32_t known = st->ended ? st->n : st->n_in;
        progress = 0;
        /* high: d[k] needs x[2k+1] and the even samples around it */
        if (2 * (uint64_t)st->next_d + 1 < known) {
            const int32_t *ev[6];
            int64_t tt = 2 * (int64_t)st->next_d + 1;
            int q, ok = 1;
            for (q = 0; q < 2 * P && ok; q++) {
                int64_t u = (q & 1) ? tt + 1 + 2 * (q / 2) : tt - 1 - 2 * (q / 2);
                int64_t r = resolve_index(u, st->ended, st->n);
                if (r >= (int64_t)st->n_in) ok = 0;
                else if (!ring_ok(&st->even, r / 2)) { t->failed = 1; return 0; }
                else ev[q] = ml_frame_ring_at(&st->even, (uint32_t)(r / 2));
            }
            if (ok) {
                int32_t *slot = ml_frame_ring_append(&st->high);
                if (!slot || !ring_ok(&st->odd, st->next_d)) { t->failed = 1; return 0; }
                predict_frame(f, slot, ml_frame_ring_at(&st->odd, st->next_d), ev, t->width, -1);
                st->next_d++;
                progress = 1;
            }
        }
        /* low: s[k] needs x[2k] and, with an update, d[k-1] and d[k] */
        if (2 * (uint64_t)st->next_s < known) {
            const int64_t tt = 2 * (int64_t)st->next_s;
            const int32_t *dl = NULL, *dr = NULL;
            int ok = 1, update = f->has_update && !(st->ended && st->n == 1);
            if (update) {
                int64_t l = resolve_index(tt - 1, st->ended, st->n);
                int64_t r = resolve_index(tt + 1, st->ended, st->n);
                if ((l - 1) / 2 >= st->next_d || (r - 1) / 2 >= st->next_d) ok = 0;
                else if (!ring_ok(&st->high, (l - 1) / 2) || !ring_ok(&st->high, (r - 1) / 2)) { t->failed = 1; return 0; }
                else {
                    dl = ml_frame_ring_at(&st->high, (uint32_t)((l - 1) / 2));
                    dr = ml_frame_ring_at(&st->high, (uint32_t)((r - 1) / 2));
                }
            }
            if (ok) {
                int32_t *slot;
                const int32_t *base;
                if (!ring_ok(&st->even, st->next_s)) { t->failed = 1; return 0; }
                slot = fwd_input_slot(t, i + 1);
                if (!slot) { t->failed = 1; return 0; }
                base = ml_frame_ring_at(&st->even, st->next_s);
                if (update) update_frame(slot, base, dl, dr, t->width, +1);
                else memcpy(slot, base, t->width * sizeof(int32_t));
                st->next_s++;
                progress = 1;
                if (i + 1 < t->levels && !fwd_stage_step(t, i + 1)) return 0;
            }
        }
        fwd_stage_gc(t, st);
    }
    return 1;
}

int ml_lift_fwd_push(ml_lift_fwd *t, const int32_t *frame)
{
    int32_t *slot;
    if (t->failed) return 0;
    slot = fwd_input_slot(t, 0);
    if (!slot) { t->failed = 1; return 0; }
    memcpy(slot, frame, t->width * sizeof(int32_t));
    if (t->levels > 0 && !fwd_stage_step(t, 0)) return 0;
    return 1;
}

int ml_lift_fwd_end(ml_lift_fwd *t)
{
    uint32_t i;
    if (t->failed) return 0;
    /* Each level's length is final once the finer level has produced all its low
     * samples, so the end is declared level by level from fine to coarse. */
    for (i = 0; i < t->levels; i++) {
        ml_lift_fwd_stage *st = &t->stage[i];
        st->ended = 1;
        st->n = st->n_in;
        if (!fwd_stage_step(t, i)) return 0;
    }
    return 1;
}

void ml_lift_fwd_release(ml_lift_fwd *t, const uint32_t *high_below, uint32_t low_below)
{
    uint32_t j;
    for (j = 0; j < t->levels; j++) {
        t->stage[j].high_consumed = high_below[j];
        fwd_stage_gc(t, &t->stage[j]);
    }
    t->low_consumed = low_below;
    ml_frame_ring_drop_below(&t->low, low_below);
}

size_t ml_lift_fwd_bytes(const ml_lift_fwd *t)
{
    size_t b = ml_frame_ring_bytes(&t->low) + ml_frame_pool_bytes(&t->pool);
    uint32_t j;
    for (j = 0; j < t->levels; j++)
        b += ml_frame_ring_bytes(&t->stage[j].even) + ml_frame_ring_bytes(&t->stage[j].odd)
           + ml_frame_ring_bytes(&t->stage[j].high);
    return b;
}

/* ---- inverse ---- */

int ml_lift_inv_init(ml_lift_inv *t, const ml_allocator *a, const ml_filter_info *f,
                     uint32_t levels, size_t width, uint32_t max_frames)
{
    uint32_t j;
    if (!f || levels > ML_MAX_LEVELS) return 0;
    memset(t, 0, sizeof(*t));
    t->filter = f;
    t->levels = levels;
    t->width = width;
    ml_frame_pool_init(&t->pool, a, width);
    for (j = 0; j < levels; j++) {
        ml_frame_ring_init_pooled(&t->stage[j].low_in, &t->pool, max_frames);
        ml_frame_ring_init_pooled(&t->stage[j].high_in, &t->pool, max_frames);
        ml_frame_ring_init_pooled(&t->stage[j].even, &t->pool, max_frames);
    }
    ml_frame_ring_init_pooled(&t->out, &t->pool, max_frames);
    return 1;
}

void ml_lift_inv_free(ml_lift_inv *t)
{
    uint32_t j;
    for (j = 0; j < t->levels; j++) {
        ml_frame_ring_free(&t->stage[j].low_in);
        ml_frame_ring_free(&t->stage[j].high_in);
        ml_frame_ring_free(&t->stage[j].even);
    }
    ml_frame_ring_free(&t->out);
    ml_frame_pool_free(&t->pool);
}

void ml_lift_inv_reset(ml_lift_inv *t)
{
    uint32_t j;
    for (j = 0; j < t->levels; j++) {
        ml_lift_inv_stage *st = &t->stage[j];
        ml_frame_ring_reset(&st->low_in, 0);
        ml_frame_ring_reset(&st->high_in, 0);
        ml_frame_ring_reset(&st->even, 0);
        st->n = 0;
        st->ended = 0;
        st->next_s = st->next_o = st->next_out = 0;
        st->high_end = 0;
    }
    ml_frame_ring_reset(&t->out, 0);
    t->failed = 0;
}

int32_t *ml_lift_inv_low_slot(ml_lift_inv *t)
{
    if (t->levels == 0) return ml_frame_ring_append(&t->out);
    return ml_frame_ring_append(&t->stage[t->levels - 1].low_in);
}

int ml_lift_inv_reserve_low(ml_lift_inv *t)
{
    if (t->levels == 0) return ml_frame_ring_reserve(&t->out, 1);
    return ml_frame_ring_reserve(&t->stage[t->levels - 1].low_in, 1);
}

void ml_lift_inv_set_fill(ml_lift_inv *t, ml_lift_fill fill, void *user)
{
    t->fill = fill;
    t->fill_user = user;
}

int ml_lift_inv_defer_high(ml_lift_inv *t, const uint32_t *high_count)
{
    uint32_t j;
    if (!t->fill) return 0;
    /* the window limit of the ring they will enter, counted as if they were in it */
    for (j = 1; j <= t->levels; j++) {
        const ml_lift_inv_stage *st = &t->stage[j - 1];
        if ((uint64_t)st->high_end + high_count[j] - st->high_in.begin > st->high_in.max_frames) return 0;
    }
    for (j = 1; j <= t->levels; j++) t->stage[j - 1].high_end += high_count[j];
    return 1;
}

int ml_lift_inv_reserve(ml_lift_inv *t, const uint32_t *high_count)
{
    uint32_t j;
    if (!ml_lift_inv_reserve_low(t)) return 0;
    for (j = 1; j <= t->levels; j++)
        if (!ml_frame_ring_reserve(&t->stage[j - 1].high_in, high_count[j])) return 0;
    return 1;
}

int32_t *ml_lift_inv_high_slot(ml_lift_inv *t, uint32_t j)
{
    ml_lift_inv_stage *st;
    int32_t *slot;
    if (j < 1 || j > t->levels) return NULL;
    st = &t->stage[j - 1];
    if (!(slot = ml_frame_ring_append(&st->high_in))) return NULL;
    st->high_end = st->high_in.end;
    return slot;
}

/* Whether high coefficient k of stage i is in high_in: 1, after asking the fill
 * function for the deferred ones up to it if need be; 0 when not given yet; -1 on
 * failure. */
static int have_high(ml_lift_inv *t, uint32_t i, uint64_t k)
{
    ml_lift_inv_stage *st = &t->stage[i];
    if (k < st->high_in.end) return 1;
    if (k >= st->high_end || !t->fill) return 0;
    while (st->high_in.end <= k) {
        int32_t *slot = ml_frame_ring_append(&st->high_in);
        if (!slot || !t->fill(t->fill_user, i + 1, slot)) return -1;
    }
    return 1;
}

void ml_lift_inv_end(ml_lift_inv *t, uint32_t n)
{
    uint32_t j;
    for (j = 1; j <= t->levels; j++) {
        t->stage[j - 1].n = ml_lift_low_length(n, j - 1);
        t->stage[j - 1].ended = 1;
    }
}

/* Drops what no later step reads: the odd sample x[2k+1] (the next output at most
 * k = next_out / 2) reads the even samples k - P + 1 .. k + P, its mirror images at a
 * segment's end among them (a reflection at the end maps to those of the left). */
static void inv_stage_gc(ml_lift_inv_stage *st, uint32_t P)
{
    ml_frame_ring_drop_below(&st->low_in, st->next_s);
    ml_frame_ring_drop_below(&st->high_in, min_u32(sat_sub(st->next_s, 1), st->next_o));
    ml_frame_ring_drop_below(&st->even, sat_sub(min_u32(st->next_out / 2, st->next_o), P - 1));
}

/* Advances stage i as far as its inputs allow, but no further than `ahead` samples
 * beyond what its output has taken, and only while its destination holds fewer than
 * dest_cap samples: the pipeline then works on demand and every ring stays within
 * a few samples of its consumer. Returns -1 on failure, else whether it progressed. */
static int inv_stage_step(ml_lift_inv *t, uint32_t i, uint32_t dest_cap)
{
    ml_lift_inv_stage *st = &t->stage[i];
    const ml_filter_info *f = t->filter;
    const int P = f->predict_pairs;
    /* the odd sample x[2k+1] reads the even ones up to x[2(k + P)]: no more are
     * computed ahead of the output (each one held ahead is a frame of memory) */
    const uint32_t ahead = (uint32_t)P;
    ml_frame_ring *dest = i == 0 ? &t->out : &t->stage[i - 1].low_in;
    int progress = 1, any = 0;
    while (progress) {
        progress = 0;
        /* even: x[2k] = s'[k] - U(d[k-1], d[k]) */
        if (st->next_s < st->low_in.end && st->next_s <= st->next_out / 2 + ahead &&
            (!st->ended || 2 * (uint64_t)st->next_s < st->n)) {
            const int64_t tt = 2 * (int64_t)st->next_s;
            const int32_t *dl = NULL, *dr = NULL;
            int ok = 1, update = f->has_update && !(st->ended && st->n == 1);
            if (update) {
                int64_t l = resolve_index(tt - 1, st->ended, st->n);
                int64_t r = resolve_index(tt + 1, st->ended, st->n);
                const int hl = have_high(t, i, (uint64_t)((l - 1) / 2));
                const int hr = hl > 0 ? have_high(t, i, (uint64_t)((r - 1) / 2)) : hl;
                if (hl < 0 || hr < 0) return -1;
                if (!hl || !hr) ok = 0;
                else if (!ring_ok(&st->high_in, (l - 1) / 2) || !ring_ok(&st->high_in, (r - 1) / 2)) return -1;
                else {
                    dl = ml_frame_ring_at(&st->high_in, (uint32_t)((l - 1) / 2));
                    dr = ml_frame_ring_at(&st->high_in, (uint32_t)((r - 1) / 2));
                }
            }
            if (ok) {
                int32_t *slot;
                const int32_t *base;
                if (!ring_ok(&st->low_in, st->next_s)) return -1;
                slot = ml_frame_ring_append(&st->even);
                if (!slot) return -1;
                base = ml_frame_ring_at(&st->low_in, st->next_s);
                if (update) update_frame(slot, base, dl, dr, t->width, -1);
                else memcpy(slot, base, t->width * sizeof(int32_t));
                st->next_s++;
                progress = 1;
            }
        }
        /* output in time order; an odd sample x[2k+1] = d[k] + P(even neighbours) is
         * computed straight into its output slot when its turn comes (only the even
         * samples are needed again, by the predictions) */
        while ((!st->ended || st->next_out < st->n) && dest->end - dest->begin < dest_cap) {
            const uint32_t k = st->next_out / 2;
            int32_t *slot;
            if (st->next_out & 1) {
                const int32_t *ev[6];
                const int64_t tt = 2 * (int64_t)k + 1;
                int q, ok = 1;
                {
                    const int hk = have_high(t, i, k);
                    if (hk < 0) return -1;
                    if (!hk) break;
                }
                for (q = 0; q < 2 * P && ok; q++) {
                    int64_t u = (q & 1) ? tt + 1 + 2 * (q / 2) : tt - 1 - 2 * (q / 2);
                    int64_t r = resolve_index(u, st->ended, st->n);
                    if (r / 2 >= (int64_t)st->next_s) ok = 0;
                    else if (!ring_ok(&st->even, r / 2)) return -1;
                    else ev[q] = ml_frame_ring_at(&st->even, (uint32_t)(r / 2));
                }
                if (!ok) break;
                if (!ring_ok(&st->high_in, k)) return -1;
                slot = ml_frame_ring_append(dest);
                if (!slot) return -1;
                predict_frame(f, slot, ml_frame_ring_at(&st->high_in, k), ev, t->width, +1);
                st->next_o = k + 1;
            } else {
                if (k >= st->next_s) break;
                if (!ring_ok(&st->even, k)) return -1;
                slot = ml_frame_ring_append(dest);
                if (!slot) return -1;
                memcpy(slot, ml_frame_ring_at(&st->even, k), t->width * sizeof(int32_t));
            }
            st->next_out++;
            progress = 1;
        }
        inv_stage_gc(st, (uint32_t)P);
        any |= progress;
    }
    return any;
}

int ml_lift_inv_run(ml_lift_inv *t, uint32_t out_cap)
{
    /* a finer stage consumes its low band within P + 1 samples of producing output
     * (its even samples up to P ahead, see inv_stage_step); a larger cap only
     * holds more frames (samba, 4 levels of [4,2]: P + 4 held 3 frames more) */
    const uint32_t inner_cap = (uint32_t)t->filter->predict_pairs + 1;
    int progress = 1;
    if (t->failed) return 0;
    while (progress) {
        uint32_t i;
        progress = 0;
        for (i = t->levels; i-- > 0;) {
            int r = inv_stage_step(t, i, i == 0 ? out_cap : inner_cap);
            if (r < 0) { t->failed = 1; return 0; }
            progress |= r;
        }
    }
    return 1;
}

size_t ml_lift_inv_bytes(const ml_lift_inv *t)
{
    size_t b = ml_frame_ring_bytes(&t->out) + ml_frame_pool_bytes(&t->pool);
    uint32_t j;
    for (j = 0; j < t->levels; j++)
        b += ml_frame_ring_bytes(&t->stage[j].low_in) + ml_frame_ring_bytes(&t->stage[j].high_in)
           + ml_frame_ring_bytes(&t->stage[j].even);
    return b;
}
