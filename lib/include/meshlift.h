/*
 * meshlift — compression of animated triangle meshes with fixed connectivity.
 *
 * One public header. Every symbol is prefixed ml_ / ML_. The library is C99 and
 * depends on libc, libm and zlib only; it has no global mutable state and does no
 * I/O of its own: bytes leave the encoder through a callback and enter the decoder
 * through ml_decoder_push(). Distinct handles may be used from different threads at
 * the same time; one handle must not be used by two threads at once.
 *
 * Streaming model
 *   encoder: create with the topology -> push frames one at a time -> finish.
 *            Each chunk is written through the callback as soon as it is complete.
 *   decoder: push bytes in pieces of any size -> pull frames as they become
 *            reconstructible -> finish (declares the end of input).
 *
 * The bitstream is specified in spec/format.md.
 */
#ifndef MESHLIFT_H
#define MESHLIFT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ML_VERSION_MAJOR 0
#define ML_VERSION_MINOR 1
#define ML_VERSION_PATCH 0
/* Packed as major*10000 + minor*100 + patch. */
#define ML_VERSION_NUMBER (ML_VERSION_MAJOR * 10000 + ML_VERSION_MINOR * 100 + ML_VERSION_PATCH)

/* The newest bitstream format version this library reads and writes (every older
 * version still decodes). 2: spatial prediction of every subband; 3: the basis mode
 * (both modes are written as version 3; a version 3 lifting stream may predict a
 * GOP's low band from the previous GOP's); 4: CONN's permutation model (the lifting
 * and basis modes are written as version 4); 5: the mixed mode (written as
 * version 5); 6: the basis segments' 16-bit form; 7: the permutation part's vertex
 * lists (every stream that keeps the input order is written as version 7); 8: the
 * vertices' order kept without the triangles' (ML_REORDER_TRIANGLES, HEAD flag
 * bit 1; only those streams are written as version 8); 9: CONN method 2, another
 * stream's connectivity named (ml_encoder_config.mesh; only those streams are
 * written as version 9). */
#define ML_FORMAT_VERSION 9

/* ml_encoder_config.reorder: what the decoder gives back in the input's order. */
#define ML_REORDER_NONE 0       /* vertices and triangles as given */
#define ML_REORDER_ALL 1        /* both in the connectivity coder's traversal order */
#define ML_REORDER_TRIANGLES 2  /* vertices as given, triangles in the coder's order */

/* Returns ML_VERSION_NUMBER of the library actually linked. */
unsigned ml_version(void);
/* Returns the library version as a static string "major.minor.patch". */
const char *ml_version_string(void);

/* Status codes. 0 is success, positive values are non-error conditions, negative
 * values are errors. The numbers are stable across versions: new codes are only
 * ever added. */
typedef enum ml_status {
    ML_OK = 0,
    ML_NEED_INPUT = 1,   /* decoder: no frame can be produced until more bytes are pushed */
    ML_END = 2,          /* decoder: the stream ended normally and every frame was pulled */

    ML_ERR_INVALID_ARGUMENT = -1, /* a NULL pointer, a value out of range, a bad config */
    ML_ERR_OUT_OF_MEMORY = -2,    /* the allocator returned NULL */
    ML_ERR_WRITE = -3,            /* the encoder's write callback reported failure */
    ML_ERR_STATE = -4,            /* call not allowed now (push after finish, ...) */
    ML_ERR_BAD_SIGNATURE = -5,    /* the stream does not start with the meshlift signature */
    ML_ERR_BAD_CRC = -6,          /* a chunk's CRC-32 does not match its contents */
    ML_ERR_UNSUPPORTED = -7,      /* unknown critical chunk, newer format version, unknown method */
    ML_ERR_CORRUPT = -8,          /* a field violates the specification */
    ML_ERR_TRUNCATED = -9,        /* input ended inside a chunk or before the end chunk */
    ML_ERR_LIMIT = -10,           /* the stream exceeds a limit of the decoder config */
    ML_ERR_RANGE = -11,           /* encoder: a coordinate is NaN/infinite or too far off the grid */
    ML_ERR_TRAILING_DATA = -12,   /* bytes follow the end chunk */
    ML_ERR_ABORTED = -13,         /* decoder: the on_ancillary callback asked to stop */
    ML_ERR_NEED_MESH = -14        /* decoder: the stream's connectivity is another stream's
                                   * (CONN method 2) and no mesh of that stream was given
                                   * (ml_decoder_config.mesh), or another mesh */
} ml_status;

/* Returns a static, human-readable description of a status. Never NULL. */
const char *ml_status_string(ml_status status);

/* Allocator hooks. alloc returns NULL on failure; free accepts NULL. Both receive the
 * user pointer given here. Leave both NULL for malloc/free. */
typedef struct ml_allocator {
    void *(*alloc)(void *user, size_t size);
    void (*free)(void *user, void *ptr);
    void *user;
} ml_allocator;

