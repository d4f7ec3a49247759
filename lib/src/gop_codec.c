#include "gop_codec.h"
#include "predict_plan.h"

#include "bytes.h"
#include "coef_coder.h"
#include "coef_store.h"
#include "lifting.h"
#include "quantizer.h"
#include "range_coder.h"
#include "rd_curve.h"

void ml_gop_layout_of(uint32_t levels, uint32_t g, uint32_t seg_len, ml_gop_layout *out)
{
    uint32_t j;
    out->levels = levels;
    out->high_first[0] = out->high_count[0] = 0;
    for (j = 1; j <= levels; j++) {
        uint32_t per = 1u << (levels - j);
        uint32_t first = g * per, end = first + per;
        if (seg_len) {
            uint32_t nd = ml_lift_low_length(seg_len, j - 1) / 2;
            if (end > nd) end = nd;
        }
        out->high_first[j] = first;
        out->high_count[j] = end > first ? end - first : 0;
    }
}

/* Bands in coding order: LF, HF_N, ..., HF_1. */
static uint32_t band_at(uint32_t levels, uint32_t i) { return i == 0 ? 0 : levels + 1 - i; }

/* Encoder quantizer rounding in 1/16 of the step: round to nearest for the low
 * band, a dead zone for the high bands (most of their values are near zero). */
static uint32_t rounding_of(uint32_t band, uint32_t step)
{
    return band == 0 ? step / 2 : (uint32_t)(((uint64_t)step * ML_HIGH_ROUNDING_16) >> 4);
}

/* Residuals of the spatial prediction of q (stride 3) into res (contiguous); a vertex
 * with one to four earlier neighbours without a loop (ml_predict4). */
static void prediction_residuals(const ml_adjacency *adj, const int32_t *q, uint32_t V, int chain, int32_t *res)
{
    const uint32_t *start = adj->start, *nb = adj->earlier;
    uint32_t v;
    for (v = 0; v < V; v++) {
        const uint32_t s = start[v], n = start[v + 1] - s;
        if (n - 1u < 4u) {
            res[v] = q[3 * (size_t)v] - ml_predict4(nb + s, n, q, 3);
        } else {
            res[v] = q[3 * (size_t)v] - ml_predict(adj, q, 3, v, chain);
        }
    }
}

#define lf_temporal ml_lf_temporal

/* q -= its temporal prediction, over one axis (stride 3). */
static void lf_subtract_temporal(int32_t *q, const int32_t *prev, uint32_t V, uint32_t step)
{
    uint32_t v;
    for (v = 0; v < V; v++) q[3 * (size_t)v] = (int32_t)((int64_t)q[3 * (size_t)v] - lf_temporal(prev[3 * (size_t)v], step));
}

static int all_below(const int32_t *x, size_t n, size_t stride, int64_t bound)
{
    size_t i;
    for (i = 0; i < n; i++) {
        const int64_t v = x[i * stride];
        if (v >= bound || v <= -bound) return 0;
    }
    return 1;
}

