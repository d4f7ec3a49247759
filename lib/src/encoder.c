/* The streaming encoder: frames in, chunks out.
 *
 * Each pushed frame is quantized to the integer grid and fed to the forward lifting
 * pipeline. A GOP's chunk is written as soon as every coefficient in its time range
 * is final — which, for the longer filters, is a few GOPs after its last frame — and
 * the transform then drops what it no longer needs, so memory follows the transform
 * window and never the stream length. A segment (K GOPs) ends the transform with
 * symmetric extension and starts afresh, so every segment decodes on its own. */
#include <math.h>
#include <string.h>

#include "meshlift.h"
#include "buffer.h"
#include "chunk.h"
#include "connectivity.h"
#include "gop_codec.h"
#include "grid.h"
#include "header.h"
#include "lifting.h"
#include "memory.h"
#include "quantizer.h"
#include "bytes.h"

struct ml_encoder {
    ml_allocator allocator;
    ml_encoder_config config;
    uint32_t vertex_count;
    uint32_t triangle_count;
    uint32_t *triangles;

    ml_grid grid;
    int started;              /* header and connectivity written */
    int finished;
    ml_status error;          /* sticky: after an error only destroy is allowed */

    ml_lift_fwd transform;
    uint32_t gop_size;
    uint32_t seg_frames;      /* frames pushed into the current segment */
    uint32_t seg_gops_done;   /* GOP chunks written for the current segment */
    uint32_t seg_ended;
    uint32_t frames_total;    /* frames pushed */
    uint32_t frames_coded;    /* frames covered by written GOP chunks */
    uint32_t gops_total;

    int32_t *grid_frame;      /* one frame on the grid */
    int32_t *scratch;
    ml_buffer chunk;
    uint32_t step[ML_MAX_LEVELS + 1];
};

void ml_encoder_config_default(ml_encoder_config *c)
{
    if (!c) return;
    memset(c, 0, sizeof(*c));
    c->filter = ML_FILTER_4_2;
    c->levels = 4;
    c->segment_gops = 8;
    c->grid_bits = 16;
    c->quality = 50.0f;
    c->fps_num = 30;
    c->fps_den = 1;
}

static int reserved_zero(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) if (p[i]) return 0;
    return 1;
}

static int config_valid(const ml_encoder_config *c)
{
    if (!c->write || !ml_filter_get(c->filter) || c->levels > ML_MAX_LEVELS) return 0;
    if (c->grid_bits < ML_MIN_GRID_BITS || c->grid_bits > ML_MAX_GRID_BITS) return 0;
    if (!c->lossless && !(c->quality >= 0.0f && c->quality <= 100.0f)) return 0;
    if (c->fps_num == 0 || c->fps_den == 0) return 0;
    if ((c->allocator.alloc == NULL) != (c->allocator.free == NULL)) return 0;
    if (!reserved_zero(c->reserved, sizeof(c->reserved))) return 0;
    /* the GOP index of a segment's last GOP must fit the format's u32 */
    if (c->segment_gops > (1u << 24)) return 0;
    return 1;
}

/* The first version's rule from one quality setting: a base step b for the low band
 * and b * 2^((N - j + 1) / 2) for the high band of level j, since the synthesis of a
 * level-j coefficient spreads over about 2^j frames and its error energy scales so.
 * quality 100 gives b = 1; every 9 points below doubles it. (Model-based bit
 * allocation replaces this rule.) */
static void steps_from_quality(const ml_encoder_config *c, uint32_t *step)
{
    uint32_t j;
    double b;
    if (c->lossless) {
        for (j = 0; j <= c->levels; j++) step[j] = 1;
        return;
    }
    b = pow(2.0, (100.0 - (double)c->quality) / 9.0);
    step[0] = (uint32_t)floor(b + 0.5);
    for (j = 1; j <= c->levels; j++) {
        double s = b * pow(2.0, (double)(c->levels - j + 1) / 2.0);
        step[j] = s >= (double)ML_STEP_MAX ? ML_STEP_MAX : (uint32_t)floor(s + 0.5);
    }
    for (j = 0; j <= c->levels; j++) if (step[j] < 1) step[j] = 1;
}

