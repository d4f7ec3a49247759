#include "gop_codec.h"

#include "bytes.h"
#include "coef_coder.h"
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

/* Residuals of the spatial prediction of q (stride 3) into res (contiguous). */
static void prediction_residuals(const ml_adjacency *adj, const int32_t *q, uint32_t V, int chain, int32_t *res)
{
    uint32_t v;
    for (v = 0; v < V; v++) res[v] = q[3 * (size_t)v] - ml_predict(adj, q, 3, v, chain);
}

ml_status ml_gop_encode(ml_buffer *out, const ml_gop_header *h, const ml_gop_layout *lay,
                        const ml_gop_frames *frames, uint32_t vertex_count, const ml_adjacency *adj,
                        int32_t *scratch)
{
    int32_t *residual = scratch + 3 * (size_t)vertex_count;
    ml_coef_model model[ML_MAX_LEVELS + 1][3];
    ml_range_encoder rc;
    uint32_t i, b, a, k;
    const size_t V = vertex_count;
    ml_buffer_append_u32(out, h->gop_index);
    ml_buffer_append_u8(out, h->flags);
    ml_buffer_append_u8(out, 0);
    ml_buffer_append_u16(out, h->frame_count);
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
        prediction_residuals(adj, scratch + a, vertex_count, 1, residual);
        ml_coef_encode(&rc, &model[0][a], residual, 1, vertex_count);
    }
    for (i = 1; i <= lay->levels; i++) {
        b = band_at(lay->levels, i);
        for (k = 0; k < lay->high_count[b]; k++) {
            for (a = 0; a < 3; a++) {
                const uint32_t step = h->step[b][a];
                ml_quantize_array(frames->high[b][k] + a, scratch + a, V, 3, step, rounding_of(b, step));
                prediction_residuals(adj, scratch + a, vertex_count, 0, residual);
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
    ml_reader r;
    uint32_t i, b, a;
    ml_reader_init(&r, p, size);
    h->gop_index = ml_read_u32(&r);
    h->flags = ml_read_u8(&r);
    if (ml_read_u8(&r) != 0) return ML_ERR_CORRUPT;
    h->frame_count = ml_read_u16(&r);
    if (h->flags & ~ML_GOP_LAST_OF_SEGMENT) return ML_ERR_CORRUPT;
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

/* Reconstructs quantized values in place; rejects magnitudes that could overflow. */
static int dequantize_axis(int32_t *x, size_t V, uint32_t step, uint32_t bias)
{
    const uint32_t off = ml_dequant_offset(step, bias), lim = ml_dequant_limit(step, off);
    size_t v;
    for (v = 0; v < V; v++) {
        int32_t q = x[3 * v];
        if ((q < 0 ? (uint32_t)0 - (uint32_t)q : (uint32_t)q) > lim) return 0;
        x[3 * v] = ml_dequantize(q, step, off);
    }
    return 1;
}

/* Turns decoded residuals (in place, stride 3) back into quantized values, vertex
 * by vertex: every earlier neighbour is already reconstructed. */
static int undo_prediction(const ml_adjacency *adj, int32_t *x, uint32_t V, int chain)
{
    uint32_t v;
    for (v = 0; v < V; v++) {
        int64_t q = (int64_t)x[3 * (size_t)v] + ml_predict(adj, x, 3, v, chain);
        if (q > ML_COEF_MAX || q < -(int64_t)ML_COEF_MAX) return 0;
        x[3 * (size_t)v] = (int32_t)q;
    }
    return 1;
}

ml_status ml_gop_decode(const uint8_t *data, uint32_t size, const ml_gop_header *h,
                        const ml_gop_layout *lay, const ml_gop_frames *frames,
                        uint32_t vertex_count, const ml_adjacency *adj)
{
    ml_coef_model model[ML_MAX_LEVELS + 1][3];
    ml_range_decoder rc;
    uint32_t i, b, a, k, v;
    const size_t V = vertex_count;
    for (b = 0; b <= lay->levels; b++)
        for (a = 0; a < 3; a++) ml_coef_model_init(&model[b][a]);
    if (size < 1 || data[0] != 0) return ML_ERR_CORRUPT;   /* the encoder's initial cache byte */
    ml_rdec_init(&rc, data, size);
    for (a = 0; a < 3; a++) {
        int32_t *x = frames->low + a;
        if (!ml_coef_decode(&rc, &model[0][a], x, 3, vertex_count)) return ML_ERR_CORRUPT;
        if (adj) {
            if (!undo_prediction(adj, x, vertex_count, 1)) return ML_ERR_CORRUPT;
        } else {
            int64_t acc = 0;   /* version 1: differences along the vertex index */
            for (v = 0; v < V; v++) {
                acc += x[3 * v];
                if (acc > ML_COEF_MAX || acc < -(int64_t)ML_COEF_MAX) return ML_ERR_CORRUPT;
                x[3 * v] = (int32_t)acc;
            }
        }
        if (!dequantize_axis(x, V, h->step[0][a], h->bias[0][a])) return ML_ERR_CORRUPT;
    }
    for (i = 1; i <= lay->levels; i++) {
        b = band_at(lay->levels, i);
        for (k = 0; k < lay->high_count[b]; k++) {
            for (a = 0; a < 3; a++) {
                int32_t *x = frames->high[b][k] + a;
                if (!ml_coef_decode(&rc, &model[b][a], x, 3, vertex_count)) return ML_ERR_CORRUPT;
                if (adj && !undo_prediction(adj, x, vertex_count, 0)) return ML_ERR_CORRUPT;
                if (!dequantize_axis(x, V, h->step[b][a], h->bias[b][a])) return ML_ERR_CORRUPT;
            }
        }
    }
    /* A valid payload is consumed exactly: the decoder reads the 5 flushed bytes
     * and never beyond them. */
    if (rc.overrun != 0 || rc.pos != size) return ML_ERR_CORRUPT;
    return ML_OK;
}