/* Temporal lifting filters [n,m] of Payan & Antonini (prediction length n, update
 * length m), in the integer form of Calderbank, Daubechies, Sweldens & Yeo. */
typedef enum ml_filter {
    ML_FILTER_2_0 = 0,
    ML_FILTER_2_2 = 1,
    ML_FILTER_4_2 = 2,
    ML_FILTER_6_2 = 3
} ml_filter;

#define ML_MAX_LEVELS 8
#define ML_MAX_SEGMENT_GOPS (1u << 24)
#define ML_MIN_GRID_BITS 4
#define ML_MAX_GRID_BITS 20

/* ---------------------------------------------------------------- encoder */

/* What the encoder aims for; the bit allocation chooses every subband's quantizer
 * step to meet it with the least rate (or the least error for a rate). */
typedef enum ml_target {
    ML_TARGET_QUALITY = 0,  /* the `quality` field: a fixed rate-distortion slope */
    ML_TARGET_RATE = 1,     /* target_value bits per vertex per frame, every byte of the
                             * stream counted (the fixed chunks are shared over
                             * frame_count frames, or the first segment if unknown) */
    ML_TARGET_KG_ERROR = 2, /* target_value percent KG error (Karni & Gotsman) over the
                             * stream. Streaming keeps one rate-distortion slope across
                             * the stream (estimated from the GOPs so far, settling as
                             * they arrive), corrected by the real error of the frames
                             * already reconstructed, so quality is even over time */
    ML_TARGET_RMSE = 3,     /* target_value RMSE over the first frame's bounding-box
                             * diagonal; streamed as ML_TARGET_KG_ERROR */
    ML_TARGET_LAMBDA = 4,   /* target_value a fixed Lagrange multiplier in squared grid
                             * units per bit (as ml_encoder_analysis_lambda gives) */
    ML_TARGET_PLAN = 5      /* follow `plan` (from ml_encoder_analysis_plan): the second
                             * pass of a two-pass encode */
} ml_target;

/* What the first pass of a two-pass encode found: the two neighbouring slopes whose
 * totals bracket the target, and the budget. The second pass codes each GOP at one
 * of the two slopes, keeping the running total on the budget (time-sharing between
 * two points of the sequence's rate-distortion hull). */
typedef struct ml_rd_plan {
    double lambda_low, lambda_high;  /* lambda_low <= lambda_high */
    double budget;                   /* total bits (rate) or weighted squared error */
    uint32_t frames;                 /* frames the budget covers */
    int by_rate;                     /* 1: budget is bits, 0: weighted squared error */
} ml_rd_plan;

/* How quantizer steps are chosen. */
typedef enum ml_allocation {
    ML_ALLOCATION_RD = 0,   /* Lagrangian allocation over the subbands' rate-distortion curves */
    ML_ALLOCATION_RULE = 1, /* the first version's fixed per-level rule from `quality` (for comparison) */
    ML_ALLOCATION_FIXED = 2 /* the steps in `fixed_steps`, for every GOP (for tools and searches) */
} ml_allocation;

/* How segments are transformed along time (spec/format.md sections 11 and 14). */
typedef enum ml_mode {
    ML_MODE_LIFTING = 0,    /* the integer lifting wavelet: frames leave the encoder a few
                             * GOPs after they arrive (format version 2) */
    ML_MODE_BASIS = 1,      /* a basis learned from each segment's own vertex trajectories
                             * (format version 3): better compression of coordinated
                             * motion; latency one segment (up to 256 frames, the whole
                             * clip when shorter, near-equal parts when frame_count is
                             * known and longer). Lossy only; targets quality, lambda,
                             * KG error, RMSE and rate (one pass: each segment meets its
                             * share once it is complete; two passes: analysis_only, then
                             * ML_TARGET_LAMBDA from ml_encoder_analysis_lambda, one
                             * slope for every segment); no plan, lossless or fixed
                             * allocations */
    ML_MODE_MIXED = 2       /* each segment (segment_gops GOPs, at least 1, of 2^levels frames;
                             * at most 1024 frames) coded both ways at one Lagrange
                             * multiplier and written the way with the lower
                             * distortion + lambda * rate, measured exactly (format
                             * version 5). Segments of 256 frames (segment_gops =
                             * 256 >> levels, what the meshlift tool uses) code cow and
                             * samba in 9% and 19% fewer bits than 128 at a lower
                             * error. Latency one segment, as the basis mode.
                             * Lossy only; targets quality and lambda (one slope), and
                             * KG error, RMSE and rate in one pass: each segment meets
                             * its share, each way coded at what meets it (the basis
                             * way as the basis mode does, the lifting way by a search
                             * on its exact error, or as the lifting mode streams a
                             * rate), and the way that does better at the share is
                             * written (fewer bits at the error, less error at the
                             * rate; a clip of one segment so gets the better single
                             * mode at the target). No analysis, plan, lossless or
                             * fixed allocations */
} ml_mode;