ml_status ml_encoder_create(const ml_encoder_config *config, uint32_t vertex_count,
                            const uint32_t *triangles, uint32_t triangle_count,
                            ml_encoder **out)
{
    ml_allocator a;
    ml_encoder *e;
    uint64_t i;
    size_t W;
    if (out) *out = NULL;
    if (!config || !out || vertex_count == 0 || (triangle_count && !triangles)) return ML_ERR_INVALID_ARGUMENT;
    if (!config_valid(config)) return ML_ERR_INVALID_ARGUMENT;
    /* 3*V int32 per frame must be addressable, and the decoder's hard limits apply */
    if (vertex_count > (1u << 26) || triangle_count > (1u << 28)) return ML_ERR_INVALID_ARGUMENT;
    for (i = 0; i < 3 * (uint64_t)triangle_count; i++)
        if (triangles[i] >= vertex_count) return ML_ERR_INVALID_ARGUMENT;
    a = ml_allocator_resolve(&config->allocator);
    e = (ml_encoder *)ml_alloc_zeroed(&a, 1, sizeof(*e));
    if (!e) return ML_ERR_OUT_OF_MEMORY;
    e->allocator = a;
    e->config = *config;
    e->vertex_count = vertex_count;
    e->triangle_count = triangle_count;
    e->gop_size = 1u << config->levels;
    W = 3 * (size_t)vertex_count;
    ml_buffer_init(&e->chunk, &e->allocator);
    e->triangles = (uint32_t *)ml_alloc_array(&e->allocator, 3 * (size_t)triangle_count, sizeof(uint32_t));
    e->grid_frame = (int32_t *)ml_alloc_array(&e->allocator, W, sizeof(int32_t));
    e->scratch = (int32_t *)ml_alloc_array(&e->allocator, W, sizeof(int32_t));
    if (!e->triangles || !e->grid_frame || !e->scratch ||
        !ml_lift_fwd_init(&e->transform, &e->allocator, ml_filter_get(config->filter), config->levels, W)) {
        ml_encoder_destroy(e);
        return ML_ERR_OUT_OF_MEMORY;
    }
    if (triangle_count) memcpy(e->triangles, triangles, 3 * (size_t)triangle_count * sizeof(uint32_t));
    steps_from_quality(config, e->step);
    *out = e;
    return ML_OK;
}

void ml_encoder_destroy(ml_encoder *e)
{
    ml_allocator a;
    if (!e) return;
    a = e->allocator;
    ml_lift_fwd_free(&e->transform);
    ml_buffer_free(&e->chunk);
    ml_free(&a, e->triangles);
    ml_free(&a, e->grid_frame);
    ml_free(&a, e->scratch);
    ml_free(&a, e);
}

static ml_status fail(ml_encoder *e, ml_status s) { e->error = s; return s; }

static ml_status write_chunk(ml_encoder *e, const char *type)
{
    if (e->chunk.failed) return ML_ERR_OUT_OF_MEMORY;
    if (e->chunk.size > 0xFFFFFFFFu - 16) return ML_ERR_OUT_OF_MEMORY;
    return ml_chunk_write(e->config.write, e->config.write_user, type, e->chunk.data, (uint32_t)e->chunk.size);
}

