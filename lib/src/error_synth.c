#include "error_synth.h"

#include <string.h>
#include "quantizer.h"
#include "rd_curve.h"

int ml_error_synth_init(ml_error_synth *s, const ml_allocator *a, ml_filter filter, uint32_t levels,
                        uint32_t vertex_count)
{
    memset(s, 0, sizeof(*s));
    s->levels = levels;
    /* the decoder's window: the same look-ahead bounds it */
    if (!ml_lift_inv_init(&s->transform, a, ml_filter_get(filter), levels, 3 * (size_t)vertex_count,
                          64u + (8u << levels)))
        return 0;
    s->ready = 1;
    return 1;
}

void ml_error_synth_free(ml_error_synth *s)
{
    if (s->ready) ml_lift_inv_free(&s->transform);
    s->ready = 0;
}

/* Measures every frame the transform can compute now. */
static int measure(ml_error_synth *s)
{
    ml_lift_inv *t = &s->transform;
    for (;;) {
        if (t->out.end <= s->seg_taken && !ml_lift_inv_run(t, 1)) return 0;
        if (t->out.end <= s->seg_taken) return 1;
        {
            const int32_t *f = ml_frame_ring_at(&t->out, s->seg_taken);
            const size_t n = t->width;
            double sum = 0.0;
            size_t i;
            for (i = 0; i < n; i++) sum += (double)f[i] * (double)f[i];
            s->sse += sum;
        }
        s->seg_taken++;
        s->sse_after[s->frames % ML_SYNTH_HISTORY] = s->sse;
        s->frames++;
        ml_frame_ring_drop_below(&t->out, s->seg_taken);
    }
}

/* slot = c - reconstruction of c, over one axis (stride 3) of a coefficient frame:
 * the decoder reconstructs exactly dequantize(quantize(c)) (the coefficient coder,
 * the spatial and the temporal prediction are lossless), so this is the error
 * without range-decoding the chunk. */
static void axis_error(int32_t *slot, const int32_t *c, size_t V, uint32_t step, uint32_t rounding, uint32_t bias)
{
    const uint32_t off = ml_dequant_offset(step, bias);
    size_t v;
    ml_quantize_array(c, slot, V, 3, step, rounding);
    for (v = 0; v < V; v++) slot[3 * v] = (int32_t)((int64_t)c[3 * v] - ml_dequantize(slot[3 * v], step, off));
}

/* slot = c - dequantize(q), q the quantized c (the GOP coder's own). */
static void axis_error_q(int32_t *slot, const int32_t *c, const int32_t *q, size_t V, uint32_t step, uint32_t bias)
{
    const uint32_t off = ml_dequant_offset(step, bias);
    size_t v;
    for (v = 0; v < V; v++) slot[3 * v] = (int32_t)((int64_t)c[3 * v] - ml_dequantize(q[3 * v], step, off));
}

void ml_error_synth_gop_error_quantized(const ml_gop_header *h, const ml_gop_layout *lay, const ml_gop_frames *orig,
                                        const ml_gop_frames *quantized, uint32_t vertex_count,
                                        const ml_gop_frames *err)
{
    const size_t V = vertex_count;
    uint32_t j, k, a;
    for (a = 0; a < 3; a++) {
        axis_error_q(err->low + a, orig->low + a, quantized->low + a, V, h->step[0][a], h->bias[0][a]);
        for (j = 1; j <= lay->levels; j++)
            for (k = 0; k < lay->high_count[j]; k++)
                axis_error_q(err->high[j][k] + a, orig->high[j][k] + a, quantized->high[j][k] + a, V, h->step[j][a],
                             h->bias[j][a]);
    }
}

void ml_error_synth_gop_error(const ml_gop_header *h, const ml_gop_layout *lay, const ml_gop_frames *orig,
                              uint32_t vertex_count, const ml_gop_frames *err)
{
    const size_t V = vertex_count;
    uint32_t j, k, a;
    /* the GOP coder's rounding: to nearest in the low band, the dead zone above */
    for (a = 0; a < 3; a++) {
        const uint32_t s0 = h->step[0][a];
        axis_error(err->low + a, orig->low + a, V, s0, s0 / 2, h->bias[0][a]);
        for (j = 1; j <= lay->levels; j++) {
            const uint32_t sj = h->step[j][a], r = (uint32_t)(((uint64_t)sj * ML_HIGH_ROUNDING_16) >> 4);
            for (k = 0; k < lay->high_count[j]; k++)
                axis_error(err->high[j][k] + a, orig->high[j][k] + a, V, sj, r, h->bias[j][a]);
        }
    }
}

ml_status ml_error_synth_add(ml_error_synth *s, const ml_gop_header *h, const ml_gop_layout *lay,
                             const ml_gop_frames *orig, uint32_t vertex_count, uint32_t local_gop,
                             uint32_t seg_len)
{
    return ml_error_synth_add_quantized(s, h, lay, orig, NULL, vertex_count, local_gop, seg_len);
}

ml_status ml_error_synth_add_quantized(ml_error_synth *s, const ml_gop_header *h, const ml_gop_layout *lay,
                                       const ml_gop_frames *orig, const ml_gop_frames *quantized,
                                       uint32_t vertex_count, uint32_t local_gop, uint32_t seg_len)
{
    ml_lift_inv *t = &s->transform;
    ml_gop_frames fr;
    uint32_t j, k;
    if (local_gop == 0 && s->seg_open) {
        /* the previous segment ended: all its frames are computable */
        if (!measure(s)) return ML_ERR_OUT_OF_MEMORY;
        ml_lift_inv_reset(t);
        s->seg_taken = 0;
    }
    s->seg_open = 1;
    if (!ml_lift_inv_reserve(t, lay->high_count) || !(fr.low = ml_lift_inv_low_slot(t))) return ML_ERR_OUT_OF_MEMORY;
    for (j = 1; j <= s->levels; j++)
        for (k = 0; k < lay->high_count[j]; k++)
            if (!(fr.high[j][k] = ml_lift_inv_high_slot(t, j))) return ML_ERR_OUT_OF_MEMORY;
    if (quantized) ml_error_synth_gop_error_quantized(h, lay, orig, quantized, vertex_count, &fr);
    else ml_error_synth_gop_error(h, lay, orig, vertex_count, &fr);
    if (seg_len) ml_lift_inv_end(t, seg_len);
    return measure(s) ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

double ml_error_synth_sse_before(const ml_error_synth *s, uint32_t f)
{
    if (f == 0) return 0.0;
    if (f > s->frames || s->frames - f >= ML_SYNTH_HISTORY) return -1.0;
    return s->sse_after[(f - 1) % ML_SYNTH_HISTORY];
}