/* The basis mode's longest segment in frames (a clip of up to this many frames is
 * one segment, so one pass already meets a target with one slope). */
#define ML_BASIS_SEGMENT_FRAMES 256

/* Receives encoded bytes. Return 0 on success, nonzero to abort encoding (the
 * encoder call then returns ML_ERR_WRITE). */
typedef int (*ml_write_fn)(void *user, const void *data, size_t size);

/* A stream's decoded connectivity (ml_mesh_create), which decoders of other streams
 * of the same mesh take instead of decoding their own: a game's clips of one
 * character (walk, run, idle), each a stream with the same CONN chunk. */
typedef struct ml_mesh ml_mesh;

typedef struct ml_encoder_config {
    ml_allocator allocator;
    ml_write_fn write;      /* required */
    void *write_user;

    ml_filter filter;       /* default ML_FILTER_4_2 */
    uint32_t levels;        /* 0..ML_MAX_LEVELS, default 4; a GOP is 2^levels frames */
    uint32_t segment_gops;  /* a segment (decodable on its own, for seeking) every K GOPs,
                             * 0..ML_MAX_SEGMENT_GOPS, default 8; 0 = one segment */

    uint32_t grid_bits;     /* ML_MIN_GRID_BITS..ML_MAX_GRID_BITS, default 16: the first
                             * frame's (or the bounds') largest extent spans 2^bits - 2
                             * steps; later frames may leave that box by a wide margin
                             * (any grid coordinate below 2^24 in magnitude) */
    int use_bounds;         /* nonzero: grid from bounds_min/max, else from the first frame */
    float bounds_min[3];
    float bounds_max[3];

    int lossless;           /* nonzero: every quantizer step is 1 (exact on the grid) */
    float quality;          /* 0..100, default 50 (KG error about 0.3% on typical
                             * animation); higher is finer. Ignored when lossless */

    uint32_t fps_num;       /* frame rate as a fraction, default 30/1 */
    uint32_t fps_den;
    uint32_t frame_count;   /* frames the caller will push, written in the header; 0 = unknown */

    ml_target target;       /* default ML_TARGET_QUALITY */
    ml_allocation allocation; /* default ML_ALLOCATION_RD */
    double target_value;    /* for targets other than quality; must be > 0 */
    int analysis_only;      /* nonzero: first pass of a two-pass encode. Nothing is
                             * written (write may be NULL); after finish,
                             * ml_encoder_analysis_lambda gives the one lambda that meets
                             * a target over the whole sequence, for ML_TARGET_LAMBDA.
                             * With a KG or RMSE target set here (the one the plan will
                             * be asked for), the analysis also codes the GOPs as
                             * streaming would and measures their real error, which
                             * corrects the allocation's distortion model in the plan */

    const ml_rd_plan *plan; /* ML_TARGET_PLAN: copied during create */
    const uint32_t *fixed_steps; /* ML_ALLOCATION_FIXED: 3 * (levels + 1) steps, band by band
                             * (low band, then high bands of levels 1..N), x y z each;
                             * read during create only */

    int reorder;            /* ML_REORDER_NONE (0, default): the decoder gives vertices
                             * and triangles back exactly as given to ml_encoder_create
                             * (same indices, same triangle order, same corner order),
                             * at the cost of a permutation coded once in the
                             * connectivity chunk. ML_REORDER_ALL (1): it gives them in
                             * the connectivity coder's traversal order (the same mesh,
                             * renumbered; triangles reordered, corners possibly
                             * rotated; HEAD flag bit 0), and the permutation is not
                             * coded. ML_REORDER_TRIANGLES (2): the vertices as given
                             * (same indices), the triangles in the coder's order (each
                             * one of the input's, same orientation, its first corner
                             * possibly another; HEAD flag bit 1, format version 8):
                             * only the permutation's vertex part is coded, about a
                             * third of it, and the decoder's stream setup skips the
                             * rest (for applications whose triangle order carries no
                             * meaning: per-vertex attributes stay valid, per-triangle
                             * ones and triangle ranges do not). Meshes the valence
                             * coder cannot take keep their order either way. */
    int triangle_list;      /* 0 (default) or 1: code the connectivity as the plain
                             * triangle list (CONN method 0) even when the valence coder
                             * could take the mesh (for comparisons and old-style streams) */

    ml_mode mode;           /* default ML_MODE_LIFTING */
    uint8_t reserved[4];    /* must be zero; room to grow without breaking the ABI */
    /* Optional: a mesh made by ml_mesh_create from another clip of this mesh,
     * encoded with the same reorder and triangle_list settings. The connectivity
     * chunk then only names that clip's (CONN method 2, format version 9: 13
     * bytes instead of the whole connectivity and permutation), and a decoder needs
     * the mesh to decode the stream (ml_decoder_config.mesh; else
     * ML_ERR_NEED_MESH). The encoder codes the connectivity as always and checks it
     * is the mesh's: the first push (or finish) fails with ML_ERR_INVALID_ARGUMENT
     * when it is not. Read when the stream starts; the mesh must live until then. */
    const ml_mesh *mesh;
    uint8_t reserved_end[8]; /* must be zero */
} ml_encoder_config;

