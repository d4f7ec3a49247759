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
#include "mesh_adjacency.h"
#include "predict_plan.h"
#include "memory.h"
#include "quantizer.h"
#include "bytes.h"
#include "band_weights.h"
#include "bit_allocation.h"
#include "rd_curve.h"
#include "coef_coder.h"
#include "error_synth.h"
#include "basis_segment.h"
#include "encoder_internal.h"
#include "segment_error.h"
#include "mesh_share.h"

struct ml_encoder {
    ml_allocator allocator;
    ml_encoder_config config;
    uint32_t vertex_count;
    uint32_t triangle_count;
    uint32_t *triangles;
    uint32_t *vertex_order;   /* input vertex -> coded index (CONN method 1), or NULL */
    float *permuted;          /* a pushed frame in coded vertex order */
    ml_conn_info conn_info;   /* how CONN was coded (ml_encoder_get_connectivity) */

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

    ml_adjacency adj;         /* earlier neighbours in coded vertex order (spatial prediction) */
    ml_predict_plan pplan;    /* ... laid out per vertex for the residuals (adj.plan) */
    ml_rd_sample sample;      /* what the sampled rate simulation reads (rd_curve.h) */
    int sampled;              /* ... if it samples arrays of vertex_count values */
    int32_t *compact;         /* every subband array's values at sample.needed, and the
                               * previous low band's (3 more arrays) */
    size_t compact_capacity;
    const int32_t *compact_at[3 * (ML_MAX_LEVELS + 1)][ML_MAX_GOP_HIGH];
    int32_t *grid_frame;      /* one frame on the grid */
    int32_t *scratch;         /* 5V */
    int32_t *prev_low;        /* the previous GOP's low band as the decoder has it (3V) */
    int have_prev_low;        /* ... in the current segment */
    unsigned disabled_tools;  /* encoder_internal.h (benchmarks only; 0 by default) */
    ml_buffer chunk;
    ml_buffer app_chunks;     /* application chunks added before the stream started:
                               * type (4), size (u32), payload, one after another */
    uint32_t step[ML_MAX_LEVELS + 1];   /* the rule's steps (ML_ALLOCATION_RULE) */
    uint32_t fixed_step[ML_MAX_LEVELS + 1][3]; /* ML_ALLOCATION_FIXED */

    /* bit allocation */
    double weight[ML_MAX_LEVELS + 1];   /* synthesis energy of a coefficient of each band */
    int32_t *ordered;         /* 2V values of scratch for the rate simulation */
    uint32_t *mag_sorted, *mag_value, *mag_count; /* its magnitudes sorted, and their runs */
    size_t mag_capacity;
    ml_rd_curve curve[3 * (ML_MAX_LEVELS + 1)];
    ml_rd_source source[3 * (ML_MAX_LEVELS + 1)];
    const int32_t *arrays[3 * (ML_MAX_LEVELS + 1)][ML_MAX_GOP_HIGH];
    ml_magnitudes sorted[3 * (ML_MAX_LEVELS + 1)];
    /* near segment ends: a multiset per coefficient frame, scaled by its weight */
    ml_magnitudes frame_sorted[3 * (ML_MAX_LEVELS + 1)][ML_MAX_GOP_HIGH];
    double frame_scale[3 * (ML_MAX_LEVELS + 1)][ML_MAX_GOP_HIGH];
    double frame_weight[ML_MAX_LEVELS + 1][ML_MAX_GOP_HIGH];
    float cost_table[ML_COST_TABLE_SIZE];
    double *weight_scratch;   /* for the weights of GOPs near segment ends */
#define ML_DEV_RING 64
    double gop_deviation[ML_DEV_RING]; /* sum over a GOP's frames of |x - frame mean|^2 (grid units) */
    double diagonal_grid;     /* first frame's bounding-box diagonal in grid steps */
    double fixed_bits;        /* signature, HEAD, CONN and TAIL */
    double lambda_min, lambda_max; /* lambdas used so far */
    double rate_carry;        /* rate target: bits earlier GOPs left (or overspent) */

    /* two-pass analysis: the sequence's totals at each lambda of a fixed grid */
#define ML_ANALYSIS_LAMBDAS 721    /* log2 lambda = -20, -19.875, ..., 70 */
#define ML_ANALYSIS_LOG2(l) (-20.0 + 0.125 * (l))
    double analysis_bits[ML_ANALYSIS_LAMBDAS];
    double analysis_wsse[ML_ANALYSIS_LAMBDAS];
    double analysis_overhead_bits;  /* GOP chunk framing and headers */
    double analysis_deviation;      /* sum of the frames' deviations (KG denominator) */
    double analysis_beta;           /* real over modelled distortion, measured on the way */
    double analysis_rate_model, analysis_rate_real; /* rate targets: bits modelled and coded */

    /* streaming quality targets: one slope for the stream (see code_gop) */
    double stream_wsse[ML_ANALYSIS_LAMBDAS]; /* every GOP so far at each grid lambda */
    double stream_allowed;    /* the distortion the target allows those GOPs */
    uint32_t stream_gops;     /* GOPs coded for the target */
    double stream_model;      /* their modelled distortion */
    uint32_t measured_gops;   /* the first of them whose frames were all measured */
    double measured_model, measured_real; /* their modelled and real distortion */
    double gop_model[ML_DEV_RING];  /* each coded GOP's modelled distortion */
    double gop_allow[ML_DEV_RING];  /* ... and the part of the target it may take */
    uint32_t gop_end[ML_DEV_RING];  /* ... and the stream frame after its last */
    ml_error_synth synth;     /* the real error of what was coded, a little behind */
    int32_t *quant_buf;       /* the GOP's quantized coefficients as last coded, for it */
    ml_gop_frames quant;      /* ... as frames (quant.low NULL: not kept) */
    int use_synth;

    /* basis mode (spec/format.md section 14): each segment is buffered on the grid,
     * frame-major, and coded as one BSEG chunk once complete */
    int32_t *bseg_frames;     /* bseg_cap frames of 3V */
    uint32_t bseg_cap;
    uint32_t bseg_fill;       /* frames buffered */
    double bseg_deviation;    /* their deviations (the KG target's denominator) */
    /* mixed mode: the segment is buffered as for the basis mode (segment_gops GOPs),
     * then coded both ways; the lifting way's chunks are captured here first */
    ml_buffer capture;
    ml_buffer capture_best;   /* with a target: the lifting trial closest to it */
    uint32_t mixed_segments;  /* segments written */
    double trial_lambda;      /* > 0: the slope of the lifting trial being coded (a
                               * target's search), in place of the quality's */

    ml_rd_plan plan;          /* ML_TARGET_PLAN */
    double plan_used;         /* bits or weighted error spent so far */
    double plan_model_bits;   /* the bits the model expected for them (rate plans) */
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
    c->target = ML_TARGET_QUALITY;
    c->allocation = ML_ALLOCATION_RD;
}

static int reserved_zero(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) if (p[i]) return 0;
    return 1;
}

static int config_valid(const ml_encoder_config *c)
{
    if ((!c->write && !c->analysis_only) || !ml_filter_get(c->filter) || c->levels > ML_MAX_LEVELS) return 0;
    if (c->grid_bits < ML_MIN_GRID_BITS || c->grid_bits > ML_MAX_GRID_BITS) return 0;
    if (!c->lossless && !(c->quality >= 0.0f && c->quality <= 100.0f)) return 0;
    if (c->fps_num == 0 || c->fps_den == 0) return 0;
    if ((int)c->target < 0 || (int)c->target > ML_TARGET_PLAN) return 0;
    if (c->target == ML_TARGET_PLAN &&
        (!c->plan || !(c->plan->lambda_low > 0.0) || c->plan->lambda_high < c->plan->lambda_low ||
         !(c->plan->budget >= 0.0) || c->plan->frames == 0)) return 0;
    if ((int)c->allocation < 0 || (int)c->allocation > ML_ALLOCATION_FIXED) return 0;
    if (c->allocation == ML_ALLOCATION_FIXED) {
        uint32_t i;
        if (!c->fixed_steps) return 0;
        for (i = 0; i < 3 * (c->levels + 1); i++)
            if (c->fixed_steps[i] < 1 || c->fixed_steps[i] > ML_STEP_MAX) return 0;
    }
    if (c->target != ML_TARGET_QUALITY && c->target != ML_TARGET_PLAN && !c->lossless &&
        !(c->target_value > 0.0 && c->target_value < 1e30))
        return 0;
    if (c->allocation != ML_ALLOCATION_RD && c->target != ML_TARGET_QUALITY) return 0;
    if ((c->allocator.alloc == NULL) != (c->allocator.free == NULL)) return 0;
    if (!reserved_zero(c->reserved, sizeof(c->reserved)) || !reserved_zero(c->reserved_end, sizeof(c->reserved_end)))
        return 0;
    if (c->reorder < ML_REORDER_NONE || c->reorder > ML_REORDER_TRIANGLES ||
        (c->triangle_list != 0 && c->triangle_list != 1))
        return 0;
    /* the GOP index of a segment's last GOP must fit the format's u32 */
    if (c->segment_gops > ML_MAX_SEGMENT_GOPS) return 0;
    if ((int)c->mode < 0 || (int)c->mode > ML_MODE_MIXED) return 0;
    /* the mixed mode: lossy, one pass (quality and lambda: one slope; error and rate
     * targets: each segment meets its share), segments of K GOPs that a BSEG can
     * hold too */
    if (c->mode == ML_MODE_MIXED &&
        (c->lossless || c->allocation != ML_ALLOCATION_RD || c->analysis_only || c->target == ML_TARGET_PLAN ||
         c->segment_gops == 0 || (uint64_t)c->segment_gops << c->levels > ML_BSEG_MAX_FRAMES))
        return 0;
    /* the basis mode: lossy, the Lagrangian allocation; two passes through an
     * analysis and ML_TARGET_LAMBDA (no plan: one slope meets a target closely, the
     * segments' totals are smooth in lambda) */
    if (c->mode == ML_MODE_BASIS &&
        (c->lossless || c->allocation != ML_ALLOCATION_RD || c->target == ML_TARGET_PLAN))
        return 0;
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
    ml_buffer_init(&e->app_chunks, &e->allocator);
    ml_buffer_init(&e->capture, &e->allocator);
    ml_buffer_init(&e->capture_best, &e->allocator);
    e->triangles = (uint32_t *)ml_alloc_array(&e->allocator, 3 * (size_t)triangle_count, sizeof(uint32_t));
    e->grid_frame = (int32_t *)ml_alloc_array(&e->allocator, W, sizeof(int32_t));
    e->scratch = (int32_t *)ml_alloc_array(&e->allocator, W + 2 * (size_t)vertex_count, sizeof(int32_t));
    e->prev_low = (int32_t *)ml_alloc_array(&e->allocator, W, sizeof(int32_t));
    /* zeroed: the sampled rate simulation's predictions read (and mask off) values of
     * vertices it does not quantize */
    e->ordered = (int32_t *)ml_alloc_zeroed(&e->allocator, 2 * (size_t)vertex_count, sizeof(int32_t));
    if (!e->triangles || !e->grid_frame || !e->scratch || !e->prev_low || !e->ordered ||
        !ml_lift_fwd_init(&e->transform, &e->allocator, ml_filter_get(config->filter), config->levels, W)) {
        ml_encoder_destroy(e);
        return ML_ERR_OUT_OF_MEMORY;
    }
    if (triangle_count) memcpy(e->triangles, triangles, 3 * (size_t)triangle_count * sizeof(uint32_t));
    steps_from_quality(config, e->step);
    if (config->allocation == ML_ALLOCATION_FIXED) {
        uint32_t b, a;
        for (b = 0; b <= config->levels; b++)
            for (a = 0; a < 3; a++) e->fixed_step[b][a] = config->fixed_steps[3 * b + a];
    }
    e->config.fixed_steps = NULL;  /* not kept: the caller's array may go away */
    if (config->target == ML_TARGET_PLAN) e->plan = *config->plan;
    e->config.plan = NULL;
    if (!ml_band_weights(config->filter, config->levels, e->weight, &e->allocator)) {
        ml_encoder_destroy(e);
        return ML_ERR_OUT_OF_MEMORY;
    }
    ml_coef_cost_table_init(e->cost_table);
    e->weight_scratch = (double *)ml_alloc_array(&e->allocator, ML_GOP_WEIGHT_SCRATCH(config->levels), sizeof(double));
    if (!e->weight_scratch) {
        ml_encoder_destroy(e);
        return ML_ERR_OUT_OF_MEMORY;
    }
    e->lambda_min = 1e300;
    e->lambda_max = 0.0;
    if (!config->lossless && config->allocation == ML_ALLOCATION_RD && config->mode == ML_MODE_LIFTING &&
        (config->target == ML_TARGET_KG_ERROR || config->target == ML_TARGET_RMSE ||
         (config->target == ML_TARGET_PLAN && !config->plan->by_rate))) {
        if (!ml_error_synth_init(&e->synth, &e->allocator, config->filter, config->levels, vertex_count)) {
            ml_encoder_destroy(e);
            return ML_ERR_OUT_OF_MEMORY;
        }
        e->use_synth = 1;
    }
    if (config->mode == ML_MODE_BASIS || config->mode == ML_MODE_MIXED) {
        /* the longest segment: 256 frames, or the near-equal parts of a known length;
         * the mixed mode's are the lifting segments' K GOPs */
        uint32_t cap = ML_BSEG_ENC_FRAMES;
        if (config->mode == ML_MODE_MIXED) {
            cap = config->segment_gops << config->levels;
        } else if (config->frame_count) {
            const uint32_t parts = (config->frame_count + ML_BSEG_ENC_FRAMES - 1) / ML_BSEG_ENC_FRAMES;
            cap = (config->frame_count + parts - 1) / parts;
        }
        e->bseg_cap = cap;
        if (!(e->bseg_frames = (int32_t *)ml_alloc_array(&e->allocator, (size_t)cap * W, sizeof(int32_t)))) {
            ml_encoder_destroy(e);
            return ML_ERR_OUT_OF_MEMORY;
        }
    }
    *out = e;
    return ML_OK;
}

