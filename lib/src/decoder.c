/* The streaming decoder: bytes in (any piece size), frames out.
 *
 * Bytes go through the incremental chunk reader; each verified chunk is processed
 * as soon as it is complete. A GOP chunk's coefficients go straight into the inverse
 * lifting pipeline's slots, and every frame they make reconstructible is queued.
 * push() stops taking bytes while frames wait to be pulled, so memory stays within
 * the transform window however the caller feeds the stream. */
#include <string.h>

#include "meshlift.h"
#include "bytes.h"
#include "chunk.h"
#include "coef_store.h"
#include "connectivity.h"
#include "gop_codec.h"
#include "grid.h"
#include "header.h"
#include "basis_segment.h"
#include "lifting.h"
#include "mesh_adjacency.h"
#include "predict_plan.h"
#include "memory.h"
#include "mem_meter.h"
#include "mesh_share.h"

/* A decoded basis segment: its basis, the plan that reconstructs its frames, its
 * coefficients (form 0 only; form 1's live in the plan) and where it lies in the
 * stream. plan.basis points at basis: seg_moved puts it back after a move. */
typedef struct held_seg {
    ml_basis basis;
    ml_basis_plan plan;
    int32_t *bcoef;           /* k x V dequantized coefficients */
    uint32_t first, frames;   /* the stream's index of its frame 0; S */
} held_seg;

struct ml_decoder {
    ml_allocator allocator;   /* the meter's: every allocation after create */
    ml_mem_meter meter;
    ml_decoder_config config;
    ml_chunk_reader reader;
    ml_status error;
    uint64_t error_offset;
    int finished;

    int have_header, have_conn, have_tail;
    ml_stream_info info;
    ml_grid grid;
    uint32_t *triangles;
    uint32_t head_flags;
    uint32_t *from_coded;     /* input vertex -> coded vertex, when CONN has a permutation */
    ml_conn_info conn;
    ml_conn_name conn_name;   /* valid once have_conn_name */
    int have_conn_name;       /* CONN read (or named one that was not given) */
    ml_adjacency adj;         /* format 2: earlier neighbours for the spatial prediction */
    ml_predict_plan pplan;    /* ... and the faster undo of it (adj.plan, built at the
                               * first segment chunk) */
    int have_adj;
    const ml_mesh *mesh;      /* the connectivity above is this mesh's (config.mesh):
                               * not the decoder's to free; pplan has only its scratch */

    ml_lift_inv transform;
    int transform_ready;
    /* the high-band frames of the GOPs decoded, held quantized until the transform
     * asks for them (coef_store.h); a GOP's are staged while it decodes and held
     * only once it decoded whole */
    ml_coef_store held_store;
    ml_coef_queue held[ML_MAX_LEVELS];
    ml_coef_frame *staged[2 * ML_MAX_GOP_HIGH];
    uint8_t staged_band[2 * ML_MAX_GOP_HIGH];
    uint32_t staged_count;
    int32_t *gop_scratch;     /* one coefficient frame (3V) to decode a high frame in */
    int32_t *prev_low;        /* the previous GOP's dequantized low band (3V; version 3) */
    int have_prev_low;        /* ... of the current segment */
    uint32_t gop_size;
    uint32_t next_gop;        /* global index the next GOP chunk must carry */
    uint32_t seg_gop;         /* local index of the next GOP in its segment */
    int seg_closed;           /* the current segment's last GOP was read */
    int seg_closed_early;     /* ... before its K-th GOP: only TAIL may follow */
    uint32_t seg_first_frame; /* global index of the current segment's frame 0 */
    uint32_t seg_pulled;      /* frames of the current segment already pulled */
    uint32_t seg_len;         /* frames of the current segment, once closed */
    uint32_t frames_total;    /* frames announced by GOP chunks so far */
    uint64_t lead_bytes;      /* bytes of the ancillary chunks since the last critical one */
    char error_chunk[5];      /* type of the chunk the error lies in, or "" */

    /* resilient decoding (spec section 13.4) */
    ml_buffer resync;         /* input held after a garbled chunk: scanned for the next
                               * chunk header, then fed to the reader from there */
    size_t resync_pos;        /* next byte of resync to scan or to feed */
    uint64_t resync_offset;   /* input offset of resync.data[0] */
    int scanning;             /* looking for a chunk header */
    int damaged;              /* a damage not yet reported: skipping to the next segment */
    int seeking;              /* after ml_decoder_seek: waiting for a segment's first GOP */
    ml_damage damage;         /* the first damage since the last report */
    uint32_t frames_lost, damage_count;
    uint64_t input_bytes;     /* bytes taken by push */
    uint64_t resync_work;     /* bytes scanned or fed again, bounded by the input's size */

    /* basis mode (HEAD mode 1, spec section 14): the current BSEG's basis and
     * coefficients; its frames are reconstructed ML_BASIS_BATCH at a time as they
     * are pulled (a block of coefficients then serves several frames) */
    int basis_mode;           /* the current segment is a BSEG (always in mode 1) */
    int mixed;                /* HEAD mode 2 (spec section 14.6): either kind per segment */
    int have_basis;           /* cur holds the current segment */
    held_seg cur;
    held_seg *older;          /* up to config.held_segments - 1 earlier segments kept for
                               * ml_decoder_seek_frame (any order; the one furthest back
                               * goes first) */
    uint32_t n_older;
    int32_t *bframe;          /* ML_BASIS_BATCH reconstructed frames (3V each) */
    uint32_t bframe_t;        /* the segment's frame in bframe[0] (S: none) */
    uint32_t bframe_n;        /* frames bframe holds */
    int bframe_one;           /* after ml_decoder_seek_frame: the next reconstruction is of
                               * the one frame asked for (a player pulling frames in any
                               * order, one instance of a clip after another, would
                               * otherwise pay ML_BASIS_BATCH frames a pull) */
    uint64_t clamped;         /* reconstructed values clamped (only hostile streams) */
};

/* Resynchronisation may look at each byte of input again, but not without bound. */
#define ML_RESYNC_WORK_PER_BYTE 64u
#define ML_RESYNC_PIECE 4096u

void ml_decoder_config_default(ml_decoder_config *c)
{
    if (!c) return;
    memset(c, 0, sizeof(*c));
    c->max_vertices = 1u << 22;
    c->max_triangles = 1u << 23;
    c->max_chunk_bytes = 1u << 28;
    c->max_frames = 0xFFFFFFFFu;
    c->max_memory_bytes = (uint64_t)1 << 30;
}

ml_status ml_decoder_create(const ml_decoder_config *config, ml_decoder **out)
{
    ml_allocator a;
    ml_decoder *d;
    ml_decoder_config c;
    size_t i;
    if (out) *out = NULL;
    if (!config || !out) return ML_ERR_INVALID_ARGUMENT;
    if ((config->allocator.alloc == NULL) != (config->allocator.free == NULL)) return ML_ERR_INVALID_ARGUMENT;
    for (i = 0; i < sizeof(config->reserved); i++) if (config->reserved[i]) return ML_ERR_INVALID_ARGUMENT;
    c = *config;
    if (!c.max_vertices) c.max_vertices = 1u << 22;
    if (!c.max_triangles) c.max_triangles = 1u << 23;
    if (!c.max_chunk_bytes) c.max_chunk_bytes = 1u << 28;
    if (!c.max_frames) c.max_frames = 0xFFFFFFFFu;
    if (!c.max_memory_bytes) c.max_memory_bytes = (uint64_t)1 << 30;
    if (c.max_memory_bytes < sizeof(*d)) return ML_ERR_LIMIT;
    /* sizes of 3V or 3T 32-bit values, with room to spare, must be addressable */
    if ((uint64_t)c.max_vertices * 64 > (uint64_t)((size_t)-1) || (uint64_t)c.max_triangles * 64 > (uint64_t)((size_t)-1))
        return ML_ERR_INVALID_ARGUMENT;
    a = ml_allocator_resolve(&c.allocator);
    d = (ml_decoder *)ml_alloc_zeroed(&a, 1, sizeof(*d));
    if (!d) return ML_ERR_OUT_OF_MEMORY;
    d->meter.base = a;
    d->meter.limit = c.max_memory_bytes;
    d->meter.used = d->meter.peak = sizeof(*d);
    d->allocator = ml_mem_meter_allocator(&d->meter);
    d->config = c;
    ml_chunk_reader_init(&d->reader, &d->allocator, c.max_chunk_bytes);
    ml_buffer_init(&d->resync, &d->allocator);
    *out = d;
    return ML_OK;
}