uint32_t ml_gop_lf_modes(const ml_gop_header *h, const int32_t *low, const int32_t *prev_low,
                         uint32_t vertex_count, const ml_adjacency *adj, const float *cost_table,
                         int32_t *scratch)
{
    const size_t V = vertex_count;
    int32_t *q = scratch, *spatial = scratch + 3 * V, *temporal = scratch + 4 * V;
    uint32_t a, modes = 0;
    ml_coef_model model;
    if (!prev_low || !adj) return 0;
    for (a = 0; a < 3; a++) {
        const uint32_t step = h->step[0][a];
        double cost_spatial, cost_temporal;
        uint32_t v;
        int ok = 1;
        ml_quantize_array(low + a, q + a, V, 3, step, rounding_of(0, step));
        prediction_residuals(adj, q + a, vertex_count, 1, spatial);
        /* the difference can be twice a value's range: keep it where the format
         * allows (|d| <= 2^30, residuals below the coder's limit), else stay spatial */
        for (v = 0; v < vertex_count && ok; v++) {
            const int64_t d = (int64_t)q[3 * (size_t)v + a] - lf_temporal(prev_low[3 * (size_t)v + a], step);
            if (d > ML_COEF_MAX || d < -(int64_t)ML_COEF_MAX) ok = 0;
            else q[3 * (size_t)v + a] = (int32_t)d;
        }
        if (!ok) continue;
        prediction_residuals(adj, q + a, vertex_count, 1, temporal);
        if (!all_below(temporal, V, 1, ML_COEF_MAX)) continue;
        ml_coef_model_init(&model);
        cost_spatial = ml_coef_cost(&model, cost_table, spatial, 1, vertex_count, 1, 0);
        ml_coef_model_init(&model);
        cost_temporal = ml_coef_cost(&model, cost_table, temporal, 1, vertex_count, 1, 0);
        if (cost_temporal < cost_spatial) modes |= ML_GOP_LF_TEMPORAL(a);
    }
    return modes;
}

void ml_gop_lf_reconstruct(const ml_gop_header *h, const int32_t *low, uint32_t vertex_count, int32_t *out)
{
    const size_t V = vertex_count;
    uint32_t a;
    size_t v;
    for (a = 0; a < 3; a++) {
        const uint32_t step = h->step[0][a], off = ml_dequant_offset(step, h->bias[0][a]);
        ml_quantize_array(low + a, out + a, V, 3, step, rounding_of(0, step));
        for (v = 0; v < V; v++) out[3 * v + a] = ml_dequantize(out[3 * v + a], step, off);
    }
}

ml_status ml_gop_encode(ml_buffer *out, const ml_gop_header *h, const ml_gop_layout *lay,
                        const ml_gop_frames *frames, uint32_t vertex_count, const ml_adjacency *adj,
                        const int32_t *prev_low, int32_t *scratch)
{
    return ml_gop_encode_keep(out, h, lay, frames, vertex_count, adj, prev_low, scratch, NULL);
}

ml_status ml_gop_encode_keep(ml_buffer *out, const ml_gop_header *h, const ml_gop_layout *lay,
                             const ml_gop_frames *frames, uint32_t vertex_count, const ml_adjacency *adj,
                             const int32_t *prev_low, int32_t *scratch, const ml_gop_frames *quantized)
{
    int32_t *residual = scratch + 3 * (size_t)vertex_count;
    const ml_predict_plan *plan = ml_predict_plan_of(adj, vertex_count);
    ml_coef_model model[ML_MAX_LEVELS + 1][3];
    ml_range_encoder rc;
    uint32_t i, b, a, k;
    const size_t V = vertex_count;
    ml_buffer_append_u32(out, h->gop_index);
    ml_buffer_append_u8(out, h->flags);
    ml_buffer_append_u8(out, 0);
    ml_buffer_append_u16(out, h->frame_count);
    if (h->mixed) ml_buffer_append_u32(out, h->first_frame);
    for (i = 0; i <= lay->levels; i++) {
        b = band_at(lay->levels, i);
        for (a = 0; a < 3; a++) {
            ml_buffer_append_varint(out, h->step[b][a]);
            ml_buffer_append_u8(out, h->bias[b][a]);
        }
    }
    for (b = 0; b <= lay->levels; b++)
        for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
    ml_renc_init(&rc, out);
    /* low band: quantize, then the prediction residuals (with no earlier neighbour,
     * from the previous vertex) */
    for (a = 0; a < 3; a++) {
        const uint32_t step = h->step[0][a];
        ml_quantize_array(frames->low + a, scratch + a, V, 3, step, rounding_of(0, step));
        if (quantized) {
            size_t v;
            for (v = 0; v < V; v++) quantized->low[3 * v + a] = scratch[3 * v + a];
        }
        if (h->flags & ML_GOP_LF_TEMPORAL(a)) lf_subtract_temporal(scratch + a, prev_low + a, vertex_count, step);
        prediction_residuals(adj, scratch + a, vertex_count, 1, residual);
        ml_coef_encode(&rc, &model[0][a], residual, 1, vertex_count);
    }
    for (i = 1; i <= lay->levels; i++) {
        b = band_at(lay->levels, i);
        for (k = 0; k < lay->high_count[b]; k++) {
            int32_t *q = quantized ? quantized->high[b][k] : scratch;
            for (a = 0; a < 3; a++) {
                const uint32_t step = h->step[b][a];
                ml_quantize_array(frames->high[b][k] + a, q + a, V, 3, step, rounding_of(b, step));
            }
            if (plan) {
                /* the three axes' residuals at once (predict_plan.h: the same values) */
                ml_predict_plan_residuals3(plan, adj, q, 0);
                for (a = 0; a < 3; a++) ml_coef_encode(&rc, &model[b][a], plan->y + a, 4, vertex_count);
                continue;
            }
            for (a = 0; a < 3; a++) {
                prediction_residuals(adj, q + a, vertex_count, 0, residual);
                ml_coef_encode(&rc, &model[b][a], residual, 1, vertex_count);
            }
        }
    }
    ml_renc_flush(&rc);
    return out->failed ? ML_ERR_OUT_OF_MEMORY : ML_OK;
}