typedef struct ml_encoder ml_encoder;

/* Fills *config with the defaults documented on each field. */
void ml_encoder_config_default(ml_encoder_config *config);

/* Creates an encoder for a mesh of vertex_count vertices and triangle_count triangles
 * (triangles: 3*triangle_count vertex indices, each < vertex_count; copied, the caller
 * keeps ownership). No bytes are written until the first frame (or finish).
 * On success *out is the new encoder; on error *out is NULL and nothing leaks.
 * Errors: ML_ERR_INVALID_ARGUMENT (NULL pointers, no write callback, vertex_count 0,
 * an index out of range, a config field out of range), ML_ERR_OUT_OF_MEMORY. */
ml_status ml_encoder_create(const ml_encoder_config *config, uint32_t vertex_count,
                            const uint32_t *triangles, uint32_t triangle_count,
                            ml_encoder **out);

/* Pushes the next frame: xyz holds vertex_count*3 floats (x0 y0 z0 x1 ...), read
 * during the call only. Chunks completed by this frame are written before it returns.
 * Memory does not grow with the number of frames pushed.
 * Errors: ML_ERR_INVALID_ARGUMENT, ML_ERR_RANGE (a NaN or infinite coordinate, or one
 * beyond the grid's headroom; the frame is not consumed), ML_ERR_WRITE,
 * ML_ERR_OUT_OF_MEMORY, ML_ERR_STATE (after finish or after an earlier error). */
ml_status ml_encoder_push_frame(ml_encoder *encoder, const float *xyz);

/* Ends the stream: codes the frames still held, writes the remaining chunks and the
 * end chunk. No call but destroy is allowed afterwards.
 * Errors: ML_ERR_WRITE, ML_ERR_OUT_OF_MEMORY, ML_ERR_STATE, ML_ERR_INVALID_ARGUMENT
 * (frame_count was given and a different number of frames was pushed). */
ml_status ml_encoder_finish(ml_encoder *encoder);

/* After ml_encoder_finish() of an analysis_only encoder: the Lagrange multiplier
 * that meets `target` (ML_TARGET_RATE, ML_TARGET_KG_ERROR or ML_TARGET_RMSE with
 * `value` as in the config) over the whole sequence with one rate-distortion slope,
 * the optimal allocation across GOPs. Errors: ML_ERR_STATE (not an analysed and
 * finished encoder), ML_ERR_INVALID_ARGUMENT. */
ml_status ml_encoder_analysis_lambda(const ml_encoder *encoder, ml_target target, double value,
                                     double *lambda);

/* As ml_encoder_analysis_lambda, but the plan that meets the target closely even
 * where the sequence's totals move in coarse steps with lambda (short or very
 * low-rate sequences): give it to the second pass as ML_TARGET_PLAN. The lifting
 * mode only (ML_ERR_INVALID_ARGUMENT in the basis mode, whose totals are smooth:
 * ml_encoder_analysis_lambda interpolates them). */
ml_status ml_encoder_analysis_plan(const ml_encoder *encoder, ml_target target, double value,
                                   ml_rd_plan *plan);

/* The Lagrange multiplier (squared grid units per bit, as ML_TARGET_LAMBDA takes)
 * that a quality setting stands for with config's filter and levels: the slope at
 * which a low-band coefficient gets the step 2^((100 - quality) / 9). Any finite
 * quality, also beyond 0..100 (above 100: finer than the quality field allows), so
 * that a search over quality can go on through ML_TARGET_LAMBDA (the meshlift
 * tool's mixed-mode targets). allocator of config is used for scratch. Errors:
 * ML_ERR_INVALID_ARGUMENT (NULL pointers, a bad filter or levels, a quality that is
 * not finite), ML_ERR_OUT_OF_MEMORY. */
ml_status ml_encoder_quality_lambda(const ml_encoder_config *config, double quality, double *lambda);

/* Adds an application chunk to the stream: an ancillary chunk (type: four ASCII
 * letters or digits, the first not an upper-case letter; not `fill`) with `size`
 * bytes of payload, copied. Decoders that do not know the type skip it; ours hands
 * it to ml_decoder_config.on_ancillary. Chunks added before the first frame are
 * written right after the connectivity chunk, in the order added, and counted in
 * the stream's rate (ML_TARGET_RATE budgets around them); chunks added later are
 * written at once, between GOP chunks, and not budgeted. In an analysis_only
 * encoder they are only counted. Errors: ML_ERR_INVALID_ARGUMENT (a bad type,
 * size above 2^32 - 17, data NULL with size > 0), ML_ERR_STATE (after finish or an
 * error), ML_ERR_WRITE, ML_ERR_OUT_OF_MEMORY. */