static void seg_free(ml_decoder *d, held_seg *g)
{
    ml_basis_plan_free(&g->plan, &d->allocator);
    ml_basis_free(&g->basis, &d->allocator);
    ml_free(&d->allocator, g->bcoef);
    memset(g, 0, sizeof(*g));
}

static void seg_moved(held_seg *g) { g->plan.basis = &g->basis; }

/* The current basis segment goes. */
static void drop_basis(ml_decoder *d)
{
    if (!d->have_basis) return;
    seg_free(d, &d->cur);
    d->have_basis = 0;
}

/* ... and every older one kept (a seek by bytes, a lifting segment, the end). */
static void drop_held(ml_decoder *d)
{
    uint32_t i;
    drop_basis(d);
    for (i = 0; i < d->n_older; i++) seg_free(d, &d->older[i]);
    d->n_older = 0;
}

void ml_decoder_destroy(ml_decoder *d)
{
    ml_allocator a, base;
    if (!d) return;
    a = d->allocator;
    drop_held(d);
    ml_free(&a, d->older);
    ml_free(&a, d->bframe);
    base = d->meter.base;
    ml_chunk_reader_free(&d->reader);
    ml_buffer_free(&d->resync);
    if (d->transform_ready) {
        uint32_t j;
        ml_lift_inv_free(&d->transform);
        for (j = 0; j < ML_MAX_LEVELS; j++) ml_coef_queue_clear(&d->held[j], &d->held_store);
        ml_coef_store_free(&d->held_store);
    }
    ml_free(&a, d->gop_scratch);
    ml_free(&a, d->prev_low);
    if (d->mesh) {
        ml_predict_plan_free_scratch(&d->pplan, &a);
    } else {
        ml_free(&a, d->triangles);
        ml_free(&a, d->from_coded);
        ml_predict_plan_free(&d->pplan, &a);
        ml_adjacency_free(&d->adj, &a);
    }
    ml_free(&base, d);
}

/* An allocation refused for max_memory_bytes is a limit, not the allocator's failure. */
static ml_status memory_status(const ml_decoder *d, ml_status s)
{
    return s == ML_ERR_OUT_OF_MEMORY && d->meter.hit ? ML_ERR_LIMIT : s;
}

/* Why a transform slot could not be had: memory (the limit or the allocator), or
 * else the window limit. */
static ml_status slot_failure(const ml_decoder *d)
{
    return d->meter.hit || d->meter.base_failed ? ML_ERR_OUT_OF_MEMORY : ML_ERR_LIMIT;
}

static uint32_t frames_pending(const ml_decoder *d)
{
    if (d->basis_mode) return d->have_basis ? d->cur.frames - d->seg_pulled : 0;
    return d->transform_ready ? d->transform.out.end - d->seg_pulled : 0;
}

/* Frames are reconstructed on demand, one ahead of the caller: when none waits,
 * run the inverse transform as far as one more frame. */
static ml_status produce(ml_decoder *d)
{
    if (d->basis_mode) {
        /* the next frames of a basis segment, straight from its basis and coefficients */
        if (frames_pending(d) > 0 && (d->seg_pulled < d->bframe_t || d->seg_pulled - d->bframe_t >= d->bframe_n)) {
            const uint32_t batch = d->bframe_one ? 1 : ML_BASIS_BATCH;
            const uint32_t n = frames_pending(d) < batch ? frames_pending(d) : batch;
            d->bframe_one = 0;
            d->clamped += ml_basis_reconstruct(&d->cur.plan, d->seg_pulled, d->seg_pulled + n, d->bframe);
            d->bframe_t = d->seg_pulled;
            d->bframe_n = n;
        }
        return ML_OK;
    }
    if (!d->transform_ready || frames_pending(d) > 0) return ML_OK;
    if (!ml_lift_inv_run(&d->transform, 1)) {
        if (!d->error) { d->error = memory_status(d, ML_ERR_OUT_OF_MEMORY); d->error_offset = d->reader.offset; }
        return d->error;
    }
    return ML_OK;
}

/* A basis segment whose frames have all been pulled is kept for
 * ml_decoder_seek_frame until a chunk of the next segment comes: then it goes
 * (called first thing for a GOPD or BSEG chunk). */
static void retire_basis(ml_decoder *d)
{
    const uint32_t cap = d->config.held_segments > 1 ? d->config.held_segments - 1 : 0;
    uint32_t i, far = 0;
    if (!d->have_basis || frames_pending(d) != 0) return;
    if (cap > 0 && !d->older) d->older = (held_seg *)ml_alloc_array(&d->allocator, cap, sizeof(held_seg));
    if (!d->older) {
        /* (kept only when there is room: the refusal is not the stream's) */
        d->meter.hit = 0;
        drop_basis(d);
        return;
    }
    if (d->n_older == cap) {
        /* full: the one furthest back goes */
        for (i = 1; i < cap; i++) if (d->older[i].first < d->older[far].first) far = i;
        seg_free(d, &d->older[far]);
        d->older[far] = d->older[--d->n_older];
        seg_moved(&d->older[far]);
    }
    d->older[d->n_older] = d->cur;
    seg_moved(&d->older[d->n_older++]);
    memset(&d->cur, 0, sizeof(d->cur));
    d->have_basis = 0;
}

/* Makes older segment i the current one, its frame `at` next (the current one, if
 * any, takes its place among the older). */
static void hold_as_current(ml_decoder *d, uint32_t i, uint32_t at)
{
    if (d->have_basis) {
        const held_seg t = d->cur;
        d->cur = d->older[i];
        d->older[i] = t;
        seg_moved(&d->older[i]);
    } else {
        d->cur = d->older[i];
        d->older[i] = d->older[--d->n_older];
        if (i < d->n_older) seg_moved(&d->older[i]);
        d->have_basis = 1;
    }
    seg_moved(&d->cur);
    d->seg_first_frame = d->cur.first;
    d->seg_pulled = at;
    d->bframe_t = d->cur.frames;   /* the batch is another segment's */
    d->bframe_n = 0;
    d->bframe_one = 0;
}

/* The older segment decoded last (the largest first frame), or n_older when none. */
static uint32_t latest_older(const ml_decoder *d)
{
    uint32_t i, last = d->n_older;
    for (i = 0; i < d->n_older; i++)
        if (last == d->n_older || d->older[i].first > d->older[last].first) last = i;
    return last;
}

/* The older segment holding stream frame f, or n_older. */
static uint32_t older_holding(const ml_decoder *d, uint64_t f)
{
    uint32_t i;
    for (i = 0; i < d->n_older; i++)
        if (f >= d->older[i].first && f - d->older[i].first < d->older[i].frames) break;
    return i;
}

/* The next frame of a basis segment (one pending) from its batch, reconstructed
 * first if the batch does not hold it (a segment decoded since the last produce). */
static const int32_t *basis_frame(ml_decoder *d)
{
    produce(d);
    return d->bframe + (size_t)(d->seg_pulled - d->bframe_t) * 3 * d->info.vertex_count;
}

/* The first frame not delivered from the current segment. */
static uint32_t frames_delivered(const ml_decoder *d) { return d->seg_first_frame + d->seg_pulled; }

/* Resilient mode: the damage's extent is known (decoding resumes at resume). */
static void report_damage(ml_decoder *d, uint32_t first, uint32_t count, uint64_t resume)
{
    d->damage.first_frame = first;
    d->damage.frame_count = count;
    d->damage.resume_offset = resume;
    d->frames_lost = count > 0xFFFFFFFFu - d->frames_lost ? 0xFFFFFFFFu : d->frames_lost + count;
    d->damage_count++;
    d->damaged = 0;
    if (d->config.on_damage) d->config.on_damage(d->config.damage_user, &d->damage);
}

/* The transform's fill function: the next held frame of level j, dequantized. */
static int fill_high(void *user, uint32_t j, int32_t *dst)
{
    ml_decoder *d = (ml_decoder *)user;
    ml_coef_frame *f = ml_coef_queue_pop(&d->held[j - 1]);
    if (!f) return 0;   /* never: the transform asks only for the frames deferred */
    ml_coef_unpack(&d->held_store, f, dst);
    ml_coef_release(&d->held_store, f);
    return 1;
}