/* Signature, HEAD and CONN, once the grid is known. */
static ml_status start_stream(ml_encoder *e, const float *first_frame)
{
    ml_stream_info info;
    uint8_t head[ML_HEAD_SIZE];
    float mn[3], mx[3];
    ml_status s;
    if (e->config.use_bounds) {
        memcpy(mn, e->config.bounds_min, sizeof(mn));
        memcpy(mx, e->config.bounds_max, sizeof(mx));
    } else if (first_frame) {
        if (!ml_bounds_of(first_frame, e->vertex_count, mn, mx)) return ML_ERR_RANGE;
    } else {
        mn[0] = mn[1] = mn[2] = -1.0f;
        mx[0] = mx[1] = mx[2] = 1.0f;
    }
    if (!ml_grid_from_bounds(&e->grid, e->config.grid_bits, mn, mx)) return ML_ERR_INVALID_ARGUMENT;
    memset(&info, 0, sizeof(info));
    info.format_version = ML_FORMAT_VERSION;
    info.vertex_count = e->vertex_count;
    info.triangle_count = e->triangle_count;
    info.fps_num = e->config.fps_num;
    info.fps_den = e->config.fps_den;
    info.frame_count = e->config.frame_count;
    info.filter = e->config.filter;
    info.levels = e->config.levels;
    info.segment_gops = e->config.segment_gops;
    info.grid_bits = e->grid.bits;
    memcpy(info.grid_origin, e->grid.origin, sizeof(info.grid_origin));
    info.grid_step = e->grid.step;
    ml_header_pack(&info, head);
    if (e->config.write(e->config.write_user, ml_signature, ML_SIGNATURE_SIZE) != 0) return ML_ERR_WRITE;
    if ((s = ml_chunk_write(e->config.write, e->config.write_user, "HEAD", head, ML_HEAD_SIZE)) != ML_OK) return s;
    e->chunk.size = 0;
    if ((s = ml_conn_encode(e->triangles, e->triangle_count, &e->chunk, &e->allocator)) != ML_OK) return s;
    if ((s = write_chunk(e, "CONN")) != ML_OK) return s;
    e->started = 1;
    return ML_OK;
}

/* Is local GOP g of the current segment complete (all its coefficients final)? */
static int gop_ready(const ml_encoder *e, uint32_t g)
{
    const uint32_t N = e->config.levels;
    ml_gop_layout lay;
    uint32_t j;
    if (g * e->gop_size >= e->seg_frames) return 0;
    /* Before the segment's end is known, a GOP also waits for a frame after it, so
     * its "last of segment" flag is known when it is written. */
    if (!e->seg_ended && e->seg_frames <= (g + 1) * e->gop_size) return 0;
    if (ml_lift_fwd_low_count(&e->transform) <= g) return 0;
    ml_gop_layout_of(N, g, e->seg_ended ? e->seg_frames : 0, &lay);
    for (j = 1; j <= N; j++)
        if (ml_lift_fwd_high_count(&e->transform, j) < lay.high_first[j] + lay.high_count[j]) return 0;
    return 1;
}

static ml_status write_gop(ml_encoder *e, uint32_t g)
{
    const uint32_t N = e->config.levels;
    ml_gop_layout lay;
    ml_gop_header h;
    ml_gop_frames fr;
    uint32_t j, k, a, release[ML_MAX_LEVELS];
    const int last = e->seg_ended && (g + 1) * e->gop_size >= e->seg_frames;
    ml_status s;
    ml_gop_layout_of(N, g, e->seg_ended ? e->seg_frames : 0, &lay);
    memset(&h, 0, sizeof(h));
    h.gop_index = e->gops_total;
    h.flags = last ? ML_GOP_LAST_OF_SEGMENT : 0;
    h.frame_count = last ? e->seg_frames - g * e->gop_size : e->gop_size;
    for (j = 0; j <= N; j++)
        for (a = 0; a < 3; a++) {
            h.step[j][a] = e->step[j];
            /* reconstruct high bands a little above the dead-zone bins' lower edge */
            h.bias[j][a] = (j == 0 || e->step[j] == 1) ? 0 : 2;
        }
    fr.low = ml_frame_ring_at(&e->transform.low, g);
    for (j = 1; j <= N; j++)
        for (k = 0; k < lay.high_count[j]; k++)
            fr.high[j][k] = ml_frame_ring_at(&e->transform.stage[j - 1].high, lay.high_first[j] + k);
    e->chunk.size = 0;
    if ((s = ml_gop_encode(&e->chunk, &h, &lay, &fr, e->vertex_count, e->scratch)) != ML_OK) return s;
    if ((s = write_chunk(e, "GOPD")) != ML_OK) return s;
    for (j = 1; j <= N; j++) release[j - 1] = lay.high_first[j] + lay.high_count[j];
    ml_lift_fwd_release(&e->transform, release, g + 1);
    e->seg_gops_done++;
    e->gops_total++;
    e->frames_coded += h.frame_count;
    return ML_OK;
}