void ml_encoder_destroy(ml_encoder *e)
{
    ml_allocator a;
    if (!e) return;
    a = e->allocator;
    ml_lift_fwd_free(&e->transform);
    ml_error_synth_free(&e->synth);
    ml_buffer_free(&e->chunk);
    ml_buffer_free(&e->app_chunks);
    ml_buffer_free(&e->capture);
    ml_buffer_free(&e->capture_best);
    ml_free(&a, e->triangles);
    ml_free(&a, e->vertex_order);
    ml_free(&a, e->permuted);
    ml_free(&a, e->grid_frame);
    ml_free(&a, e->scratch);
    ml_free(&a, e->prev_low);
    ml_predict_plan_free(&e->pplan, &a);
    ml_adjacency_free(&e->adj, &a);
    ml_rd_sample_free(&e->sample, &a);
    ml_free(&a, e->quant_buf);
    ml_free(&a, e->compact);
    ml_free(&a, e->ordered);
    ml_free(&a, e->weight_scratch);
    ml_free(&a, e->mag_sorted);
    ml_free(&a, e->mag_value);
    ml_free(&a, e->mag_count);
    ml_free(&a, e->bseg_frames);
    ml_free(&a, e);
}

static ml_status fail(ml_encoder *e, ml_status s) { e->error = s; return s; }

static ml_status write_chunk(ml_encoder *e, const char *type)
{
    if (e->chunk.failed) return ML_ERR_OUT_OF_MEMORY;
    if (e->config.analysis_only) return ML_OK;
    if (e->chunk.size > 0xFFFFFFFFu - 16) return ML_ERR_OUT_OF_MEMORY;
    return ml_chunk_write(e->config.write, e->config.write_user, type, e->chunk.data, (uint32_t)e->chunk.size);
}

/* The application chunks queued before the stream started, after CONN; their
 * bytes join the fixed part of the rate. */
static ml_status write_app_chunks(ml_encoder *e)
{
    size_t pos = 0;
    while (pos + 8 <= e->app_chunks.size) {
        const uint8_t *rec = e->app_chunks.data + pos;
        const uint32_t size = ml_get_u32(rec + 4);
        char type[4];
        memcpy(type, rec, 4);
        if (!e->config.analysis_only) {
            ml_status s = ml_chunk_write(e->config.write, e->config.write_user, type, rec + 8, size);
            if (s != ML_OK) return s;
        }
        e->fixed_bits += 8.0 * ((double)size + ML_CHUNK_OVERHEAD);
        pos += 8 + (size_t)size;
    }
    ml_buffer_free(&e->app_chunks);
    ml_buffer_init(&e->app_chunks, &e->allocator);
    return ML_OK;
}

ml_status ml_encoder_add_chunk(ml_encoder *e, const char type[4], const void *data, size_t size)
{
    if (!e || !type || (size && !data)) return ML_ERR_INVALID_ARGUMENT;
    if (!ml_chunk_type_valid(type) || ml_chunk_is_critical(type) || memcmp(type, ML_FILL_TYPE, 4) == 0)
        return ML_ERR_INVALID_ARGUMENT;
    if (size > 0xFFFFFFFFu - 16) return ML_ERR_INVALID_ARGUMENT;
    if (e->error) return ML_ERR_STATE;
    if (e->finished) return ML_ERR_STATE;
    if (e->started) {
        ml_status s = ML_OK;
        if (!e->config.analysis_only)
            s = ml_chunk_write(e->config.write, e->config.write_user, type, (const uint8_t *)data, (uint32_t)size);
        return s == ML_OK ? ML_OK : fail(e, s);
    }
    if (!ml_buffer_reserve(&e->app_chunks, 8 + size)) return ML_ERR_OUT_OF_MEMORY;
    ml_buffer_append(&e->app_chunks, type, 4);
    ml_buffer_append_u32(&e->app_chunks, (uint32_t)size);
    ml_buffer_append(&e->app_chunks, data, size);
    return ML_OK;
}

ml_status ml_encoder_get_connectivity(const ml_encoder *e, ml_conn_info *info)
{
    if (!e || !info) return ML_ERR_INVALID_ARGUMENT;
    if (!e->started) return ML_NEED_INPUT;
    *info = e->conn_info;
    return ML_OK;
}

/* Signature, HEAD and CONN, once the grid is known. */
ml_status ml_encoder_internal_disable(ml_encoder *e, unsigned tools)
{
    if (!e || (tools & ~(ML_ENCODER_NO_SPATIAL_PREDICTION | ML_ENCODER_NO_LF_TEMPORAL | ML_ENCODER_MIXED_ALTERNATE |
                         ML_ENCODER_BSEG_V5 | ML_ENCODER_PERM_RANKS)))
        return ML_ERR_INVALID_ARGUMENT;
    if (e->started || e->error) return ML_ERR_STATE;
    e->disabled_tools = tools;
    return ML_OK;
}