ml_status ml_encoder_add_chunk(ml_encoder *encoder, const char type[4], const void *data, size_t size);

/* Frames pushed so far whose GOP chunk has not been written yet (the encoder's
 * latency at this moment). */
uint32_t ml_encoder_frames_pending(const ml_encoder *encoder);

/* Frees the encoder. Accepts NULL. */
void ml_encoder_destroy(ml_encoder *encoder);

/* The vertex order the encoder gives a mesh: order[v] (vertex_count entries) is the
 * index input vertex v has in a stream encoded with `reorder` = ML_REORDER_ALL, i.e.
 * the connectivity coder's traversal order (the order the geometry is coded in either
 * way); the identity for meshes coded as a triangle list (not an oriented manifold,
 * no triangles, or `triangle_list` set: pass that flag here too). For remapping other
 * per-vertex data to a reordered stream. allocator may be NULL (malloc/free).
 * Errors: ML_ERR_INVALID_ARGUMENT (NULL pointers, vertex_count 0, an index out of
 * range), ML_ERR_OUT_OF_MEMORY. */
ml_status ml_encoder_vertex_order(uint32_t vertex_count, const uint32_t *triangles, uint32_t triangle_count,
                                  int triangle_list, const ml_allocator *allocator, uint32_t *order);

/* ---------------------------------------------------------------- decoder */

/* Called by the decoder for every chunk it has read and verified, in stream order:
 * its 4-character type, the byte offset of the chunk's start in the input, and its
 * payload size. For inspection tools; may be NULL. */
typedef void (*ml_chunk_fn)(void *user, const char type[4], uint64_t offset,
                            uint32_t payload_size);

/* Called with the payload of every verified ancillary chunk the decoder does not
 * interpret itself (application chunks, ml_encoder_add_chunk), in stream order; the
 * payload is valid during the call only. Return 0 to go on, nonzero to stop the
 * stream with ML_ERR_ABORTED. */
typedef int (*ml_ancillary_fn)(void *user, const char type[4], const void *payload,
                               uint32_t payload_size);

/* Resilient decoding (ml_decoder_config.resilient): what was lost to damaged data.
 * Reported once decoding has resumed past the damage (at the next segment, or at the
 * end chunk), or at finish when it never resumed. */
typedef struct ml_damage {
    ml_status status;          /* what was wrong first: ML_ERR_BAD_CRC, ML_ERR_CORRUPT, ... */
    char chunk_type[4];        /* the type field of the first damaged chunk, as read */
    uint64_t offset;           /* byte offset of that chunk's start in the input */
    uint64_t resume_offset;    /* where decoding resumed (the end of input if it did not) */
    uint32_t first_frame;      /* the frames lost: first_frame .. first_frame + frame_count - 1 */
    uint32_t frame_count;      /* 0 when nothing was lost (a damaged application chunk), or
                                * when the number is unknown (no end chunk, frame count
                                * not in the header) */
} ml_damage;

typedef void (*ml_damage_fn)(void *user, const ml_damage *damage);