ml_status ml_gop_parse_header(const uint8_t *p, uint32_t size, uint32_t levels,
                              ml_gop_header *h, uint32_t *data_offset)
{
    return ml_gop_parse_header_mode(p, size, levels, 0, h, data_offset);
}

ml_status ml_gop_parse_header_mode(const uint8_t *p, uint32_t size, uint32_t levels, int mixed,
                                   ml_gop_header *h, uint32_t *data_offset)
{
    const uint32_t known = ML_GOP_LAST_OF_SEGMENT | ML_GOP_LF_TEMPORAL_ALL | (mixed ? ML_GOP_SEGMENT_START : 0);
    ml_reader r;
    uint32_t i, b, a;
    ml_reader_init(&r, p, size);
    h->gop_index = ml_read_u32(&r);
    h->flags = ml_read_u8(&r);
    if (ml_read_u8(&r) != 0) return ML_ERR_CORRUPT;
    h->frame_count = ml_read_u16(&r);
    h->mixed = mixed;
    h->first_frame = mixed ? ml_read_u32(&r) : 0;
    /* the low-band modes and the segment start are checked by the decoder, which
     * knows the version and the GOP's place in its segment */
    if (h->flags & ~known) return ML_ERR_CORRUPT;
    for (i = 0; i <= levels; i++) {
        b = band_at(levels, i);
        for (a = 0; a < 3; a++) {
            h->step[b][a] = ml_read_varint(&r);
            h->bias[b][a] = ml_read_u8(&r);
            if (h->step[b][a] == 0 || h->step[b][a] > ML_STEP_MAX || h->bias[b][a] > 15) return ML_ERR_CORRUPT;
        }
    }
    if (r.failed) return ML_ERR_CORRUPT;
    *data_offset = (uint32_t)r.pos;
    return ML_OK;
}

/* Whether every |q| of one axis (stride 3) is within what its step can reconstruct
 * below 2^30. */
static int within_limit_axis(const int32_t *x, size_t V, uint32_t step, uint32_t bias)
{
    const uint32_t off = ml_dequant_offset(step, bias), lim = ml_dequant_limit(step, off);
    size_t v;
    for (v = 0; v < V; v++) {
        const int32_t q = x[3 * v];
        if ((q < 0 ? (uint32_t)0 - (uint32_t)q : (uint32_t)q) > lim) return 0;
    }
    return 1;
}

/* Reconstructs quantized values in place; rejects magnitudes that could overflow
 * (format version 1's path: checked first, then reconstructed). */