/* The GOP decoder's sink: a high-band frame of the GOP under way, staged. */
static int stage_high(void *user, uint32_t band, const int32_t *q, const uint32_t step[3], const uint32_t offset[3])
{
    ml_decoder *d = (ml_decoder *)user;
    ml_coef_frame *f;
    if (d->staged_count == sizeof(d->staged) / sizeof(d->staged[0])) return 0;
    if (!(f = ml_coef_pack(&d->held_store, q, step, offset))) return 0;
    d->staged[d->staged_count] = f;
    d->staged_band[d->staged_count] = (uint8_t)band;
    d->staged_count++;
    return 1;
}

/* The staged frames: held (commit) or given back. */
static void unstage(ml_decoder *d, int commit)
{
    uint32_t i;
    for (i = 0; i < d->staged_count; i++) {
        if (commit) ml_coef_queue_push(&d->held[d->staged_band[i] - 1], d->staged[i]);
        else ml_coef_release(&d->held_store, d->staged[i]);
    }
    d->staged_count = 0;
}

/* The inverse transform restarted, the frames it held forgotten. */
static void transform_reset(ml_decoder *d)
{
    uint32_t j;
    ml_lift_inv_reset(&d->transform);
    for (j = 0; j < ML_MAX_LEVELS; j++) ml_coef_queue_clear(&d->held[j], &d->held_store);
}

static ml_status on_head(ml_decoder *d, const uint8_t *p, uint32_t size)
{
    ml_status s;
    size_t width;
    if (d->have_header) return ML_ERR_CORRUPT;
    if ((s = ml_header_parse_flags(p, size, &d->info, &d->head_flags)) != ML_OK) return s;
    if (d->info.vertex_count > d->config.max_vertices || d->info.triangle_count > d->config.max_triangles)
        return ML_ERR_LIMIT;
    d->grid.bits = d->info.grid_bits;
    memcpy(d->grid.origin, d->info.grid_origin, sizeof(d->grid.origin));
    d->grid.step = d->info.grid_step;
    d->gop_size = 1u << d->info.levels;
    width = 3 * (size_t)d->info.vertex_count;
    if (!ml_lift_inv_init(&d->transform, &d->allocator, ml_filter_get(d->info.filter), d->info.levels,
                          width, 64u + (8u << d->info.levels)))
        return ML_ERR_CORRUPT;
    ml_coef_store_init(&d->held_store, &d->allocator, width);
    ml_lift_inv_set_fill(&d->transform, fill_high, d);
    d->transform_ready = 1;
    d->mixed = d->info.mode == ML_MODE_MIXED;
    if (d->info.mode == ML_MODE_BASIS || d->mixed) {
        d->basis_mode = d->info.mode == ML_MODE_BASIS;
        if (!(d->bframe = (int32_t *)ml_alloc_array(&d->allocator, width * ML_BASIS_BATCH, sizeof(int32_t))))
            return ML_ERR_OUT_OF_MEMORY;
    }
    d->have_header = 1;
    return ML_OK;
}

static ml_status on_conn(ml_decoder *d, const uint8_t *p, uint32_t size)
{
    ml_conn_decoded cd;
    ml_status s;
    int named = 0, shared = 0;
    if (d->have_conn || d->next_gop > 0) return ML_ERR_CORRUPT;
    if (size > 0 && p[0] == ML_CONN_EXTERNAL) {
        /* another stream's connectivity, named by its payload's size and hash: only
         * the mesh made from that stream has it */
        if (d->info.format_version < ML_FORMAT_VERSION_EXTERNAL_CONN) return ML_ERR_UNSUPPORTED;
        if (size != ML_CONN_EXTERNAL_SIZE) return ML_ERR_CORRUPT;
        /* the mesh it needs, also when it is not given (ml_decoder_get_conn_name) */
        d->conn_name = ml_conn_external_name(p);
        d->have_conn_name = 1;
        if (!d->config.mesh || !ml_mesh_matches_external(d->config.mesh, &d->info, d->head_flags, &d->conn_name))
            return ML_ERR_NEED_MESH;
        named = 1;
    } else {
        shared = d->config.mesh && ml_mesh_matches(d->config.mesh, &d->info, d->head_flags, p, size);
        /* its own payload's name: the mesh's when the payload is the mesh's, else one
         * FNV-1a pass over the bytes about to be decoded */
        d->conn_name.payload_bytes = size;
        d->conn_name.hash = shared ? d->config.mesh->conn_hash : ml_conn_hash(p, size);
        d->conn_name.external = 0;
        d->have_conn_name = 1;
    }
    if (named || shared) {
        /* the same connectivity, decoded once already (mesh_share.h) */
        const ml_mesh *m = d->config.mesh;
        d->mesh = m;
        d->triangles = m->triangles;
        d->from_coded = m->from_coded;
        d->adj = m->adj;
        d->have_adj = m->have_adj;
        d->conn = m->conn_info;
        if (named) {
            d->conn.method = ML_CONN_METHOD_EXTERNAL;
            d->conn.payload_bytes = size;
            d->conn.permutation_bytes = 0;
        }
        d->have_conn = 1;
        return ML_OK;
    }
    d->triangles = (uint32_t *)ml_alloc_array(&d->allocator, 3 * (size_t)d->info.triangle_count, sizeof(uint32_t));
    if (!d->triangles) return ML_ERR_OUT_OF_MEMORY;
    /* method 1 (valence coding) exists from format version 2 */
    if (size > 0 && p[0] != 0 && d->info.format_version < 2) return ML_ERR_UNSUPPORTED;
    s = ml_conn_decode_version(p, size, d->info.vertex_count, d->info.triangle_count, d->head_flags,
                               d->info.format_version, d->triangles, &cd, &d->allocator);
    if (s != ML_OK) return s;
    if (cd.have_earlier) {
        /* the permutation's rank model built the prediction's lists already */
        d->adj = cd.earlier;
        cd.have_earlier = 0;
        d->have_adj = 1;
    } else if (d->info.format_version >= 2) {
        /* the geometry's vertex order is the coded one */
        if (!ml_adjacency_build(&d->adj, &d->allocator, d->info.vertex_count,
                                cd.coded_tri ? cd.coded_tri : d->triangles, d->info.triangle_count)) {
            ml_conn_decoded_free(&cd, &d->allocator);
            return ML_ERR_OUT_OF_MEMORY;
        }
        d->have_adj = 1;
    }
    if (cd.perm) {
        /* inverted once, so that each frame is written in the input's order and read
         * from the coded one (ml_grid_dequantize_gathered) */
        uint32_t v;
        d->from_coded = (uint32_t *)ml_alloc_array(&d->allocator, d->info.vertex_count, sizeof(uint32_t));
        if (!d->from_coded) {
            ml_conn_decoded_free(&cd, &d->allocator);
            return ML_ERR_OUT_OF_MEMORY;
        }
        /* an index out of range, or a hole (a vertex given twice) that would leave
         * one unset: checked, though the permutation decoder only ever takes unused
         * vertices below the count */
        memset(d->from_coded, 0xFF, (size_t)d->info.vertex_count * sizeof(uint32_t));
        for (v = 0; v < d->info.vertex_count; v++)
            if (cd.perm[v] < d->info.vertex_count) d->from_coded[cd.perm[v]] = v;
        for (v = 0; v < d->info.vertex_count; v++)
            if (d->from_coded[v] == UINT32_MAX) {
                ml_conn_decoded_free(&cd, &d->allocator);
                return ML_ERR_CORRUPT;
            }
    }
    ml_conn_decoded_free(&cd, &d->allocator);
    /* (has_permutation: from_coded was made, the permutation decoded) */
    ml_conn_describe(&d->conn, cd.method, d->head_flags, size, cd.perm_bytes);
    d->have_conn = 1;
    return ML_OK;
}

/* The transform's low-band ring before a GOP takes its slot: a GOP that fails gives
 * it back, so no frame is ever made from its partly decoded (or never written)
 * coefficients; the frames the earlier GOPs make are still delivered. (Its high
 * bands reach the transform only once it decoded whole: unstage.) */
typedef struct gop_mark { uint32_t low_end; } gop_mark;

static ml_frame_ring *low_ring(ml_decoder *d)
{
    return d->info.levels ? &d->transform.stage[d->info.levels - 1].low_in : &d->transform.out;
}

static void mark_slots(ml_decoder *d, gop_mark *m)
{
    m->low_end = low_ring(d)->end;
}