typedef struct ml_decoder_config {
    ml_allocator allocator;
    ml_chunk_fn on_chunk;      /* optional */
    void *chunk_user;
    /* Limits against hostile streams; a stream beyond one fails with ML_ERR_LIMIT
     * before anything is allocated for it. 0 in a field means the default. The
     * minimum every decoder supports is in spec/format.md, section 13. */
    uint32_t max_vertices;     /* default 1<<22 */
    uint32_t max_triangles;    /* default 1<<23 */
    uint32_t max_chunk_bytes;  /* default 1<<28 */
    uint32_t max_frames;       /* frames of the whole stream (HEAD's frame_count and
                                * the GOPs' sum), default 0xFFFFFFFF */
    uint64_t max_memory_bytes; /* all the decoder holds at once, counted as it asks
                                * its allocator (the decoder itself, the chunk being
                                * read, triangles, the transform window); an
                                * allocation that would pass it fails the stream with
                                * ML_ERR_LIMIT instead. Default 1<<30 (1 GiB) */
    ml_ancillary_fn on_ancillary; /* optional: application chunks' payloads. A nonzero
                                * return fails the stream with ML_ERR_ABORTED */
    void *ancillary_user;
    /* Nonzero: damaged data after the connectivity chunk (a CRC mismatch, a chunk that
     * breaks a rule, a garbled chunk header) does not stop the stream: the decoder
     * delivers every frame it can reconstruct before the damage, skips to the next
     * segment's first GOP chunk (finding it byte by byte if chunk lengths are damaged),
     * reports the frames lost through on_damage, and goes on. Frame indices then jump
     * over the lost frames. Limits, unsupported features and damage to the header or
     * connectivity still stop the stream. Default 0. */
    int resilient;
    ml_damage_fn on_damage;    /* optional: each damage, once its extent is known */
    void *damage_user;
    /* Basis segments kept for ml_decoder_seek_frame: the current one (0 or 1, the
     * default), or up to this many, the latest decoded, so that a player loops or
     * scrubs a clip of several segments without decoding them again. Each costs
     * what its decode held (counted by max_memory_bytes); a lifting segment (mixed
     * mode) or a seek by bytes drops them all. */
    uint32_t held_segments;
    uint8_t reserved[4];       /* must be zero */
    /* Optional: a mesh made by ml_mesh_create. A stream whose HEAD (vertex and
     * triangle counts, flags, a format version with the same connectivity rules:
     * any streams in the input order written by this library, any in the coder's
     * order) and CONN payload are those the mesh was made
     * from takes its connectivity from it: no connectivity decoding (the stream
     * setup: the valence coding, the permutation, the prediction's lists) and none
     * of that memory in this decoder; the frames are the same. Any other stream
     * decodes its own (ml_decoder_uses_mesh tells which). A stream whose CONN only
     * names another stream's connectivity (method 2: encoded with
     * ml_encoder_config.mesh) needs the mesh made from that stream: without it,
     * or with another, the decoder stops at CONN with ML_ERR_NEED_MESH. The mesh
     * must outlive the decoder; it is only read, so decoders on several threads
     * may share one. */
    const ml_mesh *mesh;
} ml_decoder_config;

typedef struct ml_decoder ml_decoder;

/* What the header says; available as soon as the header chunk is in. */
typedef struct ml_stream_info {
    uint32_t format_version;
    uint32_t vertex_count;
    uint32_t triangle_count;
    uint32_t fps_num, fps_den;
    uint32_t frame_count;      /* 0 when the encoder did not know it */
    ml_filter filter;
    uint32_t levels;
    uint32_t segment_gops;
    uint32_t grid_bits;
    float grid_origin[3];      /* position = origin + integer * step (see spec) */
    float grid_step;
    ml_mode mode;              /* HEAD's mode (format version 3; ML_MODE_MIXED from version 5);
                                * ML_MODE_LIFTING before */
} ml_stream_info;

/* Fills *config with the defaults documented on each field. */
void ml_decoder_config_default(ml_decoder_config *config);

/* Creates a decoder. On error *out is NULL.
 * Errors: ML_ERR_INVALID_ARGUMENT (also a vertex or triangle limit too large for
 * this platform's address space), ML_ERR_OUT_OF_MEMORY, ML_ERR_LIMIT
 * (max_memory_bytes below what the decoder's own state needs). */
ml_status ml_decoder_create(const ml_decoder_config *config, ml_decoder **out);

/* Feeds up to size bytes. *consumed receives how many were taken; fewer than size
 * are taken only when decoded frames wait to be pulled (pull them, then push the
 * rest). Feeding the stream in pieces of any size, down to one byte, gives exactly
 * the same frames as feeding it whole.
 * Returns ML_OK, or an error; after an error every later push returns it again. */
ml_status ml_decoder_push(ml_decoder *decoder, const void *data, size_t size, size_t *consumed);

/* Copies the stream information into *info once the header chunk has been read.
 * Returns ML_OK, or ML_NEED_INPUT when the header is not in yet. */
ml_status ml_decoder_get_info(const ml_decoder *decoder, ml_stream_info *info);

/* Points *triangles at the decoded triangle list (3*count indices, owned by the
 * decoder or by the ml_mesh it uses, valid until the decoder is destroyed) once
 * the connectivity chunk has been read: the encoder's input list, or in the
 * coder's order as the stream's ml_conn_info says (traversal_order,
 * triangles_reordered). Returns ML_OK, or ML_NEED_INPUT when it is not in yet. */
ml_status ml_decoder_get_triangles(const ml_decoder *decoder, const uint32_t **triangles,
                                   uint32_t *count);

/* How the connectivity is coded (spec/format.md section 4). */
typedef enum ml_conn_method {
    ML_CONN_METHOD_TRIANGLE_LIST = 0, /* deflated triangle list: the fallback for meshes the
                                       * valence coder cannot take (non-manifold, degenerate
                                       * or repeated triangles, inconsistent orientation) */
    ML_CONN_METHOD_VALENCE = 1,       /* Touma-Gotsman valence coding */
    ML_CONN_METHOD_EXTERNAL = 2       /* another stream's connectivity, by its size and
                                       * hash (encoded with ml_encoder_config.mesh; the
                                       * other fields describe that stream's) */
} ml_conn_method;