static int dequantize_axis(int32_t *x, size_t V, uint32_t step, uint32_t bias)
{
    const uint32_t off = ml_dequant_offset(step, bias);
    size_t v;
    if (!within_limit_axis(x, V, step, bias)) return 0;
    for (v = 0; v < V; v++) x[3 * v] = ml_dequantize(x[3 * v], step, off);
    return 1;
}

/* Format version 2, one coefficient frame: x holds the decoded prediction residuals
 * of the three axes (xyz interleaved). Turns them into quantized values in place,
 * vertex by vertex (every earlier neighbour is already reconstructed), the three
 * axes in one pass: x[3v + a] += ml_predict(adj, x + a, 3, v, chain). Fails when a
 * value's magnitude passes lim[a] (ml_dequant_limit, which is below ML_COEF_MAX, so
 * this is the check of both the prediction and the dequantization).
 *
 * Most vertices (those with one to five earlier neighbours, at most four besides
 * v - 1) take a path without a loop or a branch on the neighbour count: four list
 * entries are read from the list's start (the lists are padded, so this stays in
 * the array) and each slot past the neighbours other than v - 1 reads a zero triple
 * instead (one pointer selected per slot, not the twelve values masked off: 1.09x
 * samba's decode), and the value of v - 1 (a neighbour of nearly every vertex
 * in traversal order; it is the last of the sorted list) is taken from a register
 * rather than reloaded from the store just made, which shortens the chain from one
 * vertex to the next. Every value is below 2^30 in magnitude, so the sums are exact
 * in 64 bits and the true sum times R(n) lies in (-2^62, 2^62): the product modulo
 * 2^64 (unsigned, so its wrap is defined) plus the offsets gives ml_floor16 of it
 * exactly. */
static int undo_prediction3(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain, const uint32_t lim[3])
{
    static const int32_t zero3[3] = { 0, 0, 0 };   /* the slots past the neighbours read this */
    const uint32_t *start = adj->start, *nb = adj->earlier;
    const uint64_t l0 = lim[0], l1 = lim[1], l2 = lim[2];
    const uint64_t round = 32768u + ((uint64_t)1 << 62);
    const int64_t big = (int64_t)1 << 46;
    int64_t q0 = 0, q1 = 0, q2 = 0;   /* the values of vertex v - 1 */
    uint32_t v, s = start[0];
    for (v = 0; v < V; v++) {
        const uint32_t e = start[v + 1], n = e - s;
        int32_t *xv = x + 3 * (size_t)v;
        const uint32_t prev = n - 1 < 5 && nb[e - 1] + 1 == v;
        const uint32_t others = n - prev;
        if (n - 1 < 5 && others <= 4) {
            const uint64_t R = ml_predict_reciprocal[n];
            const int64_t pm = -(int64_t)prev;
            const uint32_t *l = nb + s;
            const int32_t *n0 = others > 0 ? x + 3 * (size_t)l[0] : zero3;
            const int32_t *n1 = others > 1 ? x + 3 * (size_t)l[1] : zero3;
            const int32_t *n2 = others > 2 ? x + 3 * (size_t)l[2] : zero3;
            const int32_t *n3 = others > 3 ? x + 3 * (size_t)l[3] : zero3;
#define OTHERS(a) ((int64_t)n0[a] + n1[a] + n2[a] + n3[a])
            const int64_t s0 = OTHERS(0), s1 = OTHERS(1), s2 = OTHERS(2);
#undef OTHERS
            q0 = xv[0] + ((int64_t)(((uint64_t)(s0 + (q0 & pm)) * R + round) >> 16) - big);
            q1 = xv[1] + ((int64_t)(((uint64_t)(s1 + (q1 & pm)) * R + round) >> 16) - big);
            q2 = xv[2] + ((int64_t)(((uint64_t)(s2 + (q2 & pm)) * R + round) >> 16) - big);
        } else {
            q0 = (int64_t)xv[0] + ml_predict(adj, x + 0, 3, v, chain);
            q1 = (int64_t)xv[1] + ml_predict(adj, x + 1, 3, v, chain);
            q2 = (int64_t)xv[2] + ml_predict(adj, x + 2, 3, v, chain);
        }
        /* |q| <= lim, as one unsigned comparison each */
        if (((uint64_t)q0 + l0 > 2 * l0) | ((uint64_t)q1 + l1 > 2 * l1) | ((uint64_t)q2 + l2 > 2 * l2)) return 0;
        xv[0] = (int32_t)q0;
        xv[1] = (int32_t)q1;
        xv[2] = (int32_t)q2;
        s = e;
    }
    return 1;
}