static ml_status start_stream(ml_encoder *e, const float *first_frame)
{
    ml_stream_info info;
    uint8_t head[ML_HEAD_SIZE];
    float mn[3], mx[3];
    ml_conn_coded conn;
    uint32_t perm_version;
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
    {
        double dx = (double)mx[0] - mn[0], dy = (double)mx[1] - mn[1], dz = (double)mx[2] - mn[2];
        e->diagonal_grid = sqrt(dx * dx + dy * dy + dz * dz) / (double)e->grid.step;
    }
    memset(&info, 0, sizeof(info));
    /* version 3: the basis mode, and the lifting mode's low-band prediction from
     * the previous GOP */
    /* the lifting mode's streams are those of version 4; a BSEG's form is version 6's */
    info.format_version = e->config.mode == ML_MODE_LIFTING ? ML_FORMAT_VERSION_SINGLE_MODE : ML_FORMAT_VERSION_BSEG16;
    if (e->disabled_tools & ML_ENCODER_BSEG_V5) info.format_version = e->config.mode == ML_MODE_MIXED ? 5 : 4;
    info.mode = e->config.mode;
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
    /* CONN first: its method decides the HEAD flags and the vertex order of the
     * geometry (the valence coder's traversal order) */
    e->chunk.size = 0;
    /* a permutation part is coded as the HEAD's version codes it: version 7 from
     * the older versions' streams up (the tools' old-version streams keep theirs) */
    perm_version = e->disabled_tools & ML_ENCODER_BSEG_V5 ? ML_FORMAT_VERSION_SINGLE_MODE : ML_FORMAT_VERSION_PERMUTATION;
    if (e->config.reorder == ML_REORDER_TRIANGLES) perm_version = ML_FORMAT_VERSION_TRIANGLE_ORDER;
    if ((s = ml_conn_encode_mesh_version(e->triangles, e->triangle_count, e->vertex_count, e->config.triangle_list,
                                         e->config.reorder, perm_version, e->disabled_tools & ML_ENCODER_PERM_RANKS ? 1 : -1,
                                         &e->chunk, &conn, &e->allocator)) != ML_OK)
        return s;
    ml_conn_describe(&e->conn_info, conn.method, conn.head_flags, (uint32_t)e->chunk.size, conn.perm_bytes);
    /* (the vertex part alone, HEAD flag bit 1, is perm_version 8's) */
    if (e->conn_info.has_permutation && info.format_version < perm_version) info.format_version = perm_version;
    if (e->config.mesh) {
        /* another clip's connectivity, named instead of coded again: it must be
         * this one's, to the bit, and decoded by the same rules (version 9's method
         * 1 is version 7's, or 8's with flag bit 1) */
        const ml_mesh *m = e->config.mesh;
        uint8_t named[ML_CONN_EXTERNAL_SIZE];
        if (m->vertex_count != e->vertex_count || m->triangle_count != e->triangle_count ||
            m->head_flags != conn.head_flags || m->conn_size != e->chunk.size ||
            (e->chunk.size && memcmp(m->conn, e->chunk.data, e->chunk.size) != 0) ||
            m->conn_rules != ml_conn_rules(ML_FORMAT_VERSION_EXTERNAL_CONN, conn.head_flags, e->chunk.data,
                                           (uint32_t)e->chunk.size)) {
            ml_conn_coded_free(&conn, &e->allocator);
            return ML_ERR_INVALID_ARGUMENT;
        }
        ml_conn_external_payload(e->chunk.data, (uint32_t)e->chunk.size, named);
        e->chunk.size = 0;
        ml_buffer_append(&e->chunk, named, sizeof(named));
        if (e->chunk.failed) {
            ml_conn_coded_free(&conn, &e->allocator);
            return ML_ERR_OUT_OF_MEMORY;
        }
        info.format_version = ML_FORMAT_VERSION_EXTERNAL_CONN;
        e->conn_info.method = ML_CONN_METHOD_EXTERNAL;
        e->conn_info.payload_bytes = ML_CONN_EXTERNAL_SIZE;
        e->conn_info.permutation_bytes = 0;
    }
    e->vertex_order = conn.order;
    conn.order = NULL;
    if (e->vertex_order &&
        !(e->permuted = (float *)ml_alloc_array(&e->allocator, 3 * (size_t)e->vertex_count, sizeof(float)))) {
        ml_conn_coded_free(&conn, &e->allocator);
        return ML_ERR_OUT_OF_MEMORY;
    }
    /* the prediction works over the triangles as CONN codes them */
    if (!ml_adjacency_build(&e->adj, &e->allocator, e->vertex_count, conn.tri ? conn.tri : e->triangles,
                            e->triangle_count)) {
        ml_conn_coded_free(&conn, &e->allocator);
        return ML_ERR_OUT_OF_MEMORY;
    }
    ml_conn_coded_free(&conn, &e->allocator);
    if (e->disabled_tools & ML_ENCODER_NO_SPATIAL_PREDICTION) memset(e->adj.start, 0, ((size_t)e->vertex_count + 1) * sizeof(uint32_t));
    /* the residuals of a coefficient frame, three axes at once (predict_plan.h) */
    if (!ml_predict_plan_build(&e->pplan, &e->adj, &e->allocator)) return ML_ERR_OUT_OF_MEMORY;
    e->adj.plan = &e->pplan;
    {
        int oom;
        e->sampled = ml_rd_sample_build(&e->sample, &e->adj, e->vertex_count, &e->allocator, &oom);
        if (oom) return ML_ERR_OUT_OF_MEMORY;
    }
    ml_header_pack_flags(&info, conn.head_flags, head);
    if (!e->config.analysis_only) {
        if (e->config.write(e->config.write_user, ml_signature, ML_SIGNATURE_SIZE) != 0) return ML_ERR_WRITE;
        if ((s = ml_chunk_write(e->config.write, e->config.write_user, "HEAD", head, ML_HEAD_SIZE)) != ML_OK) return s;
    }
    if ((s = write_chunk(e, "CONN")) != ML_OK) return s;
    e->fixed_bits = 8.0 * (double)(ML_SIGNATURE_SIZE + 2 * ML_CHUNK_OVERHEAD + ML_HEAD_SIZE + e->chunk.size
                                   + ML_CHUNK_OVERHEAD + 8);
    if ((s = write_app_chunks(e)) != ML_OK) return s;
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

static uint32_t magnitude(int32_t v) { return v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v; }

static int ensure_magnitudes(ml_encoder *e, size_t n)
{
    if (n <= e->mag_capacity) return 1;
    ml_free(&e->allocator, e->mag_sorted);
    ml_free(&e->allocator, e->mag_value);
    ml_free(&e->allocator, e->mag_count);
    e->mag_sorted = (uint32_t *)ml_alloc_array(&e->allocator, n, sizeof(uint32_t));
    e->mag_value = (uint32_t *)ml_alloc_array(&e->allocator, n, sizeof(uint32_t));
    e->mag_count = (uint32_t *)ml_alloc_array(&e->allocator, n, sizeof(uint32_t));
    e->mag_capacity = (e->mag_sorted && e->mag_value && e->mag_count) ? n : 0;
    return e->mag_capacity != 0;
}

/* Rate-distortion curves of the GOP's 3(N+1) subbands; curve 3b+a is band b, axis a.
 * Rates are simulated at every `spacing`-th candidate here (the finest ones of a
 * high band possibly modelled instead, model_fine: rd_curve.h) and exactly near the
 * chosen steps later (refine_choice), which keeps the encoder's cost down. */
static int build_curves(ml_encoder *e, const ml_gop_layout *lay, const ml_gop_frames *fr,
                        uint32_t spacing, const double *band_weight, int per_frame, int model_fine)
{
    const uint32_t N = e->config.levels;
    const size_t V = e->vertex_count;
    size_t need = 3 * V, off = 0;
    int32_t *compact = NULL;
    uint32_t b, a, k;
    size_t v;
    /* every subband's multisets stay alive for the refinement: room for all */
    for (b = 1; b <= N; b++) need += 3 * (size_t)lay->high_count[b] * V;
    if (!ensure_magnitudes(e, need)) return 0;
    if (e->sampled) {
        const size_t nc = (need / V + 3) * (size_t)e->sample.n_needed;
        if (nc > e->compact_capacity) {
            ml_free(&e->allocator, e->compact);
            e->compact = (int32_t *)ml_alloc_array(&e->allocator, nc, sizeof(int32_t));
            e->compact_capacity = e->compact ? nc : 0;
            if (!e->compact) return 0;
        }
        compact = e->compact;
    }
    for (b = 0; b <= N; b++) {
        for (a = 0; a < 3; a++) {
            const uint32_t i = 3 * b + a;
            ml_rd_source *src = &e->source[i];
            size_t n = 0;
            src->stride = 3;
            src->len = e->vertex_count;
            src->low_band = b == 0;
            src->temporal_prev = b == 0 && e->have_prev_low && !(e->disabled_tools & ML_ENCODER_NO_LF_TEMPORAL) ? e->prev_low + a : NULL;
            src->scratch = e->ordered;
            src->scratch2 = e->ordered + V;
            src->adj = &e->adj;
            /* every pass prices the block sample (ml_rd_sample_build), the two-pass
             * analysis and its second pass too: simulating every vertex at every
             * candidate was 93% of their time (samba, --kg-error 0.3), and the sample
             * moves bpvf at equal KG error by less than 0.1% */
            src->exact = 0;
            src->model_fine = model_fine;
            src->needed = e->sampled ? e->sample.needed : NULL;
            src->n_needed = e->sampled ? e->sample.n_needed : 0;
            src->sample = NULL;
            src->compact = NULL;
            src->compact_prev = NULL;
            if (compact) {
                /* the sampled simulation's values, gathered once for all candidates */
                const uint32_t *nd = e->sample.needed, nn = e->sample.n_needed;
                uint32_t na = b == 0 ? 1 : lay->high_count[b], i2;
                for (k = 0; k < na; k++) {
                    const int32_t *f = (b == 0 ? fr->low : fr->high[b][k]) + a;
                    int32_t *c = compact;
                    for (i2 = 0; i2 < nn; i2++) c[i2] = f[3 * (size_t)nd[i2]];
                    e->compact_at[i][k] = c;
                    compact += nn;
                }
                if (src->temporal_prev) {
                    for (i2 = 0; i2 < nn; i2++) compact[i2] = src->temporal_prev[3 * (size_t)nd[i2]];
                    src->compact_prev = compact;
                    compact += nn;
                }
                src->sample = &e->sample;
                src->compact = e->compact_at[i];
            }
            src->cost_table = e->cost_table;
            src->arrays = e->arrays[i];
            src->n_arrays = b == 0 ? 1 : lay->high_count[b];
            src->top = 0;
            for (k = 0; k < src->n_arrays; k++) {
                const int32_t *f = (b == 0 ? fr->low : fr->high[b][k]) + a;
                e->arrays[i][k] = f;
                for (v = 0; v < V; v++) {
                    uint32_t mg = magnitude(f[3 * v]);
                    if (mg > src->top) src->top = mg;
                    e->mag_sorted[off + n++] = mg;
                }
            }
            if (per_frame) {
                /* each coefficient frame's error counts with its own weight, relative
                 * to the band's (which the allocation multiplies by); the subband's
                 * own multiset is then not needed (ml_rd_best_bias_of sums over the
                 * frames' to the same result), but for the low band's one frame */
                for (k = 0; k < src->n_arrays; k++) {
                    if (src->n_arrays == 1) {
                        ml_magnitudes_build(&e->sorted[i], e->mag_sorted + off, n, e->mag_value + off, e->mag_count + off);
                        e->frame_sorted[i][0] = e->sorted[i];
                    } else {
                        ml_magnitudes_build(&e->frame_sorted[i][k], e->mag_sorted + off + (size_t)k * V, V,
                                            e->mag_value + off + (size_t)k * V, e->mag_count + off + (size_t)k * V);
                    }
                    e->frame_scale[i][k] = band_weight[b] > 0 ? e->frame_weight[b][k] / band_weight[b] : 1.0;
                }
                src->sorted = e->frame_sorted[i];
                src->n_sorted = src->n_arrays;
                src->sorted_scale = e->frame_scale[i];
            } else {
                ml_magnitudes_build(&e->sorted[i], e->mag_sorted + off, n, e->mag_value + off, e->mag_count + off);
                src->sorted = &e->sorted[i];
                src->n_sorted = 1;
                src->sorted_scale = NULL;
            }
            off += n;
            ml_rd_curve_build(&e->curve[i], src, &e->sorted[i], spacing);
        }
    }
    return 1;
}

/* Makes the rates around each chosen candidate exact; returns nonzero if any
 * became exact (so the choice may move). */
static int refine_choice(ml_encoder *e, const uint32_t *choice, uint32_t n)
{
    uint32_t i, k, changed = 0;
    for (i = 0; i < n; i++) {
        uint32_t lo = choice[i] > 1 ? choice[i] - 1 : 0;
        if (choice[i] < ml_rd_curve_model_guard(&e->curve[i])) {
            /* near the modelled finest candidates: simulate them after all */
            ml_rd_curve_unmodel(&e->curve[i], &e->source[i]);
            changed = 1;
        }
        for (k = lo; k <= choice[i] + 1 && k < e->curve[i].count; k++) {
            if (!e->curve[i].exact[k]) { ml_rd_curve_make_exact(&e->curve[i], &e->source[i], k); changed = 1; }
        }
    }
    return (int)changed;
}

/* Bits the rate target gives a GOP of `frames` frames starting at stream frame
 * `first`: the target rate minus its share of the fixed chunks. */
static double gop_bit_budget(const ml_encoder *e, uint32_t first, uint32_t frames)
{
    const double per_frame = e->config.target_value * (double)e->vertex_count;
    double share = 0.0;
    uint32_t amortize = e->config.frame_count;
    if (!amortize) amortize = (e->config.segment_gops ? e->config.segment_gops : 8) * e->gop_size;
    if (first < amortize) {
        uint32_t n = first + frames > amortize ? amortize - first : frames;
        share = e->fixed_bits * (double)n / (double)amortize;
    }
    return per_frame * frames - share;
}

/* Squared grid error the distortion targets allow a GOP, before the grid's own
 * rounding (1/12 of a step squared per coordinate) is taken out. */
static double gop_distortion_budget(const ml_encoder *e, uint32_t gop_global, uint32_t frames)
{
    const double coords = 3.0 * (double)e->vertex_count * frames;
    double allowed;
    if (e->config.target == ML_TARGET_KG_ERROR) {
        double r = e->config.target_value / 100.0;
        allowed = r * r * e->gop_deviation[gop_global % ML_DEV_RING];
    } else {
        double r = e->config.target_value * e->diagonal_grid;
        allowed = r * r * coords;
    }
    return allowed - coords / 12.0;
}

/* Steps from the chosen candidates, and for each high band the reconstruction bias
 * that fits its values best at that step. */
static void apply_choice(ml_encoder *e, const uint32_t *choice, ml_gop_header *h)
{
    uint32_t b, a;
    for (b = 0; b <= e->config.levels; b++)
        for (a = 0; a < 3; a++) {
            const ml_rd_curve *c = &e->curve[3 * b + a];
            h->step[b][a] = c->step[choice[3 * b + a]];
            h->bias[b][a] = b == 0 ? 0 : ml_rd_best_bias_of(e->source[3 * b + a].sorted, e->source[3 * b + a].n_sorted, h->step[b][a]);
        }
}

static void note_lambda(ml_encoder *e, double lambda)
{
    if (lambda < e->lambda_min) e->lambda_min = lambda;
    if (lambda > e->lambda_max) e->lambda_max = lambda;
}

static ml_status encode_gop_payload(ml_encoder *e, ml_gop_header *h, const ml_gop_layout *lay,
                                    const ml_gop_frames *fr)
{
    const int32_t *prev = e->have_prev_low ? e->prev_low : NULL;
    e->chunk.size = 0;
    /* each low-band axis from the previous GOP's where that costs fewer bits at
     * these steps (format version 3) */
    h->flags &= ~ML_GOP_LF_TEMPORAL_ALL;
    if (prev && !(e->disabled_tools & ML_ENCODER_NO_LF_TEMPORAL)) h->flags |= ml_gop_lf_modes(h, fr->low, prev, e->vertex_count, &e->adj, e->cost_table, e->scratch);
    return ml_gop_encode_keep(&e->chunk, h, lay, fr, e->vertex_count, &e->adj, prev, e->scratch,
                              e->quant.low ? &e->quant : NULL);
}

/* log2 of the lambda at which a total that rises with lambda (given on the analysis
 * grid) reaches `want`, interpolated between grid points in the log domain. */
static double grid_solve(const double *f, double want)
{
    int l;
    if (f[0] >= want) return ML_ANALYSIS_LOG2(0);
    for (l = 0; l + 1 < ML_ANALYSIS_LAMBDAS; l++) {
        if (f[l + 1] >= want) {
            double lo = f[l] > 0.0 ? log(f[l]) : log(want) - 50.0, hi = log(f[l + 1]);
            double t = hi > lo ? (log(want) - lo) / (hi - lo) : 0.0;
            return ML_ANALYSIS_LOG2(l) + 0.125 * (t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t);
        }
    }
    return ML_ANALYSIS_LOG2(ML_ANALYSIS_LAMBDAS - 1);
}

/* Streaming quality targets keep one slope for the stream, so quality is even over
 * time and bits go where they buy the most error: the slope that would meet the
 * target over all the GOPs seen so far (this one included) were they all coded with
 * it. It settles as GOPs accumulate. Two corrections keep the total on target:
 * the allocation's model (independent coefficient errors) is scaled by what the
 * real error of the frames already reconstructed shows (error_synth); and what the
 * GOPs coded so far took beyond their allowance is paid back over a horizon of H
 * GOPs (the rest of the stream when its length is known, else as many GOPs as have
 * passed, at least 8). */
/* Brings the record of measured GOPs up to date: those whose frames the error
 * measurement has all reconstructed, their modelled and their real distortion. */
static void update_measured(ml_encoder *e)
{
    while (e->measured_gops < e->stream_gops) {
        const uint32_t i = e->measured_gops % ML_DEV_RING;
        double real;
        if (e->gop_end[i] > e->synth.frames) break;
        real = ml_error_synth_sse_before(&e->synth, e->gop_end[i]);
        if (real < 0.0) break;   /* not expected: the history outlasts the lag */
        e->measured_model += e->gop_model[i];
        e->measured_real = real;
        e->measured_gops++;
    }
}

/* Real over modelled distortion of the GOPs measured so far (1 before two are). */
static double model_correction(ml_encoder *e)
{
    double beta;
    if (!e->use_synth) return 1.0;
    update_measured(e);
    if (e->measured_gops < 2 || e->measured_real <= 0.0 || e->measured_model <= 0.0) return 1.0;
    beta = e->measured_real / e->measured_model;
    return beta < 0.5 ? 0.5 : beta > 2.0 ? 2.0 : beta;
}

static double stream_slope(ml_encoder *e, double allowed, uint32_t first_frame)
{
    const double past_allowed = e->stream_allowed - allowed, seen = (double)e->stream_gops + 1.0;
    const double beta = model_correction(e);
    double past = e->stream_model, horizon = seen > 8.0 ? seen : 8.0, want;
    if (beta != 1.0) past = e->measured_real + beta * (e->stream_model - e->measured_model);
    if (e->config.frame_count > first_frame) {
        horizon = ceil((double)(e->config.frame_count - first_frame) / (double)e->gop_size);
        if (horizon < 2.0) horizon = 2.0;
    }
    want = e->stream_allowed + seen * (past_allowed - past) / horizon;
    if (want < 0.02 * e->stream_allowed) want = 0.02 * e->stream_allowed;
    return grid_solve(e->stream_wsse, want / beta);
}

/* The slope at which a coefficient of the low band (synthesis weight w0) gets the
 * rule's step s for `quality`; at high rate d(wD)/dR = -w ln2 s^2 / 6. */
static double lambda_of_quality(double quality, double w0)
{
    const double step = pow(2.0, (100.0 - quality) / 9.0);
    return log(2.0) / 6.0 * step * step * w0;
}

/* The quality target's slope (a mixed segment's lifting trial: the trial's). */
static double quality_lambda(const ml_encoder *e)
{
    if (e->trial_lambda > 0.0) return e->trial_lambda;
    return lambda_of_quality((double)e->config.quality, e->weight[0]);
}

ml_status ml_encoder_quality_lambda(const ml_encoder_config *config, double quality, double *lambda)
{
    double w[ML_MAX_LEVELS + 1];
    ml_allocator a;
    if (!config || !lambda || !ml_filter_get(config->filter) || config->levels > ML_MAX_LEVELS ||
        !(quality - quality == 0.0) || (config->allocator.alloc == NULL) != (config->allocator.free == NULL))
        return ML_ERR_INVALID_ARGUMENT;
    a = ml_allocator_resolve(&config->allocator);
    if (!ml_band_weights(config->filter, config->levels, w, &a)) return ML_ERR_OUT_OF_MEMORY;
    *lambda = lambda_of_quality(quality, w[0]);
    return ML_OK;
}

/* Chooses the steps of every subband for the configured target and codes the GOP
 * into e->chunk. A rate target is met on the real coded size: the allocation runs on
 * estimated rates, then the estimate is rescaled by what coding actually took. */
static ml_status code_gop(ml_encoder *e, ml_gop_header *h, const ml_gop_layout *lay,
                          const ml_gop_frames *fr, uint32_t first_frame, uint32_t g)
{
    double band_weight[ML_MAX_LEVELS + 1], guard_lambda;
    int per_frame, plan_rate = 0;
    uint32_t spacing;
    const uint32_t n = 3 * (e->config.levels + 1);
    uint32_t choice[3 * (ML_MAX_LEVELS + 1)], b, a;
    double wt[3 * (ML_MAX_LEVELS + 1)];
    ml_alloc_result r;
    ml_status s;
    if (e->config.lossless || e->config.allocation != ML_ALLOCATION_RD) {
        for (b = 0; b <= e->config.levels; b++)
            for (a = 0; a < 3; a++) {
                h->step[b][a] = e->config.lossless ? 1
                              : e->config.allocation == ML_ALLOCATION_FIXED ? e->fixed_step[b][a] : e->step[b];
                /* reconstruct high bands a little above the dead-zone bins' lower edge */
                h->bias[b][a] = (b == 0 || h->step[b][a] == 1) ? 0 : ML_HIGH_BIAS_16;
            }
        return encode_gop_payload(e, h, lay, fr);
    }
    ml_band_weights_gop(e->config.filter, e->config.levels, g, e->seg_ended ? e->seg_frames : 0,
                        e->weight, band_weight, e->weight_scratch);
    per_frame = ml_band_weights_gop_frames(e->config.filter, e->config.levels, g, e->seg_ended ? e->seg_frames : 0,
                                           e->frame_weight, e->weight_scratch);
    for (b = 0; b <= e->config.levels; b++)
        for (a = 0; a < 3; a++) wt[3 * b + a] = band_weight[b];
    /* the slope this GOP is likely to take at the finest: the quality target's own,
     * a plan's richer one, else the smallest an earlier GOP took (none before the
     * first GOP) */
    guard_lambda = e->config.target == ML_TARGET_QUALITY ? quality_lambda(e)
                 : e->config.target == ML_TARGET_PLAN ? e->plan.lambda_low : e->lambda_min;
    /* the analysis and a fixed lambda simulate every candidate (no interpolation, no
     * refinement): the analysis's totals over its grid of slopes are what the plan
     * is made of. A plan's two slopes take every 4th candidate and exact rates
     * around their choices (below): the second pass of a two-pass --kg-error 0.3
     * 1.49x / 1.44x / 1.17x faster on cow / samba / horse-gallop, its targets as
     * close (bench/targets.sh, two-pass lifting: every --rate, --kg-error and
     * --rmse within the band it had, the worst +4.32% as before; every 8th
     * candidate, as a quality target takes, was about as fast and missed one
     * --kg-error by 4.86%) */
    spacing = e->config.analysis_only || e->config.target == ML_TARGET_LAMBDA ? 1
            : e->config.target == ML_TARGET_PLAN ? 4 : 8;
    if (!build_curves(e, lay, fr, spacing, band_weight, per_frame, guard_lambda > 0.0 && guard_lambda < 1e300))
        return ML_ERR_OUT_OF_MEMORY;
    if (spacing > 1 && guard_lambda > 0.0 && guard_lambda < 1e300) {
        /* the high-rate model stands in for the finest candidates' simulation only
         * where the allocation at a quarter of that slope (steps about twice as
         * fine) stays clear of them; the 721-lambda grids below use the curves as
         * they are then, as they use interpolated rates */
        ml_alloc_at_lambda(e->curve, wt, n, guard_lambda / 4.0, choice, &r);
        for (b = 0; b < n; b++)
            if (choice[b] < ml_rd_curve_model_guard(&e->curve[b])) ml_rd_curve_unmodel(&e->curve[b], &e->source[b]);
    }
    if (e->config.analysis_only) {
        double lambdas[ML_ANALYSIS_LAMBDAS];
        uint32_t l;
        for (l = 0; l < ML_ANALYSIS_LAMBDAS; l++) lambdas[l] = pow(2.0, ML_ANALYSIS_LOG2(l));
        ml_alloc_grid_add(e->curve, wt, n, lambdas, ML_ANALYSIS_LAMBDAS, e->analysis_bits, e->analysis_wsse);
        /* chunk framing, GOP header, about 2 bytes a step, the coder's flush */
        e->analysis_overhead_bits += 8.0 * (ML_CHUNK_OVERHEAD + 8 + 2 * n + 5);
        e->analysis_deviation += e->gop_deviation[h->gop_index % ML_DEV_RING];
        e->chunk.size = 0;
        /* with a quality target, the analysis also codes the GOPs as streaming would
         * and measures their real error: what corrects the model in the plan */
        if (!e->use_synth && !(e->config.target == ML_TARGET_RATE && e->config.target_value > 0.0)) return ML_OK;
    }
    switch (e->config.target) {
    case ML_TARGET_RATE: {
        /* the GOP's share of the rate, plus what earlier GOPs left unspent (a GOP
         * that is lossless below its share) or minus what they overspent: the
         * total stays on target, segment ends that cost more can be paid for */
        const double nominal = gop_bit_budget(e, first_frame, h->frame_count);
        double budget = nominal + e->rate_carry, aim, best_err = 1e300;
        uint32_t best[3 * (ML_MAX_LEVELS + 1)];
        int it;
        if (budget < 0.5 * nominal) budget = 0.5 * nominal;
        aim = budget;
        for (it = 0; it < 6; it++) {
            double got, err;
            int round;
            for (round = 0; round < 4; round++) {
                ml_alloc_for_rate(e->curve, wt, n, aim, choice, &r);
                ml_alloc_fill_rate(e->curve, wt, n, aim, choice, &r);
                if (!refine_choice(e, choice, n)) break;
            }
            apply_choice(e, choice, h);
            if ((s = encode_gop_payload(e, h, lay, fr)) != ML_OK) return s;
            got = 8.0 * (double)(e->chunk.size + ML_CHUNK_OVERHEAD);
            err = fabs(got - budget);
            if (err < best_err) { best_err = err; memcpy(best, choice, sizeof(best)); }
            if (err <= 0.004 * budget || r.bits <= 0.0) break;
            aim *= budget / got;
        }
        if (memcmp(best, choice, n * sizeof(uint32_t)) != 0) {
            apply_choice(e, best, h);
            if ((s = encode_gop_payload(e, h, lay, fr)) != ML_OK) return s;
        }
        if (e->config.analysis_only) {
            /* how the model's rates compare with the coder's, for the plan */
            const uint32_t *final_choice = memcmp(best, choice, n * sizeof(uint32_t)) != 0 ? best : choice;
            for (b = 0; b < n; b++) e->analysis_rate_model += e->curve[b].bits[final_choice[b]];
            e->analysis_rate_real += 8.0 * (double)e->chunk.size;
        }
        e->rate_carry = budget - 8.0 * (double)(e->chunk.size + ML_CHUNK_OVERHEAD);
        if (e->rate_carry > 8.0 * nominal) e->rate_carry = 8.0 * nominal;
        note_lambda(e, r.lambda);
        return ML_OK;
    }
    case ML_TARGET_KG_ERROR:
    case ML_TARGET_RMSE: {
        const double allowed = gop_distortion_budget(e, h->gop_index, h->frame_count);
        const uint32_t slot = e->stream_gops % ML_DEV_RING;
        double lambdas[ML_ANALYSIS_LAMBDAS];
        uint32_t l;
        e->stream_allowed += allowed;
        for (l = 0; l < ML_ANALYSIS_LAMBDAS; l++) lambdas[l] = pow(2.0, ML_ANALYSIS_LOG2(l));
        ml_alloc_grid_add(e->curve, wt, n, lambdas, ML_ANALYSIS_LAMBDAS, NULL, e->stream_wsse);
        if (e->stream_allowed <= 0.0) {
            for (b = 0; b < n; b++) choice[b] = 0;   /* finer than the grid allows: lossless */
            r.lambda = 0.0;
            r.wsse = 0.0;
        } else {
            int round;
            const double log2_lambda = stream_slope(e, allowed, first_frame);
            for (round = 0; round < 4; round++) {
                ml_alloc_at_lambda(e->curve, wt, n, pow(2.0, log2_lambda), choice, &r);
                if (!refine_choice(e, choice, n)) break;
            }
        }
        e->stream_model += r.wsse;
        e->gop_model[slot] = r.wsse;
        e->gop_allow[slot] = allowed;
        e->gop_end[slot] = first_frame + h->frame_count;
        e->stream_gops++;
        break;
    }
    case ML_TARGET_PLAN: {
        ml_alloc_result r_high;
        uint32_t choice_high[3 * (ML_MAX_LEVELS + 1)];
        const double share = e->plan.budget * (double)(first_frame + h->frame_count) / (double)e->plan.frames;
        double used = e->plan_used, scale = 1.0;
        int round;
        /* both slopes' choices, with exact rates around each (refine_choice) until
         * neither moves */
        for (round = 0; round < 8; round++) {
            int changed;
            ml_alloc_at_lambda(e->curve, wt, n, e->plan.lambda_high, choice_high, &r_high);
            changed = refine_choice(e, choice_high, n);
            ml_alloc_at_lambda(e->curve, wt, n, e->plan.lambda_low, choice, &r);
            changed |= refine_choice(e, choice, n);
            if (!changed) break;
        }
        if (!e->plan.by_rate && (scale = model_correction(e)) != 1.0)
            /* a distortion budget on the real error, as far as it is measured */
            used = e->measured_real + scale * (e->plan_used - e->measured_model);
        if (e->plan.by_rate && e->plan_model_bits > 0.0)
            /* rates: the model's estimate scaled by what coding took so far */
            scale = e->plan_used / e->plan_model_bits;
        /* a rate budget: the richer slope while it keeps the running total within
         * this GOP's share; a distortion budget: the cheaper one while it does */
        if (e->plan.by_rate ? e->plan_used + scale * r.bits > share : used + scale * r_high.wsse <= share) {
            memcpy(choice, choice_high, sizeof(choice_high));
            r = r_high;
        }
        if (!e->plan.by_rate) {
            const uint32_t slot = e->stream_gops % ML_DEV_RING;
            e->plan_used += r.wsse;
            e->stream_model += r.wsse;
            e->gop_model[slot] = r.wsse;
            e->gop_end[slot] = first_frame + h->frame_count;
            e->stream_gops++;
        }
        plan_rate = e->plan.by_rate;   /* the real coded size is added below */
        if (plan_rate) e->plan_model_bits += r.bits;
        break;
    }
    case ML_TARGET_LAMBDA: {
        int round;
        for (round = 0; round < 4; round++) {
            ml_alloc_at_lambda(e->curve, wt, n, e->config.target_value, choice, &r);
            if (!refine_choice(e, choice, n)) break;
        }
        break;
    }
    case ML_TARGET_QUALITY:
    default: {
        int round;
        for (round = 0; round < 4; round++) {
            ml_alloc_at_lambda(e->curve, wt, n, quality_lambda(e), choice, &r);
            if (!refine_choice(e, choice, n)) break;
        }
        break;
    }
    }
    note_lambda(e, r.lambda);
    apply_choice(e, choice, h);
    s = encode_gop_payload(e, h, lay, fr);
    if (plan_rate) e->plan_used += 8.0 * (double)(e->chunk.size + ML_CHUNK_OVERHEAD);
    return s;
}

/* The work bound of spec/format.md section 13: a GOPD whose n_g * (V + T) is out of
 * proportion to its size (a static or degenerate mesh codes to almost nothing) is
 * preceded by a `fill` chunk of zeros that makes up the difference. */
static ml_status write_fill_for(ml_encoder *e, uint32_t frames)
{
    const uint64_t work = (uint64_t)frames * ((uint64_t)e->vertex_count + e->triangle_count);
    const uint64_t need = (work + ML_WORK_PER_BYTE - 1) / ML_WORK_PER_BYTE;
    const uint64_t have = (uint64_t)e->chunk.size + ML_CHUNK_OVERHEAD;
    uint64_t pad;
    if (e->config.analysis_only || need <= have) return ML_OK;
    pad = need - have;
    pad = pad > ML_CHUNK_OVERHEAD ? pad - ML_CHUNK_OVERHEAD : 0;
    if (pad > 0xFFFFFFFFu - 16) return ML_ERR_OUT_OF_MEMORY;
    return ml_chunk_write_zeros(e->config.write, e->config.write_user, ML_FILL_TYPE, (uint32_t)pad);
}

static ml_status write_gop(ml_encoder *e, uint32_t g)
{
    const uint32_t N = e->config.levels;
    ml_gop_layout lay;
    ml_gop_header h;
    ml_gop_frames fr;
    uint32_t j, k, release[ML_MAX_LEVELS];
    const int last = e->seg_ended && (g + 1) * e->gop_size >= e->seg_frames;
    ml_status s;
    ml_gop_layout_of(N, g, e->seg_ended ? e->seg_frames : 0, &lay);
    memset(&h, 0, sizeof(h));
    h.gop_index = e->gops_total;
    h.flags = last ? ML_GOP_LAST_OF_SEGMENT : 0;
    h.frame_count = last ? e->seg_frames - g * e->gop_size : e->gop_size;
    if (e->config.mode == ML_MODE_MIXED) {
        /* the GOP's place, which its index no longer gives (spec section 14.6) */
        h.mixed = 1;
        h.first_frame = e->frames_coded;
        if (g == 0) h.flags |= ML_GOP_SEGMENT_START;
    }
    fr.low = ml_frame_ring_at(&e->transform.low, g);
    for (j = 1; j <= N; j++)
        for (k = 0; k < lay.high_count[j]; k++)
            fr.high[j][k] = ml_frame_ring_at(&e->transform.stage[j - 1].high, lay.high_first[j] + k);
    e->quant.low = NULL;
    if (e->use_synth) {
        /* the coder leaves its quantized values for the error measurement */
        const size_t W = 3 * (size_t)e->vertex_count;
        size_t at = 1;
        if (!e->quant_buf) {
            e->quant_buf = (int32_t *)ml_alloc_array(&e->allocator, (size_t)e->gop_size * W, sizeof(int32_t));
            if (!e->quant_buf) return fail(e, ML_ERR_OUT_OF_MEMORY);
        }
        e->quant.low = e->quant_buf;
        for (j = 1; j <= N; j++)
            for (k = 0; k < lay.high_count[j]; k++) e->quant.high[j][k] = e->quant_buf + W * at++;
    }
    if ((s = code_gop(e, &h, &lay, &fr, e->frames_coded, g)) != ML_OK) return s;
    if (e->use_synth && !e->chunk.failed &&
        (s = ml_error_synth_add_quantized(&e->synth, &h, &lay, &fr, &e->quant, e->vertex_count, g,
                                          last ? e->seg_frames : 0)) != ML_OK)
        return s;
    /* what the decoder holds for the next GOP's low band; none past the segment */
    if (e->chunk.size > 0 && !e->chunk.failed) ml_gop_lf_reconstruct(&h, fr.low, e->vertex_count, e->prev_low);
    e->have_prev_low = !last && e->chunk.size > 0 && !e->chunk.failed;
    if (!e->chunk.failed && (s = write_fill_for(e, h.frame_count)) != ML_OK) return s;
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

static double frame_deviation(const int32_t *q, uint32_t V);

/* Frames of basis segment `index`: ceil(F / 256) near-equal parts of a known
 * frame_count F, else 256 (the last segment ends with the stream). */
static uint32_t bseg_length(const ml_encoder *e, uint32_t index)
{
    const uint64_t F = e->config.frame_count;
    uint64_t parts;
    if (!F) return ML_BSEG_ENC_FRAMES;
    parts = (F + ML_BSEG_ENC_FRAMES - 1) / ML_BSEG_ENC_FRAMES;
    if (index >= parts) return ML_BSEG_ENC_FRAMES;
    return (uint32_t)(F * (index + 1) / parts - F * index / parts);
}

/* The lambda of a basis segment for the configured target. Quality and lambda
 * targets use the lifting mode's slope; distortion and rate targets solve the
 * segment's modelled totals for its share by bisection on log2 lambda. */
static double bseg_solve(ml_bseg_enc *an, double want, int by_rate, int *ok);

/* The bits (all chunks) a buffered segment of S frames may take under a rate
 * target: its share plus what earlier segments left, at least half its share. */
static double segment_bit_share(const ml_encoder *e, uint32_t S, uint32_t first)
{
    const double nominal = gop_bit_budget(e, first, S);
    const double want = nominal + e->rate_carry;
    return want < 0.5 * nominal ? 0.5 * nominal : want;
}

/* After a segment of S frames took `bits` under a rate target: what it left (or
 * overspent) carries to the next, at most 8 shares ahead. */
static void carry_rate(ml_encoder *e, uint32_t S, uint32_t first, double bits)
{
    const double nominal = gop_bit_budget(e, first, S);
    e->rate_carry += nominal - bits;
    if (e->rate_carry > 8.0 * nominal) e->rate_carry = 8.0 * nominal;
}

/* The squared grid error a buffered segment of S frames may have under a KG or
 * RMSE target, the grid's own rounding included. */
static double segment_allowed_error(const ml_encoder *e, uint32_t S)
{
    if (e->config.target == ML_TARGET_KG_ERROR) {
        const double r = e->config.target_value / 100.0;
        return r * r * e->bseg_deviation;
    } else {
        const double r = e->config.target_value * e->diagonal_grid;
        return r * r * 3.0 * (double)e->vertex_count * S;
    }
}

/* The payload bits a basis segment may take under a rate target. */
static double bseg_rate_budget(const ml_encoder *e, uint32_t S, uint32_t first)
{
    return segment_bit_share(e, S, first) - 8.0 * ML_CHUNK_OVERHEAD;
}

static double bseg_lambda(ml_encoder *e, ml_bseg_enc *an, uint32_t S, uint32_t first, int *ok)
{
    const double coords = 3.0 * (double)e->vertex_count * S;
    double want;
    int by_rate;
    switch (e->config.target) {
    case ML_TARGET_LAMBDA:
        return e->config.target_value;
    case ML_TARGET_KG_ERROR:
    case ML_TARGET_RMSE:
        want = segment_allowed_error(e, S) - coords / 12.0;
        by_rate = 0;
        break;
    case ML_TARGET_RATE:
        want = bseg_rate_budget(e, S, first);
        by_rate = 1;
        break;
    case ML_TARGET_QUALITY:
    default:
        return quality_lambda(e);
    }
    return bseg_solve(an, want, by_rate, ok);
}

/* The lambda whose modelled distortion (by_rate: bits) meets `want`, by bisection
 * on log2 lambda. */
static double bseg_solve(ml_bseg_enc *an, double want, int by_rate, int *ok)
{
    double lo = -20.0, hi = 70.0, D, R;
    int it;
    /* distortion rises and rate falls with lambda. No model at the smallest lambda
     * first: it would build every vector's table (ml_bseg_model), and when even
     * that lambda misses the target the bisection ends there all the same. */
    *ok &= ml_bseg_model(an, pow(2.0, hi), &D, &R, NULL);
    if (by_rate ? R >= want : D <= want) return pow(2.0, hi);
    /* down from the largest lambda a factor 2 at a time to the first that meets
     * the target, then bisect inside that octave: the model never looks at a
     * lambda below half the answer, so vectors no lossy target keeps get no table */
    while (hi - lo > 1.0) {
        *ok &= ml_bseg_model(an, pow(2.0, hi - 1.0), &D, &R, NULL);
        if (by_rate ? R > want : D < want) { lo = hi - 1.0; break; }
        hi -= 1.0;
    }
    for (it = 0; it < 48; it++) {
        const double mid = 0.5 * (lo + hi);
        *ok &= ml_bseg_model(an, pow(2.0, mid), &D, &R, NULL);
        if (by_rate ? R > want : D < want) lo = mid;
        else hi = mid;
    }
    /* the side that meets the target */
    return pow(2.0, by_rate ? hi : lo);
}

/* A rate target on the real coded size: the model's rates drift from the coder's
 * at the finest steps (cow at 16 bpvf: +10%), so, as the lifting mode does per GOP,
 * the segment is coded again at the lambda of a corrected aim while it misses its
 * budget by more than 0.5% (at most 5 more codings); the coding closest to the
 * budget is kept in e->chunk. */
static ml_status bseg_meet_rate(ml_encoder *e, ml_bseg_enc *an, uint32_t S, uint32_t first, double *lambda)
{
    const double budget = bseg_rate_budget(e, S, first);
    double aim = budget, got = 8.0 * (double)e->chunk.size, best_miss = fabs(got - budget), last = *lambda;
    ml_buffer trial;
    ml_status s = ML_OK;
    int it, ok = 1;
    ml_buffer_init(&trial, &e->allocator);
    for (it = 0; it < 5 && best_miss > 0.005 * budget && got > 0.0; it++) {
        double l;
        /* the aim that would have given the budget, had the model erred as it did */
        aim *= budget / got;
        l = bseg_solve(an, aim, 1, &ok);
        if (!ok) { s = ML_ERR_OUT_OF_MEMORY; break; }
        if (l == last) break;   /* the model cannot move: the finest or coarsest */
        last = l;
        trial.size = 0;
        if ((s = ml_bseg_encode(an, l, e->gops_total, first, &trial)) != ML_OK) break;
        got = 8.0 * (double)trial.size;
        if (fabs(got - budget) < best_miss) {
            ml_buffer swap = e->chunk;
            best_miss = fabs(got - budget);
            e->chunk = trial;
            trial = swap;
            *lambda = l;
        }
    }
    ml_buffer_free(&trial);
    return s;
}

/* The bytes (framing included) of the `fill` chunk the work bound of
 * spec/format.md section 14.4 asks for before a BSEG of S frames whose payload is
 * `payload`; 0 when none. *pad: the fill's payload length. */
static uint64_t bseg_fill_bytes(const ml_encoder *e, const ml_buffer *payload, uint32_t S, uint64_t *pad)
{
    const uint64_t k = ml_get_u16(payload->data + 10);
    const uint64_t work = (uint64_t)S * ((uint64_t)e->vertex_count + e->triangle_count) +
                          k * S * (uint64_t)e->vertex_count;
    const uint64_t need = (work + ML_WORK_PER_BYTE - 1) / ML_WORK_PER_BYTE;
    const uint64_t have = (uint64_t)payload->size + ML_CHUNK_OVERHEAD;
    *pad = 0;
    if (need <= have) return 0;
    *pad = need - have > ML_CHUNK_OVERHEAD ? need - have - ML_CHUNK_OVERHEAD : 0;
    return *pad + ML_CHUNK_OVERHEAD;
}

/* Writes the `fill` a BSEG with this payload needs, if any. */
static ml_status write_bseg_fill(ml_encoder *e, const ml_buffer *payload, uint32_t S)
{
    uint64_t pad;
    if (e->config.analysis_only || bseg_fill_bytes(e, payload, S, &pad) == 0) return ML_OK;
    if (pad > 0xFFFFFFFFu - 16) return ML_ERR_OUT_OF_MEMORY;
    return ml_chunk_write_zeros(e->config.write, e->config.write_user, ML_FILL_TYPE, (uint32_t)pad);
}

/* The segment's analysis, in the BSEG layout of the stream's version. */
static ml_status bseg_analyse(ml_encoder *e, uint32_t S, ml_bseg_enc **an)
{
    ml_status s = ml_bseg_analyse(&e->allocator, e->bseg_frames, e->vertex_count, S, &e->adj, e->cost_table, an);
    if (s == ML_OK && (e->disabled_tools & ML_ENCODER_BSEG_V5)) ml_bseg_enc_v5(*an);
    return s;
}

/* The format version whose BSEG layout the encoder writes. */
static uint32_t bseg_version(const ml_encoder *e) { return e->disabled_tools & ML_ENCODER_BSEG_V5 ? 5 : ML_FORMAT_VERSION_BSEG16; }

/* Codes the buffered basis segment as one BSEG chunk (after a `fill` when the
 * work bound of spec/format.md section 14 asks for one). */
static ml_status write_bseg(ml_encoder *e)
{
    const uint32_t S = e->bseg_fill, first = e->frames_coded;
    ml_bseg_enc *an;
    double lambda;
    ml_status s;
    if ((s = bseg_analyse(e, S, &an)) != ML_OK)
        return s;
    if (e->config.analysis_only) {
        /* the first of two passes: the segment's modelled totals at every grid
         * lambda, from the largest down. Past the lambda where this segment's
         * error is below 1% of what the target allows it (or its bits 64x its
         * rate share) the totals are held: its error no longer counts in a
         * sequence's total there, and the smaller lambdas would build the tables
         * of vectors no lossy target keeps. */
        double stop_d = -1.0, stop_r = 1e300, D = 0.0, R = 0.0;
        int l, ok = 1, held = 0;
        if (e->config.target == ML_TARGET_KG_ERROR || e->config.target == ML_TARGET_RMSE)
            stop_d = 1e-2 * segment_allowed_error(e, S);
        else if (e->config.target == ML_TARGET_RATE && e->config.target_value > 0.0)
            stop_r = 64.0 * gop_bit_budget(e, first, S);
        for (l = ML_ANALYSIS_LAMBDAS - 1; l >= 0; l--) {
            if (!held) {
                ok &= ml_bseg_model(an, pow(2.0, ML_ANALYSIS_LOG2(l)), &D, &R, NULL);
                held = D < stop_d || R > stop_r;
            }
            e->analysis_wsse[l] += D;
            e->analysis_bits[l] += R;
        }
        ml_bseg_enc_free(an);
        if (!ok) return ML_ERR_OUT_OF_MEMORY;
        e->analysis_overhead_bits += 8.0 * ML_CHUNK_OVERHEAD;
        e->analysis_deviation += e->bseg_deviation;
        e->gops_total++;
        e->frames_coded += S;
        e->bseg_fill = 0;
        e->bseg_deviation = 0.0;
        return ML_OK;
    }
    {
        int ok = 1;
        lambda = bseg_lambda(e, an, S, first, &ok);
        if (!ok) { ml_bseg_enc_free(an); return ML_ERR_OUT_OF_MEMORY; }
    }
    e->chunk.size = 0;
    s = ml_bseg_encode(an, lambda, e->gops_total, first, &e->chunk);
    if (s == ML_OK && e->config.target == ML_TARGET_RATE) s = bseg_meet_rate(e, an, S, first, &lambda);
    ml_bseg_enc_free(an);
    if (s != ML_OK) return s;
    if (e->config.target == ML_TARGET_RATE) carry_rate(e, S, first, 8.0 * (double)(e->chunk.size + ML_CHUNK_OVERHEAD));
    note_lambda(e, lambda);
    if ((s = write_bseg_fill(e, &e->chunk, S)) != ML_OK) return s;
    if ((s = write_chunk(e, "BSEG")) != ML_OK) return s;
    e->gops_total++;
    e->frames_coded += S;
    e->bseg_fill = 0;
    e->bseg_deviation = 0.0;
    return ML_OK;
}

/* ---- mixed mode (spec/format.md sections 14.6, 14.7) ---- */

/* The one slope both ways of coding a segment are allocated at. */
static double mixed_lambda(const ml_encoder *e)
{
    return e->config.target == ML_TARGET_LAMBDA ? e->config.target_value : quality_lambda(e);
}

/* A write callback that appends to an ml_buffer (the lifting trial's chunks). */
static int capture_write(void *user, const void *data, size_t size)
{
    ml_buffer *b = (ml_buffer *)user;
    ml_buffer_append(b, data, size);
    return b->failed;
}

/* Codes the buffered segment as a lifting segment, its chunks (GOPDs and the
 * fills the work bound asks for) into e->capture instead of the output; the GOP
 * and frame counts advance as if they had been written. */
static ml_status mixed_code_lifting(ml_encoder *e)
{
    const ml_write_fn write = e->config.write;
    void *const user = e->config.write_user;
    const size_t W = 3 * (size_t)e->vertex_count;
    const uint32_t S = e->bseg_fill;
    uint32_t t;
    ml_status s = ML_OK;
    e->capture.size = 0;
    e->config.write = capture_write;
    e->config.write_user = &e->capture;
    for (t = 0; t < S && s == ML_OK; t++) {
        if (!ml_lift_fwd_push(&e->transform, e->bseg_frames + (size_t)t * W)) { s = ML_ERR_OUT_OF_MEMORY; break; }
        e->seg_frames++;
        if (t + 1 == S) {
            /* the segment ends with the buffer: K GOPs, or fewer at the stream's end */
            if (!ml_lift_fwd_end(&e->transform)) { s = ML_ERR_OUT_OF_MEMORY; break; }
            e->seg_ended = 1;
        }
        s = drain(e);
    }
    e->config.write = write;
    e->config.write_user = user;
    if (s == ML_OK && e->capture.failed) s = ML_ERR_OUT_OF_MEMORY;
    return s;
}

/* Codes the buffered segment as one BSEG payload into *out at lambda; *d its exact
 * squared error on the grid, *bytes its chunk's (and fill's) bytes. */
static ml_status mixed_code_basis(ml_encoder *e, double lambda, ml_buffer *out, double *d, uint64_t *bytes)
{
    const uint32_t S = e->bseg_fill;
    ml_bseg_enc *an;
    uint64_t pad;
    ml_status s;
    if ((s = bseg_analyse(e, S, &an)) != ML_OK)
        return s;
    s = ml_bseg_encode(an, lambda, e->gops_total, e->frames_coded, out);
    ml_bseg_enc_free(an);
    if (s != ML_OK) return s;
    if (out->failed) return ML_ERR_OUT_OF_MEMORY;
    *bytes = (uint64_t)out->size + ML_CHUNK_OVERHEAD + bseg_fill_bytes(e, out, S, &pad);
    return ml_segment_error_basis(&e->allocator, out->data, (uint32_t)out->size, bseg_version(e), e->vertex_count, &e->adj,
                                  e->bseg_frames, S, d);
}

/* Which way the segment is written: the lower D + lambda R, with D the exact
 * squared error of what a decoder reconstructs and R the bits of the chunks. */
static int mixed_prefers_basis(const ml_encoder *e, double lambda, double d_lift, uint64_t bytes_lift,
                               double d_basis, uint64_t bytes_basis)
{
    if (e->disabled_tools & ML_ENCODER_MIXED_ALTERNATE) return (e->mixed_segments & 1u) != 0;
    return d_basis + lambda * 8.0 * (double)bytes_basis < d_lift + lambda * 8.0 * (double)bytes_lift;
}

static ml_status write_mixed_segment_target(ml_encoder *e);

/* Codes the buffered segment both ways at one lambda and writes the better. */
static ml_status write_mixed_segment(ml_encoder *e)
{
    const uint32_t S = e->bseg_fill, index = e->gops_total, first = e->frames_coded;
    const double lambda = mixed_lambda(e);
    double d_lift = 0.0, d_basis = 0.0;
    uint64_t bytes_basis = 0;
    ml_buffer basis;
    ml_status s;
    if (e->config.target != ML_TARGET_QUALITY && e->config.target != ML_TARGET_LAMBDA)
        return write_mixed_segment_target(e);
    ml_buffer_init(&basis, &e->allocator);
    s = mixed_code_basis(e, lambda, &basis, &d_basis, &bytes_basis);
    if (s == ML_OK) s = mixed_code_lifting(e);
    if (s == ML_OK)
        s = ml_segment_error_lifting(&e->allocator, e->capture.data, e->capture.size, e->config.filter,
                                     e->config.levels, e->vertex_count, &e->adj, e->bseg_frames, S, &d_lift);
    if (s == ML_OK && mixed_prefers_basis(e, lambda, d_lift, e->capture.size, d_basis, bytes_basis)) {
        /* the lifting trial's counts are undone: the BSEG takes one index */
        e->gops_total = index + 1;
        e->frames_coded = first + S;
        s = write_bseg_fill(e, &basis, S);
        if (s == ML_OK) s = ml_chunk_write(e->config.write, e->config.write_user, "BSEG", basis.data, (uint32_t)basis.size);
    } else if (s == ML_OK && e->config.write(e->config.write_user, e->capture.data, e->capture.size) != 0) {
        s = ML_ERR_WRITE;
    }
    ml_buffer_free(&basis);
    if (s != ML_OK) return s;
    note_lambda(e, lambda);
    e->mixed_segments++;
    e->bseg_fill = 0;
    e->bseg_deviation = 0.0;
    return ML_OK;
}

/* ---- mixed mode with an error or rate target: each segment meets its share ---- */

/* The segment's share of the target: the squared grid error it may have (before
 * the grid's own rounding, as bseg_lambda), or by rate the bits of all its chunks. */
static double mixed_share(const ml_encoder *e, uint32_t S, uint32_t first)
{
    const double coords = 3.0 * (double)e->vertex_count * S;
    double want;
    if (e->config.target == ML_TARGET_RATE) return segment_bit_share(e, S, first);
    want = segment_allowed_error(e, S) - coords / 12.0;
    /* finer than the grid: as close to lossless as a slope gets */
    return want > 1e-3 * coords ? want : 1e-3 * coords;
}

/* The buffered segment's lifting way as the configuration's target codes it, from
 * the segment's first GOP index and frame (every trial codes the same GOPs);
 * chunks into e->capture, *d their exact squared grid error. */
static ml_status mixed_lifting_code(ml_encoder *e, uint32_t index, uint32_t first, double *d)
{
    ml_status s;
    e->gops_total = index;
    e->frames_coded = first;
    if ((s = mixed_code_lifting(e)) != ML_OK) return s;
    return ml_segment_error_lifting(&e->allocator, e->capture.data, e->capture.size, e->config.filter,
                                    e->config.levels, e->vertex_count, &e->adj, e->bseg_frames, e->bseg_fill, d);
}

/* As mixed_lifting_code, at the slope `lambda`: the quality path's allocation
 * (candidates sampled, the model at the finest) at that slope; the target's own
 * streaming state is left alone. */
static ml_status mixed_lifting_trial(ml_encoder *e, double lambda, uint32_t index, uint32_t first, double *d)
{
    const ml_target target = e->config.target;
    ml_status s;
    e->config.target = ML_TARGET_QUALITY;
    e->trial_lambda = lambda;
    s = mixed_lifting_code(e, index, first, d);
    e->config.target = target;
    e->trial_lambda = 0.0;
    return s;
}

#define ML_MIXED_TRIALS 6        /* lifting codings a segment's search may take */
#define ML_MIXED_CLOSE 0.005     /* ... ending within this share of its target */

/* The lifting way of a segment with a rate target: coded as the lifting mode
 * streams a rate (each GOP's share plus what the earlier ones left, the steps
 * allocated for the bits, not at one slope, so no rate is jumped over), the
 * carry it starts from the segment's; *lambda the middle of the slopes its GOPs
 * took, *d its exact error. */
static ml_status mixed_lifting_rate(ml_encoder *e, uint32_t index, uint32_t first, double *lambda, double *d)
{
    const double carry = e->rate_carry, lmin = e->lambda_min, lmax = e->lambda_max;
    ml_status s;
    e->lambda_min = 1e300;
    e->lambda_max = 0.0;
    s = mixed_lifting_code(e, index, first, d);
    if (e->lambda_max > 0.0 && e->lambda_min <= e->lambda_max) *lambda = sqrt(e->lambda_min * e->lambda_max);
    e->rate_carry = carry;   /* the segment's bits are carried once it is written */
    e->lambda_min = e->lambda_min < lmin ? e->lambda_min : lmin;
    e->lambda_max = e->lambda_max > lmax ? e->lambda_max : lmax;
    if (s == ML_OK) {
        ml_buffer swap = e->capture_best;
        e->capture_best = e->capture;
        e->capture = swap;
    }
    return s;
}

/* The lifting way of a segment with an error target: the slope found by a secant
 * search on log(error / share) against log(lambda), from the given slope, each step
 * coded and measured exactly; the trial closest to the share is left in
 * e->capture_best, its slope in *lambda, its error in *d. */
static ml_status mixed_lifting_search(ml_encoder *e, double want, uint32_t index, uint32_t first,
                                      double *lambda, double *d)
{
    /* the slope of log error against log lambda the search starts from: the error
     * about in proportion to lambda */
    const double slope0 = 1.0;
    double lam = *lambda, prev_lam = 0.0, prev_g = 0.0, prev_step = 0.0, best = HUGE_VAL;
    int it;
    ml_status s = ML_OK;
    for (it = 0; it < ML_MIXED_TRIALS; it++) {
        double dl, g, step, slope = slope0;
        if ((s = mixed_lifting_trial(e, lam, index, first, &dl)) != ML_OK) return s;
        /* an error of 0 (lossless on the grid) counts as far below any share */
        g = log((dl > 1e-3 * want ? dl : 1e-3 * want) / want);
        if (fabs(g) < best) {
            ml_buffer swap = e->capture_best;
            best = fabs(g);
            e->capture_best = e->capture;
            e->capture = swap;
            *lambda = lam;
            *d = dl;
        }
        if (fabs(g) <= log(1.0 + ML_MIXED_CLOSE)) break;
        if (it > 0 && lam != prev_lam) {
            const double sec = (g - prev_g) / (log(lam) - log(prev_lam));
            /* a secant of the right sign and a sane size, else the default */
            if (sec > 0.1 && sec < 4.0) slope = sec;
        }
        step = -g / slope;
        if (it > 0 && fabs(g - prev_g) < 1e-9 && step * prev_step > 0.0)
            /* a flat stretch (lossless on the grid, say): stride out */
            step = prev_step > 0.0 ? fmax(2.0 * prev_step, 2.0) : fmin(2.0 * prev_step, -2.0);
        if (step > 4.0) step = 4.0;          /* at most a factor e^4 a step */
        if (step < -4.0) step = -4.0;
        prev_lam = lam;
        prev_g = g;
        prev_step = step;
        lam *= exp(step);
        if (!(lam > 1e-9 && lam < 1e30)) break;
    }
    return s;
}

/* Codes the buffered segment each way at the slope that meets its share, and
 * writes the way that does better at the share: by error, fewer bits once each
 * way's miss is priced at its own slope (bits + (D - share) / lambda); by rate,
 * less error (D + lambda (bits - share)). A clip of one segment so gets what the
 * better single mode gives at the target, where one slope for both ways would
 * jump from one way's rate to the other's. */
static ml_status write_mixed_segment_target(ml_encoder *e)
{
    const uint32_t S = e->bseg_fill, index = e->gops_total, first = e->frames_coded;
    const int by_rate = e->config.target == ML_TARGET_RATE;
    const double want = mixed_share(e, S, first);
    double lam_b, lam_l, d_b = 0.0, d_l = 0.0, bits_b, bits_l, cost_b, cost_l;
    uint64_t pad, bytes, bytes_b;
    ml_bseg_enc *an;
    ml_buffer held;   /* the BSEG payload while the lifting trials use e->chunk */
    int ok = 1, basis;
    ml_status s;
    /* the basis way, as the basis mode meets a segment's share */
    if ((s = bseg_analyse(e, S, &an)) != ML_OK)
        return s;
    lam_b = bseg_lambda(e, an, S, first, &ok);
    e->chunk.size = 0;
    s = ok ? ml_bseg_encode(an, lam_b, index, first, &e->chunk) : ML_ERR_OUT_OF_MEMORY;
    if (s == ML_OK && by_rate) s = bseg_meet_rate(e, an, S, first, &lam_b);
    ml_bseg_enc_free(an);
    if (s == ML_OK && e->chunk.failed) s = ML_ERR_OUT_OF_MEMORY;
    if (s == ML_OK)
        s = ml_segment_error_basis(&e->allocator, e->chunk.data, (uint32_t)e->chunk.size, bseg_version(e), e->vertex_count, &e->adj,
                                   e->bseg_frames, S, &d_b);
    if (s != ML_OK) return s;
    bytes_b = (uint64_t)e->chunk.size + ML_CHUNK_OVERHEAD + bseg_fill_bytes(e, &e->chunk, S, &pad);
    bits_b = 8.0 * (double)bytes_b;
    held = e->chunk;
    ml_buffer_init(&e->chunk, &e->allocator);
    /* the lifting way (an error target: its search starts from the basis way's
     * slope where that met the share, the two ways' slopes at a share being alike,
     * else from the quality default's) */
    lam_l = fabs(log((d_b > 0.0 ? d_b : 1e-3 * want) / want)) < log(1.5) ? lam_b : lambda_of_quality(50.0, e->weight[0]);
    s = by_rate ? mixed_lifting_rate(e, index, first, &lam_l, &d_l)
                : mixed_lifting_search(e, want, index, first, &lam_l, &d_l);
    {
        ml_buffer swap = e->chunk;
        e->chunk = held;
        held = swap;
        ml_buffer_free(&held);
    }
    if (s != ML_OK) return s;
    bits_l = 8.0 * (double)e->capture_best.size;
    if (by_rate) {
        cost_b = d_b + lam_b * (bits_b - want);
        cost_l = d_l + lam_l * (bits_l - want);
    } else {
        cost_b = bits_b + (d_b - want) / lam_b;
        cost_l = bits_l + (d_l - want) / lam_l;
    }
    basis = (e->disabled_tools & ML_ENCODER_MIXED_ALTERNATE) ? (e->mixed_segments & 1u) != 0 : cost_b < cost_l;
    /* every lifting trial advanced the counts to the segment's end */
    if (basis) {
        e->gops_total = index + 1;
        e->frames_coded = first + S;
        if ((s = write_bseg_fill(e, &e->chunk, S)) != ML_OK) return s;
        if ((s = write_chunk(e, "BSEG")) != ML_OK) return s;
        bytes = bytes_b;
        note_lambda(e, lam_b);
    } else {
        if (e->config.write(e->config.write_user, e->capture_best.data, e->capture_best.size) != 0) return ML_ERR_WRITE;
        bytes = e->capture_best.size;
        note_lambda(e, lam_l);
    }
    if (by_rate) carry_rate(e, S, first, 8.0 * (double)bytes);
    e->mixed_segments++;
    e->bseg_fill = 0;
    e->bseg_deviation = 0.0;
    return ML_OK;
}

/* The mixed mode's push: the frame on the grid into the segment buffer. */
static ml_status push_mixed_frame(ml_encoder *e, const float *xyz)
{
    const size_t W = 3 * (size_t)e->vertex_count;
    int32_t *slot = e->bseg_frames + (size_t)e->bseg_fill * W;
    ml_status s;
    if (!ml_grid_quantize(&e->grid, xyz, e->vertex_count, slot)) return ML_ERR_RANGE;
    e->bseg_deviation += frame_deviation(slot, e->vertex_count);
    e->bseg_fill++;
    e->frames_total++;
    if (e->bseg_fill == e->bseg_cap && (s = write_mixed_segment(e)) != ML_OK) return fail(e, s);
    return ML_OK;
}

/* The basis mode's push: the frame on the grid into the segment buffer. */
static ml_status push_basis_frame(ml_encoder *e, const float *xyz)
{
    const size_t W = 3 * (size_t)e->vertex_count;
    int32_t *slot = e->bseg_frames + (size_t)e->bseg_fill * W;
    ml_status s;
    if (!ml_grid_quantize(&e->grid, xyz, e->vertex_count, slot)) return ML_ERR_RANGE;
    e->bseg_deviation += frame_deviation(slot, e->vertex_count);
    e->bseg_fill++;
    e->frames_total++;
    if (e->bseg_fill == bseg_length(e, e->gops_total) || e->bseg_fill == e->bseg_cap) {
        if ((s = write_bseg(e)) != ML_OK) return fail(e, s);
    }
    return ML_OK;
}

/* Sum over vertices of the squared distance to the frame's mean position: the
 * frame's share of ||G - E(G)||^2 in the KG error. */
static double frame_deviation(const int32_t *q, uint32_t V)
{
    double mean[3] = { 0.0, 0.0, 0.0 }, dev = 0.0;
    uint32_t v;
    int a;
    if (V < (1u << 28)) {
        /* grid values below 2^24: every partial sum is an integer below 2^53, so the
         * double sums are exact, the same as these */
        int64_t sum[3] = { 0, 0, 0 };
        for (v = 0; v < V; v++)
            for (a = 0; a < 3; a++) sum[a] += q[3 * v + a];
        for (a = 0; a < 3; a++) mean[a] = (double)sum[a];
    } else {
        for (v = 0; v < V; v++)
            for (a = 0; a < 3; a++) mean[a] += q[3 * v + a];
    }
    for (a = 0; a < 3; a++) mean[a] /= (double)V;
    for (v = 0; v < V; v++)
        for (a = 0; a < 3; a++) {
            double d = q[3 * v + a] - mean[a];
            dev += d * d;
        }
    return dev;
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
    if (e->vertex_order) {
        /* the geometry is coded in the connectivity's vertex order */
        uint32_t v;
        for (v = 0; v < e->vertex_count; v++)
            memcpy(e->permuted + 3 * (size_t)e->vertex_order[v], xyz + 3 * (size_t)v, 3 * sizeof(float));
        xyz = e->permuted;
    }
    if (e->config.mode == ML_MODE_BASIS) return push_basis_frame(e, xyz);
    if (e->config.mode == ML_MODE_MIXED) return push_mixed_frame(e, xyz);
    /* a frame off the grid is refused without consuming it */
    if (!ml_grid_quantize(&e->grid, xyz, e->vertex_count, e->grid_frame)) return ML_ERR_RANGE;
    if (!ml_lift_fwd_push(&e->transform, e->grid_frame)) return fail(e, ML_ERR_OUT_OF_MEMORY);
    {
        /* the GOP this frame belongs to, for the KG target's per-GOP budget */
        uint32_t gop = e->gops_total - e->seg_gops_done + e->seg_frames / e->gop_size;
        if (e->seg_frames % e->gop_size == 0) e->gop_deviation[gop % ML_DEV_RING] = 0.0;
        e->gop_deviation[gop % ML_DEV_RING] += frame_deviation(e->grid_frame, e->vertex_count);
    }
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
    if (e->bseg_fill > 0 && (s = e->config.mode == ML_MODE_MIXED ? write_mixed_segment(e) : write_bseg(e)) != ML_OK)
        return fail(e, s);
    if (e->seg_frames > 0 && !e->seg_ended) {
        if (!ml_lift_fwd_end(&e->transform)) return fail(e, ML_ERR_OUT_OF_MEMORY);
        e->seg_ended = 1;
        if ((s = drain(e)) != ML_OK) return fail(e, s);
    }
    ml_put_u32(tail, e->frames_total);
    ml_put_u32(tail + 4, e->gops_total);
    if (!e->config.analysis_only &&
        (s = ml_chunk_write(e->config.write, e->config.write_user, "TAIL", tail, 8)) != ML_OK) return fail(e, s);
    if (e->config.analysis_only) e->analysis_beta = model_correction(e);
    e->finished = 1;
    return ML_OK;
}

/* How much the analysis found the real error above the model's (1 if unknown). */
static double analysis_beta(const ml_encoder *e) { return e->analysis_beta > 0.0 ? e->analysis_beta : 1.0; }

/* How the coder's rates compared with the model's in the analysis (1 if unknown). */
static double analysis_rho(const ml_encoder *e)
{
    return e->analysis_rate_model > 0.0 && e->analysis_rate_real > 0.0 ? e->analysis_rate_real / e->analysis_rate_model
                                                                          : 1.0;
}

/* The grid lambda whose total (the sequence's distortion or rate, monotone in
 * lambda) comes closest to `want`, in ratio. No interpolation between grid points:
 * on a short sequence the totals are coarse step functions of lambda, and a point
 * between two grid values can land on either side of a step; the second pass makes
 * exactly the analysis's choices at a grid lambda. */
static double grid_pick(const double *f, double want)
{
    int l, pick = 0;
    double best = 1e300;
    for (l = 0; l < ML_ANALYSIS_LAMBDAS; l++) {
        double miss = f[l] > 0.0 && want > 0.0 ? fabs(log(f[l] / want)) : fabs(f[l] - want);
        if (miss < best) { best = miss; pick = l; }
    }
    return ML_ANALYSIS_LOG2(pick);
}

/* As grid_pick, for totals that are smooth in lambda (the basis mode's: many
 * vectors, each kept or dropped and its step chosen along the slope): log2 lambda
 * interpolated linearly in log f between the grid points that bracket `want`. */
static double grid_interpolate(const double *f, double want)
{
    int l;
    if (!(want > 0.0)) return grid_pick(f, want);
    for (l = 0; l + 1 < ML_ANALYSIS_LAMBDAS; l++) {
        const double a = f[l], b = f[l + 1];
        if (a > 0.0 && b > 0.0 && a != b && ((a <= want && want <= b) || (b <= want && want <= a)))
            return ML_ANALYSIS_LOG2(l) + 0.125 * log(want / a) / log(b / a);
    }
    return grid_pick(f, want);
}

ml_status ml_encoder_analysis_lambda(const ml_encoder *e, ml_target target, double value, double *lambda)
{
    double log2_lambda, coords;
    if (!e || !lambda) return ML_ERR_INVALID_ARGUMENT;
    coords = 3.0 * (double)e->vertex_count * e->frames_total;
    if (!e->config.analysis_only || !e->finished) return ML_ERR_STATE;
    if (!(value > 0.0)) return ML_ERR_INVALID_ARGUMENT;
    if (target == ML_TARGET_RATE) {
        double want = value * (double)e->vertex_count * e->frames_total - e->fixed_bits - e->analysis_overhead_bits;
        log2_lambda = e->config.mode == ML_MODE_BASIS ? grid_interpolate(e->analysis_bits, want)
                                                      : grid_pick(e->analysis_bits, want / analysis_rho(e));
    } else if (target == ML_TARGET_KG_ERROR || target == ML_TARGET_RMSE) {
        double allowed;
        if (target == ML_TARGET_KG_ERROR) allowed = (value / 100.0) * (value / 100.0) * e->analysis_deviation;
        else allowed = (value * e->diagonal_grid) * (value * e->diagonal_grid) * coords;
        log2_lambda = e->config.mode == ML_MODE_BASIS ? grid_interpolate(e->analysis_wsse, allowed - coords / 12.0)
                                                      : grid_pick(e->analysis_wsse, (allowed - coords / 12.0) / analysis_beta(e));
    } else {
        return ML_ERR_INVALID_ARGUMENT;
    }
    *lambda = pow(2.0, log2_lambda);
    return ML_OK;
}

ml_status ml_encoder_analysis_plan(const ml_encoder *e, ml_target target, double value, ml_rd_plan *plan)
{
    const double *f;
    double want, coords;
    int l, lo = -1, hi = -1;
    if (!e || !plan) return ML_ERR_INVALID_ARGUMENT;
    if (!e->config.analysis_only || !e->finished) return ML_ERR_STATE;
    if (e->config.mode == ML_MODE_BASIS) return ML_ERR_INVALID_ARGUMENT;  /* ml_encoder_analysis_lambda */
    if (!(value > 0.0)) return ML_ERR_INVALID_ARGUMENT;
    coords = 3.0 * (double)e->vertex_count * e->frames_total;
    if (target == ML_TARGET_RATE) {
        f = e->analysis_bits;
        want = (value * (double)e->vertex_count * e->frames_total - e->fixed_bits - e->analysis_overhead_bits) /
               analysis_rho(e);
    } else if (target == ML_TARGET_KG_ERROR || target == ML_TARGET_RMSE) {
        double allowed = target == ML_TARGET_KG_ERROR ? (value / 100.0) * (value / 100.0) * e->analysis_deviation
                       : (value * e->diagonal_grid) * (value * e->diagonal_grid) * coords;
        f = e->analysis_wsse;
        want = (allowed - coords / 12.0) / analysis_beta(e);
    } else {
        return ML_ERR_INVALID_ARGUMENT;
    }
    /* the neighbouring grid slopes whose totals bracket the budget: rate falls and
     * distortion rises with lambda */
    for (l = 0; l + 1 < ML_ANALYSIS_LAMBDAS; l++) {
        int bracket = target == ML_TARGET_RATE ? (f[l] >= want && f[l + 1] <= want)
                                               : (f[l] <= want && f[l + 1] >= want);
        if (bracket) { lo = l; hi = l + 1; break; }
    }
    if (lo < 0) {
        double single;
        ml_encoder_analysis_lambda(e, target, value, &single);
        plan->lambda_low = plan->lambda_high = single;
    } else {
        plan->lambda_low = pow(2.0, ML_ANALYSIS_LOG2(lo));
        plan->lambda_high = pow(2.0, ML_ANALYSIS_LOG2(hi));
    }
    plan->budget = want > 0.0 ? want : 0.0;
    plan->frames = e->frames_total ? e->frames_total : 1;
    plan->by_rate = target == ML_TARGET_RATE;
    return ML_OK;
}

uint32_t ml_encoder_frames_pending(const ml_encoder *e)
{
    return e ? e->frames_total - e->frames_coded : 0;
}