static ml_status forget_slots(ml_decoder *d, const gop_mark *m, ml_status s)
{
    low_ring(d)->end = m->low_end;
    return s;
}

/* The layout of the spatial prediction's undo (predict_plan.h), made at the first
 * segment chunk that passed the work rule, not with CONN: a stream of no frames,
 * or one refused by that rule, never needs its memory. 0: out of memory. */
static int predict_plan(ml_decoder *d)
{
    if (!d->have_adj || d->adj.plan) return 1;
    if (d->mesh ? !ml_predict_plan_share(&d->pplan, &d->mesh->layout, &d->allocator)
                : !ml_predict_plan_build(&d->pplan, &d->adj, &d->allocator))
        return 0;
    d->adj.plan = &d->pplan;
    return 1;
}

/* Mixed mode: a lifting segment has GOPs in and its last one has not come. */
static int lifting_open(const ml_decoder *d)
{
    return !d->basis_mode && d->seg_gop > 0 && !d->seg_closed;
}

/* Mixed mode, after a seek or a damage: forgets the segment under way (an open
 * lifting one is abandoned) so that decoding starts afresh at a segment start
 * whose first stream frame is `first`. */
static void mixed_restart(ml_decoder *d, uint32_t gop_index, uint32_t first)
{
    drop_held(d);
    transform_reset(d);
    d->seeking = 0;
    d->next_gop = gop_index;
    d->frames_total = first;
    d->seg_first_frame = first;
    d->seg_pulled = d->seg_gop = d->seg_len = 0;
    d->seg_closed = d->seg_closed_early = 0;
    d->have_prev_low = 0;
}

/* Mixed mode (spec section 14.6), a GOPD met while seeking or after a damage:
 * *skip when decoding does not resume at it. It resumes at the next GOP expected
 * (nothing lost) or at a later segment start. */
static ml_status mixed_gop_resume(ml_decoder *d, const ml_gop_header *h, int *skip)
{
    const int start = (h->flags & ML_GOP_SEGMENT_START) != 0;
    const uint32_t from = frames_delivered(d);
    *skip = 1;
    if ((uint64_t)h->first_frame + h->frame_count > d->config.max_frames) return ML_ERR_CORRUPT;
    if (d->seeking) {
        if (!start) return ML_OK;
        d->damaged = 0;
    } else if (!start && lifting_open(d) && h->gop_index == d->next_gop && h->first_frame == d->frames_total) {
        report_damage(d, from, 0, d->reader.chunk_offset);
        *skip = 0;
        return ML_OK;
    } else {
        if (!start || h->gop_index < d->next_gop || h->first_frame < from) return ML_OK;
        report_damage(d, from, h->first_frame - from, d->reader.chunk_offset);
    }
    mixed_restart(d, h->gop_index, h->first_frame);
    d->basis_mode = 0;
    *skip = 0;
    return ML_OK;
}

static ml_status on_gop(ml_decoder *d, const uint8_t *p, uint32_t size)
{
    const uint32_t N = d->info.levels, G = d->gop_size, K = d->info.segment_gops;
    ml_gop_header h;
    ml_gop_layout lay;
    ml_gop_frames fr;
    ml_gop_sink sink;
    gop_mark mark;
    uint32_t data_offset, g, seg_len = 0;
    int last;
    ml_status s;
    if (!d->have_conn || d->info.mode == ML_MODE_BASIS) return ML_ERR_CORRUPT;
    /* (mixed mode) a lifting GOP after basis segments: none is kept, a lifting
     * segment's frames come from the transform */
    if (frames_pending(d) == 0) drop_held(d);
    if ((s = ml_gop_parse_header_mode(p, size, N, d->mixed, &h, &data_offset)) != ML_OK) return s;
    if (d->mixed) {
        /* a lifting segment among basis segments: its place is in the chunk */
        if (d->seeking || d->damaged) {
            int skip;
            if ((s = mixed_gop_resume(d, &h, &skip)) != ML_OK || skip) return s;
        }
        if (h.gop_index != d->next_gop || h.first_frame != d->frames_total) return ML_ERR_CORRUPT;
        /* the first GOP of a lifting segment, and only that one, says so */
        if (((h.flags & ML_GOP_SEGMENT_START) != 0) == lifting_open(d)) return ML_ERR_CORRUPT;
    } else if (d->seeking) {
        /* after a seek: decoding starts at the first segment start found */
        const uint64_t first = (uint64_t)h.gop_index * G;
        if (K ? h.gop_index % K != 0 : h.gop_index != 0) return ML_OK;
        if (first > d->config.max_frames) return ML_ERR_CORRUPT;
        d->seeking = 0;
        d->damaged = 0;
        d->seg_first_frame = (uint32_t)first;
        d->next_gop = h.gop_index;
        d->frames_total = (uint32_t)first;
    } else if (d->damaged) {
        /* resilient mode, after a damage: go on at the expected GOP if nothing was
         * lost, else at the next segment's first GOP; skip the GOPs in between */
        if (h.gop_index == d->next_gop) {
            report_damage(d, frames_delivered(d), 0, d->reader.chunk_offset);
        } else if (K && h.gop_index > d->next_gop && h.gop_index % K == 0) {
            const uint64_t first = (uint64_t)h.gop_index * G;
            const uint32_t from = frames_delivered(d);
            if (first > d->config.max_frames || first < from) return ML_ERR_CORRUPT;
            report_damage(d, from, (uint32_t)first - from, d->reader.chunk_offset);
            d->seg_first_frame = (uint32_t)first;
            d->seg_pulled = d->seg_gop = d->seg_len = 0;
            d->seg_closed = d->seg_closed_early = 0;
            transform_reset(d);
            d->next_gop = h.gop_index;
            d->frames_total = (uint32_t)first;
        } else {
            return ML_OK;
        }
    }
    if (h.gop_index != d->next_gop) return ML_ERR_CORRUPT;
    last = (h.flags & ML_GOP_LAST_OF_SEGMENT) != 0;
    /* the low band from the previous GOP: version 3, never in a segment's first GOP */
    if ((h.flags & ML_GOP_LF_TEMPORAL_ALL) && d->info.format_version < 3) return ML_ERR_CORRUPT;
    if (h.frame_count < 1 || h.frame_count > G || (!last && h.frame_count != G)) return ML_ERR_CORRUPT;
    /* the work rule, before anything is allocated or decoded for the GOP */
    if ((uint64_t)h.frame_count * ((uint64_t)d->info.vertex_count + d->info.triangle_count)
        > ((uint64_t)size + ML_CHUNK_OVERHEAD + d->lead_bytes) * ML_WORK_PER_BYTE)
        return ML_ERR_CORRUPT;
    if (d->seg_closed_early) return ML_ERR_CORRUPT;  /* only the stream's last GOP ends a segment early */
    if (d->seg_closed) {
        /* a new segment: the previous one's frames have all been pulled, since push
         * takes no byte while the transform (or a basis segment) can still produce
         * a frame */
        if (d->basis_mode ? frames_pending(d) != 0
                          : d->transform.out.end != d->seg_len || d->seg_pulled != d->seg_len) return ML_ERR_STATE;
        d->seg_first_frame = d->frames_total;
        d->seg_pulled = 0;
        d->seg_gop = 0;
        d->seg_closed = 0;
        d->basis_mode = 0;
        transform_reset(d);
    }
    g = d->seg_gop;
    if (K && g + 1 == K && !last) return ML_ERR_CORRUPT;
    if ((h.flags & ML_GOP_LF_TEMPORAL_ALL) && (g == 0 || !d->have_prev_low)) return ML_ERR_CORRUPT;
    if ((h.flags & ML_GOP_LF_TEMPORAL_ALL) || d->info.format_version >= 3) {
        /* the copy the next GOP may predict from (allocated once, counted as usual) */
        if (!d->prev_low &&
            !(d->prev_low = (int32_t *)ml_alloc_array(&d->allocator, 3 * (size_t)d->info.vertex_count, sizeof(int32_t))))
            return ML_ERR_OUT_OF_MEMORY;
    }
    if ((uint64_t)d->frames_total + h.frame_count > d->config.max_frames) return ML_ERR_LIMIT;
    if (!predict_plan(d)) return ML_ERR_OUT_OF_MEMORY;
    if (last) seg_len = g * G + h.frame_count;
    ml_gop_layout_of(N, g, seg_len, &lay);
    if (N > 0 && !d->gop_scratch &&
        !(d->gop_scratch = (int32_t *)ml_alloc_array(&d->allocator, 3 * (size_t)d->info.vertex_count, sizeof(int32_t))))
        return ML_ERR_OUT_OF_MEMORY;
    mark_slots(d, &mark);
    if (!ml_lift_inv_reserve_low(&d->transform)) return forget_slots(d, &mark, slot_failure(d));
    fr.low = ml_lift_inv_low_slot(&d->transform);
    if (!fr.low) return forget_slots(d, &mark, slot_failure(d));
    /* the high bands go to the held frames (stage_high), not to slots */
    sink.put = stage_high;
    sink.user = d;
    sink.scratch = d->gop_scratch;
    d->staged_count = 0;
    s = ml_gop_decode_to(p + data_offset, size - data_offset, &h, &lay, &fr, d->info.vertex_count,
                         d->have_adj ? &d->adj : NULL, g > 0 && d->have_prev_low ? d->prev_low : NULL, &sink);
    if (s == ML_OK && !ml_lift_inv_defer_high(&d->transform, lay.high_count)) s = slot_failure(d);
    unstage(d, s == ML_OK);
    if (s != ML_OK) return forget_slots(d, &mark, s);
    if (d->prev_low) {
        memcpy(d->prev_low, fr.low, 3 * (size_t)d->info.vertex_count * sizeof(int32_t));
        d->have_prev_low = !last;
    }
    if (last) ml_lift_inv_end(&d->transform, seg_len);
    d->frames_total += h.frame_count;
    d->next_gop++;
    d->seg_gop++;
    if (last) {
        d->seg_closed = 1;
        d->seg_len = seg_len;
        d->seg_closed_early = K == 0 || g + 1 < K;
    }
    return ML_OK;
}