/* The plan's undo where the decoder made one and the limits allow it (the same
 * values: predict_plan.h), else undo_prediction3. */
static int undo3(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain, const uint32_t lim[3])
{
    const ml_predict_plan *plan = ml_predict_plan_of(adj, V);
    if (plan && ml_predict_plan_applies(lim)) return ml_predict_plan_undo3(plan, adj, x, chain, lim);
    return undo_prediction3(adj, x, V, chain, lim);
}

/* Adds the temporal prediction to the flagged low-band axes of x (their decoded
 * differences) and checks each result against its axis' limit. */
static int lf_add_temporal(int32_t *x, const int32_t *prev, uint32_t V, uint32_t flags, const uint32_t step[3],
                           const uint32_t lim[3])
{
    uint32_t a, v;
    for (a = 0; a < 3; a++) {
        if (!(flags & ML_GOP_LF_TEMPORAL(a))) continue;
        for (v = 0; v < V; v++) {
            const size_t i = 3 * (size_t)v + a;
            const int64_t q = (int64_t)x[i] + lf_temporal(prev[i], step[a]);
            if (q > (int64_t)lim[a] || q < -(int64_t)lim[a]) return 0;
            x[i] = (int32_t)q;
        }
    }
    return 1;
}

ml_status ml_gop_decode(const uint8_t *data, uint32_t size, const ml_gop_header *h,
                        const ml_gop_layout *lay, const ml_gop_frames *frames,
                        uint32_t vertex_count, const ml_adjacency *adj, const int32_t *prev_low)
{
    return ml_gop_decode_to(data, size, h, lay, frames, vertex_count, adj, prev_low, NULL);
}