typedef struct ml_conn_info {
    ml_conn_method method;
    int traversal_order;        /* nonzero: vertices and triangles come in the coder's
                                 * traversal order (encoded with ML_REORDER_ALL) */
    int has_permutation;        /* nonzero: the chunk codes the way back to the input order
                                 * (of the vertices, and of the triangles unless
                                 * triangles_reordered) */
    int triangles_reordered;    /* nonzero: the triangles come in the coder's order (with
                                 * traversal_order, or alone: the stream was encoded
                                 * with ML_REORDER_TRIANGLES, the vertices as given) */
    uint32_t payload_bytes;     /* size of the CONN payload */
    uint32_t permutation_bytes; /* the part of it that is the permutation */
} ml_conn_info;

/* Describes the connectivity chunk once it has been read. Returns ML_OK, or
 * ML_NEED_INPUT when it is not in yet. */
ml_status ml_decoder_get_connectivity(const ml_decoder *decoder, ml_conn_info *info);
/* The encoder's side: how it coded the connectivity (the same as a decoder of the
 * stream reports), once the stream has started (the first frame pushed, or finish
 * of a stream without frames). Returns ML_OK, or ML_NEED_INPUT before that. An
 * application can tell from it what keeping the input order costs (the
 * permutation's bytes, which `reorder` saves). */
ml_status ml_encoder_get_connectivity(const ml_encoder *encoder, ml_conn_info *info);

/* Takes the next reconstructed frame, in order: writes vertex_count*3 floats to xyz
 * and its index to *frame_index (may be NULL).
 * Returns ML_OK with a frame; ML_NEED_INPUT if more bytes must be pushed first;
 * after ml_decoder_finish(): ML_END once every frame was taken, or the stream's error
 * (ML_ERR_TRUNCATED, ...) once every frame that could be reconstructed was taken. */
ml_status ml_decoder_pull_frame(ml_decoder *decoder, float *xyz, uint32_t *frame_index);

/* As ml_decoder_pull_frame, but gives the frame as signed integer grid coordinates
 * (vertex_count*3 int32): the exact values the format defines. */
ml_status ml_decoder_pull_frame_grid(ml_decoder *decoder, int32_t *xyz, uint32_t *frame_index);

/* Declares the end of input. Returns ML_OK if the stream was complete, else the
 * reason it is not (ML_ERR_TRUNCATED when input stopped inside a chunk or before the
 * end chunk). Frames already reconstructible can still be pulled afterwards. In
 * resilient mode the decoder may still hold input it is resynchronising on; then
 * finish returns ML_OK and the verdict is what pull gives after the last frame
 * (ML_END or the error), as it always is. */
ml_status ml_decoder_finish(ml_decoder *decoder);

/* Byte offset in the input where the last error lies, for messages: the start of
 * the chunk that failed; for a truncation, the start of the unfinished chunk (or
 * the end of input when it stopped between chunks); 0 for a bad signature. */
uint64_t ml_decoder_error_offset(const ml_decoder *decoder);

/* The type of the chunk where the last error lies, as a NUL-terminated string of 4
 * characters (bytes outside ASCII letters and digits shown as '?'), or "" when the
 * error is not in a chunk (signature, end of input between chunks). */
const char *ml_decoder_error_chunk(const ml_decoder *decoder);

/* Resilient decoding: the frames lost to damage so far (those reported through
 * on_damage), and the number of damages reported. */
uint32_t ml_decoder_frames_lost(const ml_decoder *decoder);
uint32_t ml_decoder_damage_count(const ml_decoder *decoder);

/* The most memory the decoder has held at once so far, in bytes, counted as
 * max_memory_bytes counts it (its own state and every block it asked its
 * allocator for, 16 bytes more each). After a stream was decoded, what decoding
 * it takes: a player may give it as max_memory_bytes for the same stream fed in
 * the same pieces. 0 for NULL. */
uint64_t ml_decoder_peak_memory(const ml_decoder *decoder);

/* Seeking: the bytes pushed next are the stream from byte `offset` on (any offset
 * after the connectivity chunk; it need not be a chunk boundary). The decoder drops
 * the frames it holds, finds the next chunk header, and resumes at the first GOP
 * that starts a segment (every segment_gops GOPs: the stream's seek points), whose
 * frame index pull_frame then reports; nothing before it is delivered. To land
 * exactly on a segment, pass the byte offset of its first GOPD chunk (on_chunk gives
 * every chunk's offset; the GOPD chunks come in order, so the k-th is GOP k) or of
 * the `fill` chunk right before it. An earlier error or end is forgotten; the header
 * and the mesh stay. Errors: ML_ERR_STATE (the connectivity is not in yet),
 * ML_ERR_INVALID_ARGUMENT. */
ml_status ml_decoder_seek(ml_decoder *decoder, uint64_t offset);