/* ml_bseg_decode_rows' receiver for a 16-bit form segment: the plan's pairs, in the
 * input's vertex order when the stream has a permutation (from, with V values of
 * scratch in tmp), so that the segment's frames come out of the reconstruction in
 * that order: one gather per coefficient row instead of one per frame. */
typedef struct pairs_fill { uint32_t *cp, k, V; const uint32_t *from; int32_t *tmp; } pairs_fill;

static void gather_row(const uint32_t *from, uint32_t V, const int32_t *row, int32_t *out)
{
    uint32_t v;
    for (v = 0; v < V; v++) out[v] = row[from[v]];
}

static int put_pairs_row(void *user, uint32_t j, const int32_t *row)
{
    const pairs_fill *f = (const pairs_fill *)user;
    if (f->from) {
        gather_row(f->from, f->V, row, f->tmp);
        row = f->tmp;
    }
    ml_form16_pairs_put(f->cp, f->k, f->V, j, row);
    return 1;
}

/* The k coefficient rows of a form-0 segment (k x V) into the input's vertex order,
 * as put_pairs_row does for the 16-bit form. Returns 0 when out of memory. */
static int rows_to_input_order(ml_decoder *d, int32_t *coef, uint32_t k)
{
    const uint32_t V = d->info.vertex_count;
    int32_t *tmp = (int32_t *)ml_alloc_array(&d->allocator, V, sizeof(int32_t));
    uint32_t j;
    if (!tmp) return 0;
    for (j = 0; j < k; j++) {
        gather_row(d->from_coded, V, coef + (size_t)j * V, tmp);
        memcpy(coef + (size_t)j * V, tmp, (size_t)V * sizeof(int32_t));
    }
    ml_free(&d->allocator, tmp);
    return 1;
}

/* The segment's basis and coefficients decoded into d->cur (its plan built), or
 * nothing kept. */
static ml_status decode_segment(ml_decoder *d, const uint8_t *p, uint32_t size, const ml_bseg_fixed *fp)
{
    const ml_bseg_fixed f = *fp;
    ml_basis basis;
    int32_t *coef;
    ml_status s;
    if (f.form) {
        /* the 16-bit form: each coefficient row straight into the plan's pairs (the
         * k x V int32 coefficients, twice the pairs' size, are never held) */
        pairs_fill fill;
        ml_bseg_rows rows;
        fill.cp = ml_form16_pairs_alloc(&d->allocator, f.count, d->info.vertex_count);
        fill.k = f.count;
        fill.V = d->info.vertex_count;
        fill.from = d->from_coded;
        fill.tmp = d->from_coded ? (int32_t *)ml_alloc_array(&d->allocator, d->info.vertex_count, sizeof(int32_t)) : NULL;
        if (!fill.cp || (d->from_coded && !fill.tmp)) {
            ml_free(&d->allocator, fill.cp);
            ml_free(&d->allocator, fill.tmp);
            return ML_ERR_OUT_OF_MEMORY;
        }
        rows.put = put_pairs_row;
        rows.user = &fill;
        s = ml_bseg_decode_rows(&d->allocator, p, size, &f, d->info.vertex_count, &d->adj, &basis, &rows);
        ml_free(&d->allocator, fill.tmp);
        if (s != ML_OK) {
            ml_free(&d->allocator, fill.cp);
            return s;
        }
        d->cur.basis = basis;
        d->cur.bcoef = NULL;
        if (ml_basis_plan_init_pairs(&d->cur.plan, &d->allocator, &d->cur.basis, fill.cp, d->info.vertex_count) != ML_OK) {
            ml_basis_free(&d->cur.basis, &d->allocator);
            return ML_ERR_OUT_OF_MEMORY;
        }
    } else {
        if ((s = ml_bseg_decode(&d->allocator, p, size, &f, d->info.vertex_count, &d->adj, &basis, &coef)) != ML_OK)
            return s;
        if (d->from_coded && !rows_to_input_order(d, coef, f.count)) {
            ml_basis_free(&basis, &d->allocator);
            ml_free(&d->allocator, coef);
            return ML_ERR_OUT_OF_MEMORY;
        }
        d->cur.basis = basis;
        d->cur.bcoef = coef;
        if (ml_basis_plan_init(&d->cur.plan, &d->allocator, &d->cur.basis, d->cur.bcoef, d->info.vertex_count,
                               d->info.vertex_count) != ML_OK) {
            ml_basis_free(&d->cur.basis, &d->allocator);
            ml_free(&d->allocator, d->cur.bcoef);
            d->cur.bcoef = NULL;
            return ML_ERR_OUT_OF_MEMORY;
        }
    }
    return ML_OK;
}

/* A basis segment (spec section 14): decoded whole, then its frames are pulled. */
static ml_status on_bseg(ml_decoder *d, const uint8_t *p, uint32_t size)
{
    const uint64_t V = d->info.vertex_count, T = d->info.triangle_count;
    ml_bseg_fixed f;
    ml_status s;
    if (d->info.format_version < 3) return ML_ERR_UNSUPPORTED;   /* unknown to versions 1 and 2 */
    if (!d->have_conn || !(d->info.mode == ML_MODE_BASIS || d->mixed)) return ML_ERR_CORRUPT;
    retire_basis(d);
    if ((s = ml_bseg_parse_fixed(p, size, d->info.format_version, &f)) != ML_OK) return s;
    if (d->mixed && (d->seeking || d->damaged)) {
        /* a segment start: resume at the first one found (seek), or at the first
         * one not before what is expected (resilient, spec section 14.6) */
        const uint32_t from = frames_delivered(d);
        if (!d->seeking) {
            if (f.gop_index < d->next_gop || f.first_frame < from) return ML_OK;
            report_damage(d, from, f.first_frame - from, d->reader.chunk_offset);
        }
        d->damaged = 0;
        mixed_restart(d, f.gop_index, f.first_frame);
    } else if (d->seeking || d->damaged) {
        /* every BSEG starts a segment: resume at the first one found (seek), or at
         * the first one not before what is expected (resilient) */
        const uint32_t from = frames_delivered(d);
        if (d->seeking) {
            d->seeking = 0;
            d->damaged = 0;
        } else {
            if (f.gop_index < d->next_gop || f.first_frame < from) return ML_OK;
            report_damage(d, from, f.first_frame - from, d->reader.chunk_offset);
        }
        d->next_gop = f.gop_index;
        d->frames_total = f.first_frame;
        d->seg_first_frame = f.first_frame;
        d->seg_pulled = 0;
        drop_basis(d);
    }
    if (f.gop_index != d->next_gop || f.first_frame != d->frames_total) return ML_ERR_CORRUPT;
    /* mixed mode: a basis segment never interrupts a lifting one, nor follows the
     * stream's last (short) one */
    if (d->mixed && (lifting_open(d) || d->seg_closed_early)) return ML_ERR_CORRUPT;
    /* the work rule, before anything is allocated or decoded for the segment */
    if ((uint64_t)f.frames * (V + T) + (uint64_t)f.count * f.frames * V
        > ((uint64_t)size + ML_CHUNK_OVERHEAD + d->lead_bytes) * ML_WORK_PER_BYTE)
        return ML_ERR_CORRUPT;
    if ((uint64_t)d->frames_total + f.frames > d->config.max_frames) return ML_ERR_LIMIT;
    /* the previous segment's frames have all been pulled: push takes no byte while
     * one is pending */
    if (frames_pending(d) != 0) return ML_ERR_STATE;
    drop_basis(d);
    if (!predict_plan(d)) return ML_ERR_OUT_OF_MEMORY;
    /* the older segments kept for ml_decoder_seek_frame give way when the memory
     * this one needs is not there without them */
    if ((s = decode_segment(d, p, size, &f)) == ML_ERR_OUT_OF_MEMORY && d->n_older > 0) {
        drop_held(d);
        d->meter.hit = 0;
        s = decode_segment(d, p, size, &f);
    }
    if (s != ML_OK) return s;
    if (d->mixed) {
        /* the lifting segment before it ended with all its frames pulled */
        d->basis_mode = 1;
        d->seg_gop = 0;
    }
    d->have_basis = 1;
    d->cur.frames = f.frames;
    d->cur.first = d->frames_total;
    d->bframe_t = f.frames;
    d->bframe_n = 0;
    d->bframe_one = 0;
    d->seg_first_frame = d->frames_total;
    d->seg_pulled = 0;
    d->frames_total += f.frames;
    d->next_gop++;
    d->seg_closed = 1;
    return ML_OK;
}