ml_status ml_gop_decode_to(const uint8_t *data, uint32_t size, const ml_gop_header *h,
                           const ml_gop_layout *lay, const ml_gop_frames *frames,
                           uint32_t vertex_count, const ml_adjacency *adj, const int32_t *prev_low,
                           const ml_gop_sink *sink)
{
    const uint32_t temporal = h->flags & ML_GOP_LF_TEMPORAL_ALL;
    ml_coef_model model[ML_MAX_LEVELS + 1][3];
    ml_range_decoder rc;
    uint32_t i, b, a, k, v;
    const size_t V = vertex_count;
    for (b = 0; b <= lay->levels; b++)
        for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
    if (size < 1 || data[0] != 0) return ML_ERR_CORRUPT;   /* the encoder's initial cache byte */
    if (temporal && (!prev_low || !adj)) return ML_ERR_CORRUPT;
    ml_rdec_init(&rc, data, size);
    if (adj) {
        /* Format version 2. Each coefficient frame's three arrays are decoded first
         * (their coding does not depend on the prediction), then reconstructed
         * together; any failure fails the GOP, so the order of the checks does not
         * matter. */
        for (i = 0; i <= lay->levels; i++) {
            uint32_t lim[3], off[3], step[3], count;
            b = band_at(lay->levels, i);
            count = i == 0 ? 1 : lay->high_count[b];
            for (a = 0; a < 3; a++) {
                step[a] = h->step[b][a];
                off[a] = ml_dequant_offset(step[a], h->bias[b][a]);
                lim[a] = ml_dequant_limit(step[a], off[a]);
            }
            for (k = 0; k < count; k++) {
                int32_t *x = i == 0 ? frames->low : sink ? sink->scratch : frames->high[b][k];
                int zero = 1;
                for (a = 0; a < 3; a++) {
                    const int r = ml_coef_decode(&rc, &model[b][a], x + a, 3, vertex_count);
                    if (!r) return ML_ERR_CORRUPT;
                    zero &= r == 2;
                }
                /* three arrays coded all zero (a sixth of samba's frames at KG 0.3%):
                 * the prediction of zeros is zero, so are the values and their
                 * dequantization; no pass over the frame is needed (the low band's
                 * temporal prediction is not zero, so it takes the full path) */
                if (zero && !(i == 0 && temporal)) {
                    if (i > 0 && sink && !sink->put(sink->user, b, NULL, step, off)) return ML_ERR_OUT_OF_MEMORY;
                    continue;
                }
                if (i == 0 && temporal) {
                    /* the spatial prediction rebuilds the differences to the temporal
                     * prediction (each within 2^30), then the values (within lim) */
                    uint32_t lim_d[3];
                    for (a = 0; a < 3; a++) lim_d[a] = (temporal & ML_GOP_LF_TEMPORAL(a)) ? ML_COEF_MAX : lim[a];
                    if (!undo3(adj, x, vertex_count, 1, lim_d)) return ML_ERR_CORRUPT;
                    if (!lf_add_temporal(x, prev_low, vertex_count, temporal, step, lim)) return ML_ERR_CORRUPT;
                } else if (!undo3(adj, x, vertex_count, i == 0, lim)) {
                    return ML_ERR_CORRUPT;
                }
                if (i > 0 && sink) {
                    if (!sink->put(sink->user, b, x, step, off)) return ML_ERR_OUT_OF_MEMORY;
                    continue;
                }
                ml_dequantize3(x, 3 * V, step, off);
            }
        }
    } else {
        for (a = 0; a < 3; a++) {
            int32_t *x = frames->low + a;
            int64_t acc = 0;   /* version 1: differences along the vertex index */
            if (!ml_coef_decode(&rc, &model[0][a], x, 3, vertex_count)) return ML_ERR_CORRUPT;
            for (v = 0; v < V; v++) {
                acc += x[3 * v];
                if (acc > ML_COEF_MAX || acc < -(int64_t)ML_COEF_MAX) return ML_ERR_CORRUPT;
                x[3 * v] = (int32_t)acc;
            }
            if (!dequantize_axis(x, V, h->step[0][a], h->bias[0][a])) return ML_ERR_CORRUPT;
        }
        for (i = 1; i <= lay->levels; i++) {
            b = band_at(lay->levels, i);
            for (k = 0; k < lay->high_count[b]; k++) {
                uint32_t step[3], off[3];
                for (a = 0; a < 3; a++) {
                    int32_t *x = (sink ? sink->scratch : frames->high[b][k]) + a;
                    if (!ml_coef_decode(&rc, &model[b][a], x, 3, vertex_count)) return ML_ERR_CORRUPT;
                    if (!(sink ? within_limit_axis(x, V, h->step[b][a], h->bias[b][a])
                               : dequantize_axis(x, V, h->step[b][a], h->bias[b][a]))) return ML_ERR_CORRUPT;
                    step[a] = h->step[b][a];
                    off[a] = ml_dequant_offset(step[a], h->bias[b][a]);
                }
                if (sink && !sink->put(sink->user, b, sink->scratch, step, off)) return ML_ERR_OUT_OF_MEMORY;
            }
        }
    }
    /* A valid payload is consumed exactly: the decoder reads the 5 flushed bytes
     * and never beyond them. */
    if (rc.overrun != 0 || rc.pos != size) return ML_ERR_CORRUPT;
    return ML_OK;
}