/* Random access inside the basis segments the decoder holds (the basis and mixed
 * modes: a segment from the decode of its BSEG chunk until a chunk of the next
 * segment is taken, so also after its last frame and after ML_END; with
 * config.held_segments N > 1, the last N decoded): the next pull gives stream frame
 * frame_index, reconstructed from its segment's basis and coefficients, which are
 * not decoded again. A player loops or scrubs a clip at the cost of the
 * reconstruction alone (the frames, not the entropy decoding); frames then come in
 * order from frame_index, through the next held segment when one starts where its
 * segment ends, and the input is taken again after the last segment decoded.
 * Returns ML_OK, or
 * ML_ERR_STATE when the decoder does not hold frame_index (a lifting segment, no
 * segment decoded yet, a frame of another segment, after ml_decoder_seek until its
 * segment is decoded): seek by bytes then (ml_decoder_seek, to the segment's
 * BSEG chunk). ML_ERR_INVALID_ARGUMENT for NULL. */
ml_status ml_decoder_seek_frame(ml_decoder *decoder, uint64_t frame_index);

/* The frames ml_decoder_seek_frame can go to now: *first_frame .. *first_frame +
 * *frame_count - 1, those of the basis segment the decoder holds (with held_segments
 * above 1, the run of held segments each starting where the one before ends,
 * around the current one). Returns ML_OK, or
 * ML_ERR_STATE when it holds none (outputs unchanged); ML_ERR_INVALID_ARGUMENT for
 * NULL. */
ml_status ml_decoder_held_frames(const ml_decoder *decoder, uint64_t *first_frame, uint32_t *frame_count);

/* Frees the decoder. Accepts NULL. */
void ml_decoder_destroy(ml_decoder *decoder);

/* Decodes the connectivity of a stream into a mesh for ml_decoder_config.mesh:
 * data holds the stream's first bytes, at least up to the end of its CONN chunk
 * (any more are not read: a whole stream may be given). config (NULL: the
 * defaults) gives the allocator, which makes the mesh's memory and frees it in
 * ml_mesh_destroy, and the limits against hostile streams (max_vertices,
 * max_triangles, max_chunk_bytes, max_frames, max_memory_bytes: a stream a
 * decoder with that config refuses before its CONN makes no mesh either); its
 * other fields are not used. Errors: those of ml_decoder_create and of ml_decoder_push on those bytes
 * (ML_ERR_BAD_SIGNATURE, ML_ERR_BAD_CRC, ML_ERR_CORRUPT, ML_ERR_UNSUPPORTED,
 * ML_ERR_LIMIT, ...), ML_ERR_TRUNCATED when data ends before the CONN chunk does,
 * ML_ERR_OUT_OF_MEMORY, ML_ERR_INVALID_ARGUMENT (NULL out, or data NULL with
 * size > 0). On error *out is NULL. */
ml_status ml_mesh_create(const void *data, size_t size, const ml_decoder_config *config, ml_mesh **out);

/* The bytes the mesh holds (its connectivity, counted as a decoder counts its
 * own); 0 for NULL. */
uint64_t ml_mesh_memory(const ml_mesh *mesh);

/* Frees the mesh (after every decoder given it). Accepts NULL. */
void ml_mesh_destroy(ml_mesh *mesh);

/* 1 when the stream's connectivity came from config.mesh, 0 when the decoder
 * decoded its own or the connectivity chunk is not in yet. */
int ml_decoder_uses_mesh(const ml_decoder *decoder);

/* The name a connectivity goes by (spec/format.md 4.5): the size of a CONN payload
 * that holds it and the FNV-1a 64-bit hash of that payload's bytes. A clip encoded
 * with ml_encoder_config.mesh carries its mesh's name instead of the payload. */
typedef struct ml_conn_name {
    uint32_t payload_bytes;
    uint64_t hash;
    int external;       /* nonzero: the stream only names it (CONN method 2) */
} ml_conn_name;

/* The name of the connectivity the mesh holds, which every clip encoded with it
 * carries (external 0). Errors: ML_ERR_INVALID_ARGUMENT (NULL pointers). */
ml_status ml_mesh_get_name(const ml_mesh *mesh, ml_conn_name *name);

/* The name of the stream's connectivity, once its CONN chunk has been read: for a
 * stream holding it, the name of its own payload (what ml_mesh_get_name of a mesh
 * made from the stream gives); for a clip naming another stream's (external
 * nonzero), the name it carries — also after the decoder stopped at CONN with
 * ML_ERR_NEED_MESH, so that an application keeping several meshes can find the
 * clip's (ml_mesh_get_name of each) and decode the clip with it. Returns ML_OK, or
 * ML_NEED_INPUT when no CONN chunk has been read; ML_ERR_INVALID_ARGUMENT for NULL
 * pointers. */
ml_status ml_decoder_get_conn_name(const ml_decoder *decoder, ml_conn_name *name);

#ifdef __cplusplus
}
#endif

#endif /* MESHLIFT_H */