static ml_status on_tail(ml_decoder *d, const uint8_t *p, uint32_t size)
{
    if (!d->have_conn || size != 8) return ML_ERR_CORRUPT;
    if (d->seeking) {
        /* a seek past the last segment start: nothing more to decode */
        const uint32_t frames = ml_get_u32(p);
        if (frames > d->config.max_frames || (d->info.frame_count && d->info.frame_count != frames))
            return ML_ERR_CORRUPT;
        d->seeking = 0;
        d->damaged = 0;
        d->seg_first_frame = d->frames_total = frames;
        d->next_gop = ml_get_u32(p + 4);
        d->have_tail = 1;
        return ML_OK;
    }
    if (d->damaged) {
        /* resilient mode: the end chunk says how many frames there were */
        const uint32_t frames = ml_get_u32(p), gops = ml_get_u32(p + 4), from = frames_delivered(d);
        if (frames < from || gops < d->next_gop || frames > d->config.max_frames ||
            (d->info.frame_count && d->info.frame_count != frames)) return ML_ERR_CORRUPT;
        report_damage(d, from, frames - from, d->reader.chunk_offset);
        d->frames_total = frames;
        d->next_gop = gops;
        d->have_tail = 1;
        return ML_OK;
    }
    if (ml_get_u32(p) != d->frames_total || ml_get_u32(p + 4) != d->next_gop) return ML_ERR_CORRUPT;
    if (d->next_gop > 0 && !d->seg_closed) return ML_ERR_CORRUPT;
    if (d->info.frame_count && d->info.frame_count != d->frames_total) return ML_ERR_CORRUPT;
    d->have_tail = 1;
    return ML_OK;
}

static ml_status dispatch_chunk(ml_decoder *d)
{
    const char *t = d->reader.type;
    const uint8_t *p = d->reader.payload.data;
    const uint32_t n = d->reader.length;
    ml_status s;
    if (!d->have_header && memcmp(t, "HEAD", 4) != 0) return ML_ERR_CORRUPT;
    if (memcmp(t, "HEAD", 4) == 0) {
        if ((s = on_head(d, p, n)) != ML_OK) return s;
        return d->info.frame_count > d->config.max_frames ? ML_ERR_LIMIT : ML_OK;
    }
    if (memcmp(t, "CONN", 4) == 0) return on_conn(d, p, n);
    if (memcmp(t, "GOPD", 4) == 0) return on_gop(d, p, n);
    if (memcmp(t, "BSEG", 4) == 0) return on_bseg(d, p, n);
    if (memcmp(t, "TAIL", 4) == 0) return on_tail(d, p, n);
    if (ml_chunk_is_critical(t)) return ML_ERR_UNSUPPORTED;
    if (d->config.on_ancillary && memcmp(t, ML_FILL_TYPE, 4) != 0 &&
        d->config.on_ancillary(d->config.ancillary_user, t, p, n) != 0) return ML_ERR_ABORTED;
    return ML_OK;
}

static ml_status process_chunk(ml_decoder *d)
{
    ml_status s = dispatch_chunk(d);
    if (ml_chunk_is_critical(d->reader.type)) d->lead_bytes = 0;
    else d->lead_bytes += (uint64_t)d->reader.length + ML_CHUNK_OVERHEAD;
    return memory_status(d, s);
}

