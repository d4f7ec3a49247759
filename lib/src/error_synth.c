#include "error_synth.h"

#include <string.h>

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

/* slot = orig - slot over the 3V values of one coefficient frame */
static void to_error(int32_t *slot, const int32_t *orig, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) slot[i] = (int32_t)((int64_t)orig[i] - slot[i]);
}

ml_status ml_error_synth_add(ml_error_synth *s, const ml_gop_header *h, const ml_gop_layout *lay,
                             const ml_gop_frames *orig, const uint8_t *payload, uint32_t size,
                             uint32_t vertex_count, const ml_adjacency *adj, const int32_t *prev_low,
                             uint32_t local_gop, uint32_t seg_len)
{
    ml_lift_inv *t = &s->transform;
    ml_gop_header parsed;
    ml_gop_frames fr;
    uint32_t off, j, k;
    const size_t n = 3 * (size_t)vertex_count;
    ml_status st;
    if (local_gop == 0 && s->seg_open) {
        /* the previous segment ended: all its frames are computable */
        if (!measure(s)) return ML_ERR_OUT_OF_MEMORY;
        ml_lift_inv_reset(t);
        s->seg_taken = 0;
    }
    s->seg_open = 1;
    if ((st = ml_gop_parse_header(payload, size, s->levels, &parsed, &off)) != ML_OK) return st;
    (void)h;
    if (!ml_lift_inv_reserve(t, lay->high_count) || !(fr.low = ml_lift_inv_low_slot(t))) return ML_ERR_OUT_OF_MEMORY;
    for (j = 1; j <= s->levels; j++)
        for (k = 0; k < lay->high_count[j]; k++)
            if (!(fr.high[j][k] = ml_lift_inv_high_slot(t, j))) return ML_ERR_OUT_OF_MEMORY;
    if ((st = ml_gop_decode(payload + off, size - off, &parsed, lay, &fr, vertex_count, adj, prev_low)) != ML_OK) return st;
    to_error(fr.low, orig->low, n);
    for (j = 1; j <= s->levels; j++)
        for (k = 0; k < lay->high_count[j]; k++) to_error(fr.high[j][k], orig->high[j][k], n);
    if (seg_len) ml_lift_inv_end(t, seg_len);
    return measure(s) ? ML_OK : ML_ERR_OUT_OF_MEMORY;
}

double ml_error_synth_sse_before(const ml_error_synth *s, uint32_t f)
{
    if (f == 0) return 0.0;
    if (f > s->frames || s->frames - f >= ML_SYNTH_HISTORY) return -1.0;
    return s->sse_after[(f - 1) % ML_SYNTH_HISTORY];
}
