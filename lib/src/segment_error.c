#include "segment_error.h"

#include <string.h>
#include "basis_segment.h"
#include "bytes.h"
#include "chunk.h"
#include "gop_codec.h"
#include "lifting.h"
#include "memory.h"

/* Squared grid distance of n coordinates. */
static double sq_diff(const int32_t *x, const int32_t *y, size_t n)
{
    double s = 0.0;
    size_t i;
    for (i = 0; i < n; i++) {
        const double d = (double)x[i] - (double)y[i];
        s += d * d;
    }
    return s;
}

/* The inverse transform's state while a lifting segment is decoded. */
typedef struct lift_check {
    ml_lift_inv t;
    uint32_t levels, V, S;
    uint32_t local;           /* GOPs decoded */
    uint32_t taken;           /* frames compared */
    int32_t *prev_low;        /* the previous GOP's dequantized low band */
    const int32_t *frames;
    double sse;
} lift_check;

/* Compares every frame the GOPs so far make computable. */
static int take_frames(lift_check *c)
{
    const size_t W = 3 * (size_t)c->V;
    for (;;) {
        if (!ml_lift_inv_run(&c->t, 1)) return 0;
        if (c->t.out.end <= c->taken) return 1;
        if (c->taken >= c->S) return 0;
        c->sse += sq_diff(ml_frame_ring_at(&c->t.out, c->taken), c->frames + (size_t)c->taken * W, W);
        c->taken++;
        ml_frame_ring_drop_below(&c->t.out, c->taken);
    }
}

/* One GOPD payload into the transform, as the decoder takes it. */
static ml_status add_gop(lift_check *c, const uint8_t *p, uint32_t size, const ml_adjacency *adj)
{
    const uint32_t N = c->levels, G = 1u << N;
    ml_gop_header h;
    ml_gop_layout lay;
    ml_gop_frames fr;
    uint32_t off, j, k, seg_len = 0;
    ml_status s;
    if ((s = ml_gop_parse_header_mode(p, size, N, 1, &h, &off)) != ML_OK) return s;
    if (h.flags & ML_GOP_LAST_OF_SEGMENT) seg_len = c->local * G + h.frame_count;
    ml_gop_layout_of(N, c->local, seg_len, &lay);
    if (!ml_lift_inv_reserve(&c->t, lay.high_count) || !(fr.low = ml_lift_inv_low_slot(&c->t)))
        return ML_ERR_OUT_OF_MEMORY;
    for (j = 1; j <= N; j++)
        for (k = 0; k < lay.high_count[j]; k++)
            if (!(fr.high[j][k] = ml_lift_inv_high_slot(&c->t, j))) return ML_ERR_OUT_OF_MEMORY;
    if ((s = ml_gop_decode(p + off, size - off, &h, &lay, &fr, c->V, adj, c->local > 0 ? c->prev_low : NULL)) != ML_OK)
        return s;
    memcpy(c->prev_low, fr.low, 3 * (size_t)c->V * sizeof(int32_t));
    if (seg_len) ml_lift_inv_end(&c->t, seg_len);
    c->local++;
    return take_frames(c) ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

ml_status ml_segment_error_lifting(const ml_allocator *a, const uint8_t *chunks, size_t size, ml_filter filter,
                                   uint32_t levels, uint32_t V, const ml_adjacency *adj,
                                   const int32_t *frames, uint32_t S, double *sse)
{
    lift_check c;
    size_t pos = 0;
    ml_status s = ML_OK;
    memset(&c, 0, sizeof(c));
    c.levels = levels;
    c.V = V;
    c.S = S;
    c.frames = frames;
    if (!ml_lift_inv_init(&c.t, a, ml_filter_get(filter), levels, 3 * (size_t)V, 64u + (8u << levels)))
        return ML_ERR_OUT_OF_MEMORY;
    if (!(c.prev_low = (int32_t *)ml_alloc_array(a, 3 * (size_t)V, sizeof(int32_t)))) s = ML_ERR_OUT_OF_MEMORY;
    while (s == ML_OK && pos + ML_CHUNK_OVERHEAD <= size) {
        const uint32_t len = ml_get_u32(chunks + pos);
        if (len > size - pos - ML_CHUNK_OVERHEAD) { s = ML_ERR_CORRUPT; break; }
        if (memcmp(chunks + pos + 4, "GOPD", 4) == 0) s = add_gop(&c, chunks + pos + 8, len, adj);
        pos += ML_CHUNK_OVERHEAD + (size_t)len;
    }
    if (s == ML_OK && (pos != size || c.taken != S)) s = ML_ERR_CORRUPT;
    *sse = c.sse;
    ml_free(a, c.prev_low);
    ml_lift_inv_free(&c.t);
    return s;
}

ml_status ml_segment_error_basis(const ml_allocator *a, const uint8_t *payload, uint32_t size, uint32_t version, uint32_t V,
                                 const ml_adjacency *adj, const int32_t *frames, uint32_t S, double *sse)
{
    const size_t W = 3 * (size_t)V;
    ml_bseg_fixed f;
    ml_basis basis;
    ml_basis_plan plan;
    int32_t *coef = NULL, *out;
    uint32_t t;
    ml_status s;
    *sse = 0.0;
    if ((s = ml_bseg_parse_fixed(payload, size, version, &f)) != ML_OK) return s;
    if (f.frames != S) return ML_ERR_CORRUPT;
    if ((s = ml_bseg_decode(a, payload, size, &f, V, adj, &basis, &coef)) != ML_OK) return s;
    out = (int32_t *)ml_alloc_array(a, W * ML_BASIS_BATCH, sizeof(int32_t));
    if (!out || ml_basis_plan_init(&plan, a, &basis, coef, V, V) != ML_OK) {
        ml_free(a, out);
        ml_basis_free(&basis, a);
        ml_free(a, coef);
        return ML_ERR_OUT_OF_MEMORY;
    }
    for (t = 0; t < S; t += ML_BASIS_BATCH) {
        const uint32_t n = S - t < ML_BASIS_BATCH ? S - t : ML_BASIS_BATCH;
        ml_basis_reconstruct(&plan, t, t + n, out);
        *sse += sq_diff(out, frames + (size_t)t * W, W * n);
    }
    ml_basis_plan_free(&plan, a);
    ml_free(a, out);
    ml_basis_free(&basis, a);
    ml_free(a, coef);
    return ML_OK;
}