static void set_error(ml_decoder *d, ml_status s, uint64_t offset, int in_chunk)
{
    uint32_t i;
    d->error = memory_status(d, s);
    d->error_offset = offset;
    d->error_chunk[0] = 0;
    if (in_chunk) {
        for (i = 0; i < 4; i++) {
            const char c = d->reader.type[i];
            d->error_chunk[i] = (char)(((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9')) ? c : '?');
        }
        d->error_chunk[4] = 0;
    }
}

/* Resilient mode: is this failure damage to skip over? need_scan: the reader lost
 * its place (a garbled chunk), so the next chunk header must be searched for. */
static int is_damage(const ml_decoder *d, ml_status s, int from_reader, int *need_scan)
{
    if (!d->config.resilient || !d->have_conn || d->have_tail) return 0;
    if (from_reader) {
        *need_scan = 1;
        return s == ML_ERR_BAD_CRC || s == ML_ERR_CORRUPT || s == ML_ERR_LIMIT ||
               (s == ML_ERR_OUT_OF_MEMORY && d->meter.hit);
    }
    *need_scan = 0;
    return s == ML_ERR_CORRUPT;
}

/* Records a damage and, for a garbled chunk, starts the search for the next header
 * at the chunk's second byte (its own bytes, then what was held after them). */
static ml_status begin_damage(ml_decoder *d, ml_status s, int need_scan)
{
    if (!d->damaged) {
        memset(&d->damage, 0, sizeof(d->damage));
        d->damage.status = s;
        memcpy(d->damage.chunk_type, d->reader.type, 4);
        d->damage.offset = d->reader.chunk_offset;
        d->damaged = 1;
    }
    d->meter.hit = 0;
    if (need_scan) {
        ml_buffer held;
        ml_buffer_init(&held, &d->allocator);
        if (!ml_chunk_reader_take_failed(&d->reader, &held)) { ml_buffer_free(&held); return ML_ERR_OUT_OF_MEMORY; }
        if (d->resync_pos < d->resync.size)
            ml_buffer_append(&held, d->resync.data + d->resync_pos, d->resync.size - d->resync_pos);
        if (held.failed) { ml_buffer_free(&held); return ML_ERR_OUT_OF_MEMORY; }
        ml_buffer_free(&d->resync);
        d->resync = held;
        d->resync_pos = 0;
        d->resync_offset = d->reader.chunk_offset + 1;
        d->resync_work += held.size;
        d->scanning = 1;
        ml_chunk_reader_restart(&d->reader, d->resync_offset);
    }
    return ML_OK;
}

/* A plausible chunk header to resume at: a GOP chunk, the end chunk, or the padding
 * an encoder may write right before a GOP chunk (it counts toward its work bound). */
static int resync_candidate(const ml_decoder *d, const uint8_t *p)
{
    const uint32_t length = ml_get_u32(p);
    if (memcmp(p + 4, "GOPD", 4) == 0 || memcmp(p + 4, "BSEG", 4) == 0)
        return length > 0 && length <= d->config.max_chunk_bytes;
    if (memcmp(p + 4, ML_FILL_TYPE, 4) == 0) return length <= d->config.max_chunk_bytes;
    return memcmp(p + 4, "TAIL", 4) == 0 && length == 8;
}

/* One step of the search: finds a header in the held bytes (the reader is set to
 * read from there), or moves a piece of input into them. Returns 0 when it needs
 * input it does not have. */
static int resync_scan(ml_decoder *d, const uint8_t *bytes, size_t size, size_t *pos)
{
    while (d->resync_pos + 8 <= d->resync.size) {
        if (resync_candidate(d, d->resync.data + d->resync_pos)) {
            d->scanning = 0;
            ml_chunk_reader_restart(&d->reader, d->resync_offset + d->resync_pos);
            return 1;
        }
        d->resync_pos++;
        d->resync_work++;
    }
    if (*pos >= size) return 0;
    {
        /* keep the last bytes (a header may start there), then add a piece of input */
        const size_t keep = d->resync.size - d->resync_pos;
        size_t take = size - *pos;
        if (take > ML_RESYNC_PIECE) take = ML_RESYNC_PIECE;
        if (keep) memmove(d->resync.data, d->resync.data + d->resync_pos, keep);
        d->resync_offset += d->resync_pos;
        d->resync.size = keep;
        d->resync_pos = 0;
        ml_buffer_append(&d->resync, bytes + *pos, take);
        if (d->resync.failed) return 0;
        *pos += take;
    }
    return 1;
}

/* Moves bytes into the decoder (first those held for resynchronisation, then
 * bytes[*pos..size)) until a frame is ready, an error, or the input runs out. */
static void run_input(ml_decoder *d, const uint8_t *bytes, size_t size, size_t *pos)
{
    while (!d->error) {
        const int held = d->resync_pos < d->resync.size;
        const uint8_t *src;
        size_t avail, used;
        int done, need_scan = 0;
        ml_status s;
        if (produce(d) != ML_OK || frames_pending(d) > 0) break;
        if (!held && *pos >= size) break;
        if (d->have_tail) {
            set_error(d, ML_ERR_TRAILING_DATA, held ? d->resync_offset + d->resync_pos : d->reader.offset, 0);
            break;
        }
        if (d->resync_work > ML_RESYNC_WORK_PER_BYTE * (d->input_bytes + 65536)) {
            /* a hostile stream of nested false headers */
            set_error(d, ML_ERR_CORRUPT, d->resync_offset + d->resync_pos, 0);
            break;
        }
        if (d->scanning) {
            const size_t before = *pos;
            const int more = resync_scan(d, bytes, size, pos);
            d->input_bytes += *pos - before;
            if (d->resync.failed) { set_error(d, ML_ERR_OUT_OF_MEMORY, d->resync_offset, 0); break; }
            if (!more) break;
            continue;
        }
        if (held) { src = d->resync.data + d->resync_pos; avail = d->resync.size - d->resync_pos; }
        else { src = bytes + *pos; avail = size - *pos; }
        s = ml_chunk_reader_feed(&d->reader, src, avail, &used, &done);
        if (held) {
            d->resync_pos += used;
            d->resync_work += used;
            if (d->resync_pos == d->resync.size) {
                ml_buffer_free(&d->resync);
                ml_buffer_init(&d->resync, &d->allocator);
                d->resync_pos = 0;
            }
        } else {
            *pos += used;
            d->input_bytes += used;
        }
        if (s != ML_OK) {
            if (s != ML_ERR_BAD_SIGNATURE && is_damage(d, s, 1, &need_scan)) {
                if ((s = begin_damage(d, s, need_scan)) == ML_OK) continue;
            }
            set_error(d, s, s == ML_ERR_BAD_SIGNATURE ? 0 : d->reader.chunk_offset, s != ML_ERR_BAD_SIGNATURE);
            break;
        }
        if (!done) continue;
        if (d->config.on_chunk)
            d->config.on_chunk(d->config.chunk_user, d->reader.type, d->reader.chunk_offset, d->reader.length);
        s = process_chunk(d);
        if (s != ML_OK) {
            if (is_damage(d, s, 0, &need_scan) && (s = begin_damage(d, s, 0)) == ML_OK) continue;
            set_error(d, s, d->reader.chunk_offset, 1);
            break;
        }
    }
}

/* Bytes held for resynchronisation that can still be decoded (a search needs 8). */
static int input_held(const ml_decoder *d)
{
    const size_t left = d->resync.size - d->resync_pos;
    return d->scanning ? left >= 8 : left > 0;
}

/* After finish, once every held byte was used: the verdict on the input. */
static void conclude(ml_decoder *d)
{
    size_t none = 0;
    if (d->error || d->have_tail) return;
    if (input_held(d)) {
        run_input(d, NULL, 0, &none);
        if (d->error || d->have_tail || input_held(d)) return;
    }
    /* resilient: input that ends inside a chunk may be a damaged length field that
     * swallowed the rest of the stream: search its bytes for a header too */
    if (d->config.resilient && d->have_conn && !d->scanning &&
        (d->reader.state == ML_CHUNK_PAYLOAD || d->reader.state == ML_CHUNK_CRC)) {
        if (begin_damage(d, ML_ERR_TRUNCATED, 1) != ML_OK) {
            set_error(d, ML_ERR_OUT_OF_MEMORY, d->reader.offset, 0);
            return;
        }
        run_input(d, NULL, 0, &none);
        if (d->error || d->have_tail || input_held(d)) return;
    }
    if (d->damaged) {
        const uint32_t from = frames_delivered(d);
        const uint32_t count = d->info.frame_count > from ? d->info.frame_count - from : 0;
        report_damage(d, from, count, d->reader.offset);
    }
    set_error(d, ML_ERR_TRUNCATED,
              ml_chunk_reader_at_boundary(&d->reader) || d->scanning ? d->reader.offset : d->reader.chunk_offset,
              !ml_chunk_reader_at_boundary(&d->reader) && !d->scanning && d->reader.state != ML_CHUNK_SIGNATURE &&
                  (d->reader.state != ML_CHUNK_HEADER));
}

ml_status ml_decoder_push(ml_decoder *d, const void *data, size_t size, size_t *consumed)
{
    size_t pos = 0;
    if (consumed) *consumed = 0;
    if (!d || !consumed || (size && !data)) return ML_ERR_INVALID_ARGUMENT;
    if (d->error) return d->error;
    if (d->finished) return ML_ERR_STATE;
    run_input(d, (const uint8_t *)data, size, &pos);
    *consumed = pos;
    return d->error;
}

ml_status ml_decoder_get_info(const ml_decoder *d, ml_stream_info *info)
{
    if (!d || !info) return ML_ERR_INVALID_ARGUMENT;
    if (!d->have_header) return ML_NEED_INPUT;
    *info = d->info;
    return ML_OK;
}

ml_status ml_decoder_get_triangles(const ml_decoder *d, const uint32_t **triangles, uint32_t *count)
{
    if (!d || !triangles || !count) return ML_ERR_INVALID_ARGUMENT;
    if (!d->have_conn) return ML_NEED_INPUT;
    *triangles = d->triangles;
    *count = d->info.triangle_count;
    return ML_OK;
}

ml_status ml_decoder_get_connectivity(const ml_decoder *d, ml_conn_info *info)
{
    if (!d || !info) return ML_ERR_INVALID_ARGUMENT;
    if (!d->have_conn) return ML_NEED_INPUT;
    *info = d->conn;
    return ML_OK;
}

/* Hands out the next queued frame's integers, or says why there is none. */
static ml_status next_frame(ml_decoder *d, const int32_t **frame, uint32_t *index)
{
    produce(d);
    if (frames_pending(d) == 0 && input_held(d)) {
        /* input held for resynchronisation is decoded as frames are taken */
        size_t none = 0;
        run_input(d, NULL, 0, &none);
    }
    if (d->finished && frames_pending(d) == 0) conclude(d);
    if (frames_pending(d) > 0) {
        *frame = d->basis_mode ? basis_frame(d) : ml_frame_ring_at(&d->transform.out, d->seg_pulled);
        if (index) *index = d->seg_first_frame + d->seg_pulled;
        return ML_OK;
    }
    if (d->error) return d->error;
    if (d->have_tail) return ML_END;
    return ML_NEED_INPUT;
}

/* Whether next_frame's frame has its vertices in the coded order, to be put back in
 * the input's: a lifting frame of a stream with a permutation. A basis segment's
 * coefficient rows were put in the input's order as they were decoded, so its
 * frames already are. */
static int frame_in_coded_order(const ml_decoder *d) { return d->from_coded && !d->basis_mode; }

static void frame_taken(ml_decoder *d)
{
    d->seg_pulled++;
    /* a basis segment stays after its last frame, for ml_decoder_seek_frame, until
     * the next segment's chunk comes (retire_basis): what it holds was held while
     * its frames were pulled */
    if (d->basis_mode) {
        /* replaying: the next segment's frames follow when it is held too; else the
         * latest decoded is current again, all its frames taken, so that the input
         * goes on from it (and frames_delivered counts from its end) */
        if (d->have_basis && d->seg_pulled == d->cur.frames && d->n_older > 0) {
            const uint32_t i = older_holding(d, (uint64_t)d->cur.first + d->cur.frames), last = latest_older(d);
            if (i < d->n_older) hold_as_current(d, i, 0);
            else if (d->older[last].first > d->cur.first) hold_as_current(d, last, d->older[last].frames);
        }
        return;
    }
    ml_frame_ring_drop_below(&d->transform.out, d->seg_pulled);
}

ml_status ml_decoder_pull_frame(ml_decoder *d, float *xyz, uint32_t *frame_index)
{
    const int32_t *f;
    ml_status s;
    if (!d || !xyz) return ML_ERR_INVALID_ARGUMENT;
    if ((s = next_frame(d, &f, frame_index)) != ML_OK) return s;
    if (frame_in_coded_order(d)) {
        /* back to the input vertex order */
        ml_grid_dequantize_gathered(&d->grid, f, d->info.vertex_count, d->from_coded, xyz);
    } else {
        ml_grid_dequantize(&d->grid, f, d->info.vertex_count, xyz);
    }
    frame_taken(d);
    return ML_OK;
}

ml_status ml_decoder_pull_frame_grid(ml_decoder *d, int32_t *xyz, uint32_t *frame_index)
{
    const int32_t *f;
    ml_status s;
    if (!d || !xyz) return ML_ERR_INVALID_ARGUMENT;
    if ((s = next_frame(d, &f, frame_index)) != ML_OK) return s;
    if (frame_in_coded_order(d)) {
        uint32_t v;
        for (v = 0; v < d->info.vertex_count; v++)
            memcpy(xyz + 3 * (size_t)v, f + 3 * (size_t)d->from_coded[v], 3 * sizeof(int32_t));
    } else {
        memcpy(xyz, f, 3 * (size_t)d->info.vertex_count * sizeof(int32_t));
    }
    frame_taken(d);
    return ML_OK;
}

ml_status ml_decoder_finish(ml_decoder *d)
{
    if (!d) return ML_ERR_INVALID_ARGUMENT;
    d->finished = 1;
    conclude(d);
    return d->error;
}

uint64_t ml_decoder_error_offset(const ml_decoder *d)
{
    return d ? d->error_offset : 0;
}

const char *ml_decoder_error_chunk(const ml_decoder *d)
{
    return d && d->error ? d->error_chunk : "";
}

uint32_t ml_decoder_frames_lost(const ml_decoder *d) { return d ? d->frames_lost : 0; }

ml_status ml_decoder_seek_frame(ml_decoder *d, uint64_t frame_index)
{
    if (!d) return ML_ERR_INVALID_ARGUMENT;
    /* the held segment's frames: its basis and coefficients are decoded, and any
     * frame of it is a reconstruction away */
    if (!d->basis_mode || d->seeking) return ML_ERR_STATE;
    if (!d->have_basis || frame_index < d->cur.first || frame_index - d->cur.first >= d->cur.frames) {
        const uint32_t i = older_holding(d, frame_index);
        if (i == d->n_older) return ML_ERR_STATE;
        hold_as_current(d, i, (uint32_t)(frame_index - d->older[i].first));
        d->bframe_one = 1;
        return ML_OK;
    }
    d->seg_pulled = (uint32_t)(frame_index - d->cur.first);
    /* a frame outside the batch reconstructed last: that one frame alone */
    d->bframe_one = d->seg_pulled < d->bframe_t || d->seg_pulled - d->bframe_t >= d->bframe_n;
    return ML_OK;
}

ml_status ml_decoder_held_frames(const ml_decoder *d, uint64_t *first_frame, uint32_t *frame_count)
{
    const held_seg *at;
    uint64_t lo, hi;
    uint32_t i;
    if (!d || !first_frame || !frame_count) return ML_ERR_INVALID_ARGUMENT;
    if (!d->basis_mode || d->seeking || (!d->have_basis && d->n_older == 0)) return ML_ERR_STATE;
    /* the run of held segments, each starting where the one before ends, around the
     * current one (or the latest older one) */
    at = d->have_basis ? &d->cur : &d->older[latest_older(d)];
    lo = at->first;
    hi = lo + at->frames;
    for (;;) {
        int grew = 0;
        for (i = 0; i < d->n_older; i++) {
            const held_seg *g = &d->older[i];
            if ((uint64_t)g->first + g->frames == lo) { lo = g->first; grew = 1; }
            else if (g->first == hi) { hi += g->frames; grew = 1; }
        }
        if (!grew) break;
    }
    *first_frame = lo;
    *frame_count = (uint32_t)(hi - lo);
    return ML_OK;
}

ml_status ml_decoder_seek(ml_decoder *d, uint64_t offset)
{
    if (!d) return ML_ERR_INVALID_ARGUMENT;
    if (!d->have_conn) return ML_ERR_STATE;
    /* what came from the old position is forgotten; the header and the mesh stay */
    d->error = ML_OK;
    d->error_offset = 0;
    d->error_chunk[0] = 0;
    d->finished = 0;
    d->have_tail = 0;
    d->damaged = 0;
    d->seeking = 1;
    d->meter.hit = 0;
    transform_reset(d);
    drop_held(d);
    d->seg_pulled = d->seg_gop = d->seg_len = 0;
    d->seg_closed = d->seg_closed_early = 0;
    d->lead_bytes = 0;
    ml_buffer_free(&d->resync);
    ml_buffer_init(&d->resync, &d->allocator);
    d->resync_pos = 0;
    d->resync_offset = offset;
    d->scanning = 1;
    ml_chunk_reader_restart(&d->reader, offset);
    return ML_OK;
}
uint32_t ml_decoder_damage_count(const ml_decoder *d) { return d ? d->damage_count : 0; }
uint64_t ml_decoder_peak_memory(const ml_decoder *d) { return d ? d->meter.peak : 0; }

int ml_decoder_uses_mesh(const ml_decoder *d) { return d && d->have_conn && d->mesh; }

ml_status ml_decoder_get_conn_name(const ml_decoder *d, ml_conn_name *name)
{
    if (!d || !name) return ML_ERR_INVALID_ARGUMENT;
    if (!d->have_conn_name) return ML_NEED_INPUT;
    *name = d->conn_name;
    return ML_OK;
}

ml_status ml_decoder_give_mesh(ml_decoder *d, ml_mesh *m)
{
    if (!d->have_conn || d->mesh || d->next_gop > 0 || d->have_basis || d->adj.plan) return ML_ERR_STATE;
    /* the undo's layout, made now (its scratch is each decoder's own) */
    if (d->have_adj) {
        if (!ml_predict_plan_build(&m->layout, &d->adj, &d->allocator)) return ML_ERR_OUT_OF_MEMORY;
        ml_predict_plan_free_scratch(&m->layout, &d->allocator);
    }
    m->meter = d->meter;
    m->meter.limit = UINT64_MAX;
    m->meter.hit = m->meter.base_failed = 0;
    m->meter.used = ml_mem_meter_block_bytes(d->triangles) + ml_mem_meter_block_bytes(d->from_coded) +
                    ml_mem_meter_block_bytes(d->adj.start) + ml_mem_meter_block_bytes(d->adj.earlier) +
                    ml_mem_meter_block_bytes(m->layout.slot) + ml_mem_meter_block_bytes(m->layout.kind);
    m->meter.peak = m->meter.used;
    m->conn_rules = ml_conn_rules(d->info.format_version, d->head_flags, m->conn, m->conn_size);
    m->conn_hash = d->conn_name.hash;   /* of the payload it read: m->conn's bytes */
    m->vertex_count = d->info.vertex_count;
    m->triangle_count = d->info.triangle_count;
    m->head_flags = d->head_flags;
    m->triangles = d->triangles;
    m->from_coded = d->from_coded;
    m->adj = d->adj;
    m->have_adj = d->have_adj;
    m->conn_info = d->conn;
    d->triangles = NULL;
    d->from_coded = NULL;
    memset(&d->adj, 0, sizeof(d->adj));
    d->have_adj = 0;
    d->have_conn = 0;
    return ML_OK;
}