/* Writes every GOP that is ready; starts the next segment after the last one. */
static ml_status drain(ml_encoder *e)
{
    ml_status s;
    while (gop_ready(e, e->seg_gops_done)) {
        if ((s = write_gop(e, e->seg_gops_done)) != ML_OK) return s;
    }
    if (e->seg_ended && e->seg_gops_done * e->gop_size >= e->seg_frames) {
        ml_lift_fwd_reset(&e->transform);
        e->seg_frames = 0;
        e->seg_gops_done = 0;
        e->seg_ended = 0;
    }
    return ML_OK;
}

ml_status ml_encoder_push_frame(ml_encoder *e, const float *xyz)
{
    ml_status s;
    if (!e || !xyz) return ML_ERR_INVALID_ARGUMENT;
    if (e->error) return ML_ERR_STATE;
    if (e->finished) return ML_ERR_STATE;
    if (e->frames_total == 0xFFFFFFFFu) return ML_ERR_STATE;
    if (!e->started) {
        s = start_stream(e, xyz);
        if (s == ML_ERR_RANGE || s == ML_ERR_INVALID_ARGUMENT) return s; /* nothing written yet */
        if (s != ML_OK) return fail(e, s);
    }
    /* a frame off the grid is refused without consuming it */
    if (!ml_grid_quantize(&e->grid, xyz, e->vertex_count, e->grid_frame)) return ML_ERR_RANGE;
    if (!ml_lift_fwd_push(&e->transform, e->grid_frame)) return fail(e, ML_ERR_OUT_OF_MEMORY);
    e->seg_frames++;
    e->frames_total++;
    if (e->config.segment_gops && e->seg_frames == e->config.segment_gops * e->gop_size) {
        if (!ml_lift_fwd_end(&e->transform)) return fail(e, ML_ERR_OUT_OF_MEMORY);
        e->seg_ended = 1;
    }
    if ((s = drain(e)) != ML_OK) return fail(e, s);
    return ML_OK;
}

ml_status ml_encoder_finish(ml_encoder *e)
{
    ml_status s;
    uint8_t tail[8];
    if (!e) return ML_ERR_INVALID_ARGUMENT;
    if (e->error || e->finished) return ML_ERR_STATE;
    if (e->config.frame_count && e->config.frame_count != e->frames_total)
        return fail(e, ML_ERR_INVALID_ARGUMENT);
    if (!e->started && (s = start_stream(e, NULL)) != ML_OK) return fail(e, s);
    if (e->seg_frames > 0 && !e->seg_ended) {
        if (!ml_lift_fwd_end(&e->transform)) return fail(e, ML_ERR_OUT_OF_MEMORY);
        e->seg_ended = 1;
        if ((s = drain(e)) != ML_OK) return fail(e, s);
    }
    ml_put_u32(tail, e->frames_total);
    ml_put_u32(tail + 4, e->gops_total);
    if ((s = ml_chunk_write(e->config.write, e->config.write_user, "TAIL", tail, 8)) != ML_OK) return fail(e, s);
    e->finished = 1;
    return ML_OK;
}

uint32_t ml_encoder_frames_pending(const ml_encoder *e)
{
    return e ? e->frames_total - e->frames_coded : 0;
}
