/* meshlift encode: reads an animation frame by frame and pushes each frame into
 * the streaming encoder, whose chunks go straight to a staged output file. Memory
 * is one frame plus the encoder's GOP buffer, whatever the number of frames. */
#include "cli_common.h"
#include "commands.h"
#include "gltf_io.h"
#include "meshlift.h"
#include "ml_names.h"
#include "mesh_file.h"
#include "mlf_source.h"
#include "mode_choice.h"
#include "progress.h"
#include "seq_reader.h"
#include "staged_output.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *const command_name = "encode";

/* The defaults shown are the library's own, so the help never goes stale. */
static void print_usage(FILE *out)
{
    ml_encoder_config d;
    const char *filter;
    ml_encoder_config_default(&d);
    filter = ml_filter_name(d.filter);
    fprintf(out,
            "Usage: meshlift encode IN -o OUT.mlf [options]\n"
            "\n"
            "Compresses an animation. IN is a folder of OBJ frames (taken in the numeric order\n"
            "of their names), a .pc2 point cache with --topology, a folder holding one .pc2\n"
            "and the .obj of its faces, a single .obj, a .mlf, or a glTF 2.0 file (.gltf,\n"
            ".glb: one animation baked, see the glTF options).\n"
            "\n"
            "Options:\n"
            "  -o, --output FILE   the stream to write (required; '-' for standard output)\n"
            "  --quality Q         0 to 100, higher is finer (default %g)\n"
            "  --lossless          exact on the quantization grid\n"
            "  --rate R            aim at R bits per vertex per frame, every byte counted\n"
            "  --kg-error E        aim at a KG error of E percent (Karni & Gotsman)\n"
            "  --rmse E            aim at an RMSE of E times the first frame's box diagonal\n"
            "                      (one of --quality, --lossless, --rate, --kg-error, --rmse)\n"
            "  --two-pass          with --rate, --kg-error or --rmse: read the input twice and\n"
            "                      use one rate-distortion slope for the whole sequence (the\n"
            "                      default for --kg-error and --rmse when IN is a file)\n"
            "  --one-pass          with a target: stream, each GOP meeting the target as\n"
            "                      frames arrive (the default for --rate; the only way for\n"
            "                      standard input)\n"
            "  --mode M            auto (the default for a file, lossy): encode in each mode,\n"
            "                      keep the one with fewer bits at equal error (KG measured on\n"
            "                      each decoded stream; takes every encode's time; mixed only\n"
            "                      for a clip longer than one of its segments);\n"
            "                      lifting (the default for standard input and --lossless: the\n"
            "                      temporal wavelet, frames out a few GOPs after they arrive);\n"
            "                      basis (a basis learned from each segment's trajectories, up\n"
            "                      to 256 frames: fewer bits for coordinated motion; latency\n"
            "                      one segment; lossy only);\n"
            "                      mixed (each segment, 256 frames unless --segment, coded\n"
            "                      both ways and written the cheaper way at one rate-distortion\n"
            "                      slope; --kg-error, --rmse and --rate: in one segment\n"
            "                      each way at the target, the better kept; in several,\n"
            "                      a search over --quality; latency one segment; lossy only)\n"
            "  --allocation A      rd (default: rate-distortion optimised steps) or rule\n"
            "                      (the first version's per-level rule, for comparison)\n"
            "  --filter N,M        temporal lifting filter: %s (default %s)\n"
            "  --levels N          temporal wavelet levels 0 to %d; a GOP is 2^N frames (default %lu)\n"
            "  --segment K         a segment that decodes on its own every K GOPs\n"
            "                      (0: the whole stream is one segment; default %lu)\n"
            "  --bits B            quantization grid bits, %d to %d (default %lu)\n"
            "  --bounds auto|X0,Y0,Z0,X1,Y1,Z1\n"
            "                      grid bounds: 'auto' scans every frame first (not for stdin);\n"
            "                      default: the first frame's bounds, with headroom\n"
            "  --fps F             frame rate: 30, 29.97 or 30000/1001\n"
            "                      (default: from IN, else %lu/%lu)\n",
            d.quality, ml_filter_choices(), filter ? filter : "?", ML_MAX_LEVELS,
            (unsigned long)d.levels, (unsigned long)d.segment_gops, ML_MIN_GRID_BITS,
            ML_MAX_GRID_BITS, (unsigned long)d.grid_bits, (unsigned long)d.fps_num,
            (unsigned long)d.fps_den);
    /* (in two parts: C99 compilers need only take string literals of 4095 bytes) */
    fputs("  --topology FILE     OBJ whose faces a .pc2 input uses (its first frame)\n"
          "  --reorder           let the decoder give vertices and triangles in the\n"
          "                      connectivity coder's traversal order (default: exactly\n"
          "                      as in IN, at the cost of a permutation in the stream)\n"
          "  --reorder-triangles let the decoder give the triangles in the coder's order,\n"
          "                      the vertices as in IN: about a third of the permutation's\n"
          "                      bytes and a faster stream setup, for applications whose\n"
          "                      triangle order means nothing (per-vertex data stays valid)\n"
          "  --mesh FILE         name the connectivity of FILE, another stream of this mesh\n"
          "                      encoded with the same --reorder / --reorder-triangles\n"
          "                      setting, instead of coding it (CONN method 2, 13 bytes):\n"
          "                      the clips of one character carry it once; decoding OUT\n"
          "                      then needs FILE ('decode --mesh FILE')\n"
          "  --force             replace OUT if it exists\n"
          "\n"
          "glTF input (every triangle primitive of every mesh instance of the scene, as\n"
          "one mesh; parts, UVs and materials kept as application chunks):\n"
          "  --animation A       the animation to bake, by name or index (default: the first)\n"
          "  --scene N           the scene (default: the file's default scene)\n"
          "  --fps F             sampling rate (default: the animation's own key rate when\n"
          "                      its keys are evenly spaced, else 30)\n"
          "  --keep-normals      store the first frame's normals (default: recomputed on\n"
          "                      glTF export)\n"
          "  -h, --help          show this help\n", out);
}

typedef struct encode_args {
    const char *input, *output, *topology;
    const char *quality, *filter, *levels, *segment, *bits, *bounds, *fps;
    const char *rate, *kg_error, *rmse, *allocation;
    const char *animation, *scene, *mode, *mesh;
    int lossless, force, two_pass, one_pass, reorder, reorder_triangles, keep_normals;
    frame_cache *cache;  /* an OBJ folder's frames between the reads (frame_cache.h) */
} encode_args;

/* Bytes leave the encoder through this callback into the staged file. */
typedef struct file_sink {
    FILE *file;
    uint64_t bytes;
    int saved_errno;
    ml_conn_info conn;   /* how the encoder coded the connectivity (have_conn) */
    int have_conn;
} file_sink;

static int sink_write(void *user, const void *data, size_t size)
{
    file_sink *sink = user;
    if (size > 0 && fwrite(data, 1, size, sink->file) != size) {
        sink->saved_errno = errno;
        return 1;
    }
    sink->bytes += size;
    return 0;
}

static int parse_bounds_list(const char *text, float lo[3], float hi[3])
{
    double v[6];
    char copy[512];
    char *p = copy;
    int i;
    if (strlen(text) >= sizeof copy)
        return -1;
    strcpy(copy, text);
    for (i = 0; i < 6; i++) {
        char *comma = strchr(p, ',');
        if ((i < 5) != (comma != NULL))
            return -1;
        if (comma)
            *comma = '\0';
        if (cli_parse_double(p, &v[i]) != 0 || v[i] > FLT_MAX || v[i] < -FLT_MAX)
            return -1;
        p = comma ? comma + 1 : p;
    }
    for (i = 0; i < 3; i++) {
        if (v[i] > v[i + 3])
            return -1;
        lo[i] = (float)v[i];
        hi[i] = (float)v[i + 3];
    }
    return 0;
}

/* Fills the encoder configuration from the flags; a bad value is a usage error. */
static int configure(const encode_args *a, ml_encoder_config *config, int *auto_bounds)
{
    int targets = (a->quality != NULL) + a->lossless + (a->rate != NULL) + (a->kg_error != NULL) +
                  (a->rmse != NULL);
    *auto_bounds = 0;
    if (targets > 1)
        return cli_usage_error(command_name, "--quality, --lossless, --rate, --kg-error and --rmse "
                               "exclude each other");
    config->lossless = a->lossless;
    if (a->reorder && a->reorder_triangles)
        return cli_usage_error(command_name, "--reorder and --reorder-triangles exclude each other "
                               "(--reorder reorders the triangles too)");
    config->reorder = a->reorder ? ML_REORDER_ALL : a->reorder_triangles ? ML_REORDER_TRIANGLES : ML_REORDER_NONE;
    if (a->rate || a->kg_error || a->rmse) {
        const char *flag = a->rate ? "--rate" : a->kg_error ? "--kg-error" : "--rmse";
        const char *text = a->rate ? a->rate : a->kg_error ? a->kg_error : a->rmse;
        double v;
        if (cli_parse_double(text, &v) != 0 || !(v > 0.0) || v > 1e6)
            return cli_usage_error(command_name, "%s must be a positive number, not '%s'", flag, text);
        config->target = a->rate ? ML_TARGET_RATE : a->kg_error ? ML_TARGET_KG_ERROR : ML_TARGET_RMSE;
        config->target_value = v;
    }
    if (a->mode) {
        if (strcmp(a->mode, "lifting") == 0) config->mode = ML_MODE_LIFTING;
        else if (strcmp(a->mode, "basis") == 0) config->mode = ML_MODE_BASIS;
        else if (strcmp(a->mode, "mixed") == 0) config->mode = ML_MODE_MIXED;
        else if (strcmp(a->mode, "auto") != 0)
            return cli_usage_error(command_name, "--mode must be auto, lifting, basis or mixed, not '%s'", a->mode);
        else if (strcmp(a->input, "-") == 0)
            return cli_usage_error(command_name, "--mode auto encodes the input once in each mode, "
                                   "which standard input cannot do; name a mode");
        else if (a->lossless)
            return cli_usage_error(command_name, "--mode auto with --lossless: only the lifting mode "
                                   "is lossless (it is what a lossless encode uses)");
        else if (a->allocation && strcmp(a->allocation, "rd") != 0)
            return cli_usage_error(command_name, "--allocation rule is for --mode lifting");
    }
    if (config->mode == ML_MODE_BASIS || config->mode == ML_MODE_MIXED) {
        if (a->lossless)
            return cli_usage_error(command_name, "--lossless is for --mode lifting: the %s mode is lossy",
                                   config->mode == ML_MODE_BASIS ? "basis" : "mixed");
        if (a->allocation && strcmp(a->allocation, "rd") != 0)
            return cli_usage_error(command_name, "--allocation rule is for --mode lifting");
    }
    if (a->two_pass && a->one_pass)
        return cli_usage_error(command_name, "--two-pass and --one-pass exclude each other");
    if (a->one_pass && !(a->rate || a->kg_error || a->rmse))
        return cli_usage_error(command_name, "--one-pass needs --rate, --kg-error or --rmse");
    if (a->two_pass) {
        if (!(a->rate || a->kg_error || a->rmse))
            return cli_usage_error(command_name, "--two-pass needs --rate, --kg-error or --rmse");
        if (strcmp(a->input, "-") == 0)
            return cli_usage_error(command_name, "--two-pass reads the input twice, which standard "
                                   "input cannot do");
    }
    if (a->allocation) {
        if (strcmp(a->allocation, "rd") == 0) config->allocation = ML_ALLOCATION_RD;
        else if (strcmp(a->allocation, "rule") == 0) config->allocation = ML_ALLOCATION_RULE;
        else return cli_usage_error(command_name, "--allocation must be rd or rule, not '%s'", a->allocation);
        if (config->allocation == ML_ALLOCATION_RULE && (a->rate || a->kg_error || a->rmse))
            return cli_usage_error(command_name, "--allocation rule works from --quality only");
    }
    if (a->quality) {
        double q;
        if (cli_parse_double(a->quality, &q) != 0 || q < 0.0 || q > 100.0)
            return cli_usage_error(command_name, "--quality must be a number from 0 to 100, not '%s'",
                                   a->quality);
        config->quality = (float)q;
    }
    if (a->filter && ml_filter_parse(a->filter, &config->filter) != 0)
        return cli_usage_error(command_name, "--filter must be one of %s, not '%s'",
                               ml_filter_choices(), a->filter);
    if (a->levels && cli_parse_uint32(a->levels, 0, ML_MAX_LEVELS, &config->levels) != 0)
        return cli_usage_error(command_name, "--levels must be an integer from 0 to %d, not '%s'",
                               ML_MAX_LEVELS, a->levels);
    if (a->segment && cli_parse_uint32(a->segment, 0, UINT32_MAX, &config->segment_gops) != 0)
        return cli_usage_error(command_name, "--segment must be a whole number of GOPs "
                               "(0 for a single segment), not '%s'", a->segment);
    if (config->mode == ML_MODE_MIXED && a->segment &&
        (config->segment_gops == 0 || (uint64_t)config->segment_gops << config->levels > 1024))
        return cli_usage_error(command_name, "--mode mixed needs segments of 1 to 1024 frames "
                               "(--segment K with K x 2^levels <= 1024, K >= 1)");
    if (a->bits && cli_parse_uint32(a->bits, ML_MIN_GRID_BITS, ML_MAX_GRID_BITS,
                                    &config->grid_bits) != 0)
        return cli_usage_error(command_name, "--bits must be an integer from %d to %d, not '%s'",
                               ML_MIN_GRID_BITS, ML_MAX_GRID_BITS, a->bits);
    if (a->fps && cli_parse_fps(a->fps, &config->fps_num, &config->fps_den) != 0)
        return cli_usage_error(command_name, "--fps must be a positive rate such as 30, 29.97 or "
                               "30000/1001, not '%s'", a->fps);
    if (a->bounds) {
        if (strcmp(a->bounds, "auto") == 0) {
            if (strcmp(a->input, "-") == 0)
                return cli_usage_error(command_name, "--bounds auto reads the input twice, "
                                       "which standard input cannot do");
            *auto_bounds = 1;
        } else if (parse_bounds_list(a->bounds, config->bounds_min, config->bounds_max) != 0) {
            return cli_usage_error(command_name, "--bounds must be 'auto' or six numbers "
                                   "X0,Y0,Z0,X1,Y1,Z1 with each minimum <= its maximum, not '%s'",
                                   a->bounds);
        }
        config->use_bounds = 1;
    }
    return CLI_EXIT_OK;
}

/* Opens the input, with the glTF options (the rate parsed into config by configure). */
static int open_input(const encode_args *a, const ml_encoder_config *config, seq_reader **reader,
                      char *err, size_t errlen)
{
    gltf_import_options gltf;
    seq_reader_options options;
    memset(&gltf, 0, sizeof gltf);
    memset(&options, 0, sizeof options);
    gltf.animation = a->animation;
    gltf.scene = a->scene;
    gltf.keep_normals = a->keep_normals;
    if (a->fps) {
        gltf.fps_num = config->fps_num;
        gltf.fps_den = config->fps_den;
    }
    options.gltf = &gltf;
    options.cache = a->cache;
    return seq_reader_open_ex(a->input, a->topology, 0, &options, reader, err, errlen);
}

/* glTF input: its parts table and attributes go into the stream before the first
 * frame (spec/app_chunks.md). */
static int add_app_chunks(const seq_reader *reader, ml_encoder *encoder, const char *input,
                          char *err, size_t errlen)
{
    size_t i;
    for (i = 0; i < seq_reader_app_chunk_count(reader); i++) {
        char type[4];
        const void *data;
        size_t size;
        ml_status status;
        seq_reader_app_chunk(reader, i, type, &data, &size);
        status = ml_encoder_add_chunk(encoder, type, data, size);
        if (status != ML_OK) {
            cli_set_error(err, errlen, "%s: cannot add its %.4s chunk: %s", cli_display_name(input),
                          type, ml_status_string(status));
            return -1;
        }
    }
    return 0;
}

/* For --bounds auto: one pass over the whole input for its bounding box. */
static int scan_bounds(const encode_args *a, ml_encoder_config *config, char *err, size_t errlen)
{
    seq_reader *reader;
    float *xyz;
    uint32_t vertices, i;
    int got, c, first = 1;
    progress prog;

    if (open_input(a, config, &reader, err, errlen) != 0)
        return -1;
    vertices = seq_reader_vertex_count(reader);
    xyz = malloc(3 * sizeof(float) * (size_t)vertices);
    if (!xyz) {
        seq_reader_close(reader);
        cli_set_error(err, errlen, "%s: out of memory", a->input);
        return -1;
    }
    progress_begin(&prog, "scanning bounds");
    while ((got = seq_reader_next(reader, xyz, err, errlen)) == 1) {
        for (i = 0; i < vertices; i++)
            for (c = 0; c < 3; c++) {
                float v = xyz[3 * (size_t)i + c];
                if (first || v < config->bounds_min[c])
                    config->bounds_min[c] = v;
                if (first || v > config->bounds_max[c])
                    config->bounds_max[c] = v;
                if (c == 2)
                    first = 0;
            }
        progress_update(&prog, seq_reader_frames_read(reader), seq_reader_frame_count(reader));
    }
    progress_end(&prog);
    free(xyz);
    seq_reader_close(reader);
    return got < 0 ? -1 : 0;
}

/* The vertex of xyz farthest outside the box lo..hi (for a range error: the
 * encoder says a coordinate is off its grid, this says which one most likely is).
 * Returns vertex_count if every vertex is inside. */
static uint32_t farthest_outside(const float *xyz, uint32_t vertex_count, const float lo[3],
                                 const float hi[3])
{
    uint32_t i, worst = vertex_count;
    double worst_distance = 0.0;
    int c;
    for (i = 0; i < vertex_count; i++)
        for (c = 0; c < 3; c++) {
            double v = xyz[3 * (size_t)i + c];
            double d = v < lo[c] ? lo[c] - v : v > hi[c] ? v - hi[c] : 0.0;
            if (d > worst_distance) {
                worst_distance = d;
                worst = i;
            }
        }
    return worst;
}

static void bounds_of(const float *xyz, uint32_t vertex_count, float lo[3], float hi[3])
{
    uint32_t i;
    int c;
    for (c = 0; c < 3; c++)
        lo[c] = hi[c] = xyz[c];
    for (i = 1; i < vertex_count; i++)
        for (c = 0; c < 3; c++) {
            float v = xyz[3 * (size_t)i + c];
            if (v < lo[c]) lo[c] = v;
            if (v > hi[c]) hi[c] = v;
        }
}

/* The encoder refuses a --mesh whose connectivity is not the input's (at the first
 * frame, when it has coded its own). */
static void mesh_mismatch_error(const encode_args *a, char *err, size_t errlen)
{
    cli_set_error(err, errlen, "--mesh %s: its connectivity is not %s's (other triangles, or another "
                  "--reorder / --reorder-triangles setting): encode without --mesh, or name a stream "
                  "of this mesh", a->mesh, cli_display_name(a->input));
}

static void describe_push_error(const encode_args *a, seq_reader *reader, ml_status status,
                                uint32_t frame, const float *xyz, const float lo[3],
                                const float hi[3], const file_sink *sink, char *err, size_t errlen)
{
    const char *source = reader ? seq_reader_frame_source(reader) : cli_display_name(a->input);
    if (status == ML_ERR_RANGE) {
        uint32_t vertices = seq_reader_vertex_count(reader);
        uint32_t v = farthest_outside(xyz, vertices, lo, hi);
        char where[160] = "";
        if (v < vertices)
            snprintf(where, sizeof where, " (vertex %lu is at %g %g %g)", (unsigned long)v + 1,
                     xyz[3 * (size_t)v], xyz[3 * (size_t)v + 1], xyz[3 * (size_t)v + 2]);
        cli_set_error(err, errlen, "%s: frame %lu: %s%s; the grid comes from %s (try --bounds auto)",
                      source, (unsigned long)frame, ml_status_string(status), where,
                      a->bounds ? "--bounds" : "the first frame unless --bounds is given");
    } else if (status == ML_ERR_WRITE) {
        cli_set_error(err, errlen, "%s: write error: %s", a->output, strerror(sink->saved_errno));
    } else if (status == ML_ERR_INVALID_ARGUMENT && a->mesh) {
        mesh_mismatch_error(a, err, errlen);
    } else {
        cli_set_error(err, errlen, "%s: encoding frame %lu failed: %s", source,
                      (unsigned long)frame, ml_status_string(status));
    }
}

/* First pass of --two-pass: every frame through an analysis-only encoder, which
 * gives the one Lagrange multiplier meeting the target over the whole sequence. */
static int analysis_pass(const encode_args *a, ml_encoder_config *config, char *err, size_t errlen)
{
    seq_reader *reader;
    ml_encoder *encoder = NULL;
    ml_encoder_config c = *config;
    const uint32_t *triangles;
    uint32_t vertices, triangle_count;
    float *xyz;
    int got, result = -1;
    static ml_rd_plan plan;   /* lives until the second pass's encoder is created */
    ml_status status;
    progress prog;
    if (open_input(a, config, &reader, err, errlen) != 0)
        return -1;
    vertices = seq_reader_vertex_count(reader);
    triangles = seq_reader_triangles(reader, &triangle_count);
    if (config->mode == ML_MODE_BASIS && seq_reader_frame_count(reader) >= 1 &&
        seq_reader_frame_count(reader) <= ML_BASIS_SEGMENT_FRAMES) {
        /* one basis segment: its one-pass slope is the one slope two passes find */
        seq_reader_close(reader);
        return 0;
    }
    c.analysis_only = 1;
    c.write = NULL;
    c.frame_count = seq_reader_frame_count(reader);
    xyz = malloc(3 * sizeof(float) * (size_t)vertices);
    if (!xyz) {
        cli_set_error(err, errlen, "%s: out of memory", cli_display_name(a->input));
        goto done;
    }
    status = ml_encoder_create(&c, vertices, triangles, triangle_count, &encoder);
    if (status != ML_OK) {
        cli_set_error(err, errlen, "%s: the encoder refused this mesh or these settings: %s",
                      cli_display_name(a->input), ml_status_string(status));
        goto done;
    }
    if (add_app_chunks(reader, encoder, a->input, err, errlen) != 0)
        goto done;
    progress_begin(&prog, "analysing");
    while ((got = seq_reader_next(reader, xyz, err, errlen)) == 1) {
        status = ml_encoder_push_frame(encoder, xyz);
        if (status != ML_OK) {
            if (status == ML_ERR_INVALID_ARGUMENT && a->mesh)
                mesh_mismatch_error(a, err, errlen);
            else
                cli_set_error(err, errlen, "%s: frame %lu: %s", seq_reader_frame_source(reader),
                              (unsigned long)seq_reader_frames_read(reader), ml_status_string(status));
            got = -1;
            break;
        }
        progress_update(&prog, seq_reader_frames_read(reader), c.frame_count);
    }
    progress_end(&prog);
    if (got < 0) goto done;
    if ((status = ml_encoder_finish(encoder)) != ML_OK) {
        cli_set_error(err, errlen, "%s: analysis failed: %s", cli_display_name(a->input), ml_status_string(status));
        goto done;
    }
    if (config->mode == ML_MODE_BASIS) {
        /* one slope for every segment (the basis mode's totals are smooth in it) */
        double lambda;
        if ((status = ml_encoder_analysis_lambda(encoder, config->target, config->target_value, &lambda)) != ML_OK) {
            cli_set_error(err, errlen, "%s: analysis failed: %s", cli_display_name(a->input), ml_status_string(status));
            goto done;
        }
        config->target = ML_TARGET_LAMBDA;
        config->target_value = lambda;
    } else {
        if ((status = ml_encoder_analysis_plan(encoder, config->target, config->target_value, &plan)) != ML_OK) {
            cli_set_error(err, errlen, "%s: analysis failed: %s", cli_display_name(a->input), ml_status_string(status));
            goto done;
        }
        config->target = ML_TARGET_PLAN;
        config->plan = &plan;
    }
    result = 0;
done:
    ml_encoder_destroy(encoder);
    seq_reader_close(reader);
    free(xyz);
    return result;
}

/* One encode of the input into sink->file (opened by the caller): the two-pass
 * analysis when asked, then every frame through the encoder. Returns 0 with the
 * frames and vertices coded, or -1 with a message in err. */
static int encode_into(const encode_args *a, ml_encoder_config *config, file_sink *sink,
                       uint32_t *frames_out, uint32_t *vertices_out, char *err, size_t errlen)
{
    seq_reader *reader = NULL;
    ml_encoder *encoder = NULL;
    ml_status status;
    float *xyz = NULL;
    const uint32_t *triangles;
    uint32_t vertices = 0, triangle_count, frames = 0, num, den;
    int got, result = -1;
    float lo[3], hi[3];
    progress prog;

    /* the mixed mode meets targets by a search over quality (encode_mixed_search) */
    if (a->two_pass && config->mode != ML_MODE_MIXED && analysis_pass(a, config, err, errlen) != 0)
        goto done;
    if (open_input(a, config, &reader, err, errlen) != 0)
        goto done;
    vertices = seq_reader_vertex_count(reader);
    triangles = seq_reader_triangles(reader, &triangle_count);
    if (!a->fps && seq_reader_fps(reader, &num, &den)) {
        config->fps_num = num;
        config->fps_den = den;
    }
    config->frame_count = seq_reader_frame_count(reader);
    xyz = malloc(3 * sizeof(float) * (size_t)vertices);
    if (!xyz) {
        cli_set_error(err, errlen, "%s: out of memory", cli_display_name(a->input));
        goto done;
    }
    config->write = sink_write;
    config->write_user = sink;
    status = ml_encoder_create(config, vertices, triangles, triangle_count, &encoder);
    if (status != ML_OK) {
        cli_set_error(err, errlen, "%s: the encoder refused this mesh or these settings: %s",
                      cli_display_name(a->input), ml_status_string(status));
        goto done;
    }
    if (add_app_chunks(reader, encoder, a->input, err, errlen) != 0)
        goto done;

    progress_begin(&prog, config->mode == ML_MODE_BASIS ? "encoding (basis mode)" : "encoding");
    while ((got = seq_reader_next(reader, xyz, err, errlen)) == 1) {
        if (frames == 0) {
            if (config->use_bounds) {
                memcpy(lo, config->bounds_min, sizeof lo);
                memcpy(hi, config->bounds_max, sizeof hi);
            } else {
                bounds_of(xyz, vertices, lo, hi);
            }
        }
        status = ml_encoder_push_frame(encoder, xyz);
        if (status != ML_OK) {
            describe_push_error(a, reader, status, frames, xyz, lo, hi, sink, err, errlen);
            got = -1;
            break;
        }
        frames++;
        progress_update(&prog, frames, config->frame_count);
    }
    progress_end(&prog);
    if (got < 0)
        goto done;
    if (frames == 0) {
        cli_set_error(err, errlen, "%s: no frames to encode", cli_display_name(a->input));
        goto done;
    }
    status = ml_encoder_finish(encoder);
    if (status != ML_OK) {
        describe_push_error(a, reader, status, frames, xyz, lo, hi, sink, err, errlen);
        goto done;
    }
    sink->have_conn = ml_encoder_get_connectivity(encoder, &sink->conn) == ML_OK;
    result = 0;
done:
    ml_encoder_destroy(encoder);
    seq_reader_close(reader);
    free(xyz);
    *frames_out = frames;
    *vertices_out = vertices;
    return result;
}

/* The summary line (on stderr when the stream goes to stdout), the note when the
 * input order takes a tenth of the stream or more, and the note when a rate target
 * could not be spent. */
static void print_summary(const encode_args *a, const ml_encoder_config *config, uint64_t bytes,
                          uint32_t vertices, uint32_t frames, const file_sink *sink)
{
    const int to_stdout = strcmp(a->output, "-") == 0;
    const double bpvf = mode_bpvf(bytes, vertices, frames);
    fprintf(to_stdout ? stderr : stdout, "%s: %lu frames, %lu vertices, %llu bytes, %.4f bpvf\n",
            to_stdout ? "<stdout>" : a->output, (unsigned long)frames, (unsigned long)vertices,
            (unsigned long long)bytes, bpvf);
    if (sink->have_conn && sink->conn.has_permutation && !sink->conn.triangles_reordered && bytes > 0 &&
        10 * (uint64_t)sink->conn.permutation_bytes >= bytes)
        /* (on the shared sequences 10-34% of a stream at KG 1%) */
        fprintf(stderr, "meshlift encode: note: %.0f%% of the stream (%lu bytes) is the permutation that "
                "gives the vertices and triangles back in the input's order; --reorder leaves it out "
                "where the application can take them in the coder's order (--reorder-triangles, "
                "two thirds of it, where only the triangles' order means nothing)\n",
                100.0 * (double)sink->conn.permutation_bytes / (double)bytes,
                (unsigned long)sink->conn.permutation_bytes);
    if (a->rate && config->target_value > 0.0 && bpvf < 0.98 * config->target_value) {
        /* the rate controller falls short only where no step can get finer */
        if (config->mode == ML_MODE_MIXED)
            fprintf(stderr, "meshlift encode: note: below the %g bpvf asked for: a segment's basis way at "
                    "its finest codes less and had less error than its lifting way at its share (or "
                    "the lifting way is lossless below it); --mode lifting spends the rate, at more "
                    "error\n", config->target_value);
        else if (config->mode == ML_MODE_BASIS)
            fprintf(stderr, "meshlift encode: note: below the %g bpvf asked for: the basis mode codes "
                    "no finer (every useful vector kept at its finest step); --mode lifting can spend "
                    "more, up to lossless\n", config->target_value);
        else if (a->two_pass)
            /* one slope for the whole sequence, chosen on the analysis pass's rate model:
             * the coded size can fall short of it (a generated wave at 0.5 bpvf: -5.6%) */
            fprintf(stderr, "meshlift encode: note: below the %g bpvf asked for: the two-pass rate model "
                    "expected more bits than were coded (or every step is as fine as the grid allows); "
                    "--one-pass measures the coded size as it goes\n", config->target_value);
        else
            fprintf(stderr, "meshlift encode: note: below the %g bpvf asked for: every step is as fine as "
                    "the grid allows (lossless on the grid); a finer grid (--bits) can use more bits\n",
                    config->target_value);
    }
}

/* Encodes once with config into a new staged temporary of `path` (force: may
 * replace it). On success the temporary holds the stream, closed. */
static int encode_candidate(const encode_args *a, ml_encoder_config *config, const char *path, int force,
                            staged_output *staged, file_sink *sink, uint32_t *frames, uint32_t *vertices,
                            char *err, size_t errlen)
{
    int closed;
    memset(sink, 0, sizeof *sink);
    if (staged_output_begin(staged, path, 0, force, err, errlen) != 0)
        return -1;
    if (!(sink->file = fopen(staged->temp_path, "wb"))) {
        cli_set_error(err, errlen, "%s: cannot write the temporary file: %s", path, strerror(errno));
        return -1;
    }
    if (encode_into(a, config, sink, frames, vertices, err, errlen) != 0) {
        fclose(sink->file);
        sink->file = NULL;
        return -1;
    }
    closed = fclose(sink->file);
    sink->file = NULL;
    if (closed != 0) {
        cli_set_error(err, errlen, "%s: write error: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

/* Copies a finished temporary stream to standard output. */
static int copy_to_stdout(const char *path, char *err, size_t errlen)
{
    char buf[1 << 16];
    size_t n;
    FILE *f = fopen(path, "rb");
    if (!f) {
        cli_set_error(err, errlen, "%s: cannot read the temporary file: %s", path, strerror(errno));
        return -1;
    }
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
        if (fwrite(buf, 1, n, stdout) != n) {
            cli_set_error(err, errlen, "<stdout>: write error: %s", strerror(errno));
            fclose(f);
            return -1;
        }
    }
    fclose(f);
    if (fflush(stdout) != 0) {
        cli_set_error(err, errlen, "<stdout>: write error: %s", strerror(errno));
        return -1;
    }
    return 0;
}

/* ---- the mixed mode's targets: a search over quality ---- */

#define MIXED_SEARCH_TRIES 12
/* qualities above 100 go on as the lambdas they stand for (ml_encoder_quality_lambda):
 * the finest slope the quality field allows is not the finest the mixed mode can
 * spend (up to near lossless on the grid at 200) */
#define MIXED_QUALITY_MAX 200.0
/* the search stops within 1% of the target; targets are met within 2% */
#define MIXED_SEARCH_CLOSE 0.01

/* One encode of the search: its quality and g = log(measured / target), signed so
 * that g rises with quality (a rate rises with it, an error falls). */
typedef struct quality_try { double quality, g; } quality_try;

/* The slope of g in quality when the tries do not show it: the quality setting
 * halves the low band's step every 9 points, which halves the error. */
#define MIXED_DEFAULT_SLOPE (0.6931471805599453 / 9.0)

/* The next quality to try, from the tries so far: inside the bracket the tries
 * make (secant, kept off its ends so that it shrinks), else a step by the last
 * two tries' slope (or the default one). -1 when no quality can do better. */
static double next_quality(const quality_try *t, int n)
{
    double lo = -1.0, hi = MIXED_QUALITY_MAX + 1.0, glo = 0.0, ghi = 0.0, slope = MIXED_DEFAULT_SLOPE, q;
    int i;
    for (i = 0; i < n; i++) {
        if (t[i].g < 0.0 && t[i].quality > lo) { lo = t[i].quality; glo = t[i].g; }
        if (t[i].g > 0.0 && t[i].quality < hi) { hi = t[i].quality; ghi = t[i].g; }
    }
    if (lo >= 0.0 && hi <= MIXED_QUALITY_MAX) {
        const double w = hi - lo;
        if (w < 0.02) return -1.0;
        q = lo - glo * w / (ghi - glo);
        if (q < lo + 0.1 * w) q = lo + 0.1 * w;
        if (q > hi - 0.1 * w) q = hi - 0.1 * w;
        return q;
    }
    if (n >= 2 && t[n - 1].quality != t[n - 2].quality) {
        const double s = (t[n - 1].g - t[n - 2].g) / (t[n - 1].quality - t[n - 2].quality);
        if (s > 0.2 * MIXED_DEFAULT_SLOPE && s < 5.0 * MIXED_DEFAULT_SLOPE) slope = s;
    }
    q = t[n - 1].quality - t[n - 1].g / slope;
    if (q > t[n - 1].quality + 25.0) q = t[n - 1].quality + 25.0;
    if (q < t[n - 1].quality - 25.0) q = t[n - 1].quality - 25.0;
    if (q < 0.0) q = 0.0;
    if (q > MIXED_QUALITY_MAX) q = MIXED_QUALITY_MAX;
    if (q == t[n - 1].quality) return -1.0;   /* at the end of the range already */
    return q;
}

/* How good a try is (lower is better): 0 within the targets' 2% tolerance, 1 on the
 * side that meets the target (a rate not above it, an error not above it), 2 past it.
 * A clip of one segment can jump over a rate (its one segment switches from basis to
 * lifting as the slope falls): then the try below the rate is kept. */
static int try_rank(const ml_encoder_config *config, double g)
{
    if (fabs(g) <= log(1.02)) return 0;
    return (config->target == ML_TARGET_RATE ? g <= 0.0 : g >= 0.0) ? 1 : 2;
}

/* The first quality of the search: quality 50 gives about KG 0.3% (and the error
 * halves every 9 points); rates and RMSE start there. */
static double first_quality(const ml_encoder_config *config)
{
    double q = 50.0;
    if (config->target == ML_TARGET_KG_ERROR) q = 50.0 + 9.0 * log2(0.3 / config->target_value);
    return q < 0.0 ? 0.0 : q > 100.0 ? 100.0 : q;
}

/* The measure the target is on, of an encoded and measured candidate. */
static double target_measure(const ml_encoder_config *config, const mode_candidate *c)
{
    if (config->target == ML_TARGET_RATE) return mode_bpvf(c->bytes, c->vertices, c->frames);
    return config->target == ML_TARGET_KG_ERROR ? c->kg_error : c->rmse_over_diag;
}

/* Encodes in the mixed mode at `quality` into a new staged temporary and measures
 * the stream against the input (cand: bytes, frames, KG error, RMSE). A negative
 * quality: config's own target, which the library meets segment by segment. */
static int mixed_try(const encode_args *a, const ml_encoder_config *config, double quality, const char *path,
                     int force, staged_output *staged, file_sink *sink, mode_candidate *cand, char *err,
                     size_t errlen)
{
    ml_encoder_config c = *config;
    seq_reader *reader = NULL;
    int r;
    if (quality >= 0.0) {
        c.target = ML_TARGET_QUALITY;
        c.target_value = 0.0;
        c.quality = (float)quality;
    }
    if (quality > 100.0) {
        c.quality = 100.0f;   /* the field's range; the lambda is what counts */
        c.target = ML_TARGET_LAMBDA;
        if (ml_encoder_quality_lambda(&c, quality, &c.target_value) != ML_OK) {
            cli_set_error(err, errlen, "%s: out of memory", cli_display_name(a->input));
            return -1;
        }
    }
    memset(cand, 0, sizeof *cand);
    cand->mode_name = "mixed";
    if (encode_candidate(a, &c, path, force, staged, sink, &cand->frames, &cand->vertices, err, errlen) != 0)
        return -1;
    cand->bytes = sink->bytes;
    cand->path = staged->temp_path;
    r = open_input(a, &c, &reader, err, errlen) != 0 ||
        mode_candidate_measure(cand, reader, c.reorder, c.triangle_list, err, errlen) != 0 ? -1 : 0;
    seq_reader_close(reader);
    cand->usable = r == 0;
    return r;
}

/* The search's best try so far (the one staged): its rank and |g|. */
typedef struct mixed_best { int rank; double miss; } mixed_best;

/* One try of the search at quality (negative: the library's own way), kept in
 * *staged, *sink and *cand (the earlier one dropped) when it ranks better than
 * *best. *g its g = log(measured / target), signed so that it rises with quality.
 * Returns -1 on error, 1 when kept, 0 when not. */
static int mixed_try_keep(const encode_args *a, const ml_encoder_config *config, double quality, const char *path,
                          int force, staged_output *staged, file_sink *sink, mode_candidate *cand,
                          mixed_best *best, double *g, char *err, size_t errlen)
{
    staged_output st;
    file_sink sk;
    mode_candidate c;
    int rank;
    memset(&st, 0, sizeof st);
    if (mixed_try(a, config, quality, path, force, &st, &sk, &c, err, errlen) != 0) {
        staged_output_abort(&st);
        return -1;
    }
    *g = log(target_measure(config, &c) / config->target_value);
    if (config->target != ML_TARGET_RATE) *g = -*g;
    rank = try_rank(config, *g);
    if (!(rank < best->rank || (rank == best->rank && fabs(*g) < best->miss))) {
        staged_output_abort(&st);
        return 0;
    }
    best->rank = rank;
    best->miss = fabs(*g);
    staged_output_abort(staged);
    *staged = st;
    *sink = sk;
    *cand = c;
    cand->path = staged->temp_path;
    return 1;
}

/* The mixed mode with a target (--kg-error, --rmse, --rate). The library meets a
 * target segment by segment (each segment's share, each way at the slope that
 * meets it, the better way kept); one slope for the whole clip spends the bits
 * better across several segments, so for a clip longer than one segment the
 * quality that meets the target is searched for, encoding and measuring each try,
 * and the library's own way is tried only when the search misses (a clip can jump
 * over a target as its segments switch ways). For a clip of one segment the
 * library's way is the answer. The try closest to the target is
 * left in *staged (measured in *cand). With --quality, one encode. */
static int encode_mixed_search(const encode_args *a, const ml_encoder_config *config, const char *path,
                               int force, staged_output *staged, file_sink *sink, mode_candidate *cand,
                               char *err, size_t errlen)
{
    quality_try tries[MIXED_SEARCH_TRIES];
    mixed_best best = { 3, HUGE_VAL };
    double q = first_quality(config), best_q = q, g;
    int n = 0, by_library = 0, one_segment, kept;
    if (config->target == ML_TARGET_QUALITY)
        return mixed_try(a, config, config->quality, path, force, staged, sink, cand, err, errlen);
    {
        seq_reader *reader = NULL;
        uint64_t frames_in = 0;
        if (open_input(a, config, &reader, err, errlen) == 0) frames_in = seq_reader_frame_count(reader);
        seq_reader_close(reader);
        err[0] = 0;
        one_segment = frames_in >= 1 && frames_in <= ((uint64_t)config->segment_gops << config->levels);
    }
    if (one_segment) {
        /* in one segment one slope for both ways (the search) can do no better than
         * each way at the target: this is the answer, met or not */
        if (mixed_try(a, config, -1.0, path, force, staged, sink, cand, err, errlen) != 0) return -1;
        fprintf(stderr, "meshlift encode: note: mixed mode: one segment, each way coded at the target, the "
                        "better kept (1 encode)\n");
        return 0;
    }
    while (n < MIXED_SEARCH_TRIES) {
        if ((kept = mixed_try_keep(a, config, q, path, force, staged, sink, cand, &best, &g, err, errlen)) < 0)
            return -1;
        if (kept) best_q = q;
        tries[n].quality = q;
        tries[n].g = g;
        n++;
        if (fabs(g) <= log(1.0 + MIXED_SEARCH_CLOSE) || (q = next_quality(tries, n)) < 0.0) break;
    }
    if (best.rank != 0) {
        /* the search missed: the library's segment-by-segment way */
        if ((kept = mixed_try_keep(a, config, -1.0, path, force, staged, sink, cand, &best, &g, err, errlen)) < 0)
            return -1;
        by_library = kept;
        n++;
    }
    if (by_library)
        fprintf(stderr, "meshlift encode: note: mixed mode: each segment meeting its share meets the target best "
                        "(%d encodes)\n", n);
    else
        fprintf(stderr, "meshlift encode: note: mixed mode: quality %.2f%s meets the target best (%d encodes)\n",
                best_q, best_q > 100.0 ? " (as a lambda: finer than --quality allows)" : "", n);
    return 0;
}

/* The mixed mode's segment: 256 frames unless --segment says otherwise (measured
 * on cow and samba at quality 50: 256 frames take 9% and 19% fewer bits than 128
 * at a lower KG error; the basis mode's segments are as long). */
static void mixed_segment(const encode_args *a, ml_encoder_config *config)
{
    if (!a->segment) config->segment_gops = (256u >> config->levels) ? 256u >> config->levels : 1u;
}

/* Where a mode's tries are staged: beside the output, or for standard output beside
 * a name in the temporary directory (never committed there). */
static const char *staging_path(const encode_args *a, const char *tag, char *buf, size_t size)
{
    const char *tmpdir = getenv("TMPDIR");
    if (strcmp(a->output, "-") != 0) return a->output;
    snprintf(buf, size, "%s/meshlift-%s.mlf", tmpdir && *tmpdir ? tmpdir : "/tmp", tag);
    return buf;
}

/* --mode mixed with a target: the search, then the best try is kept. */
static int run_mixed(const encode_args *a, ml_encoder_config *config, int auto_bounds)
{
    char err[CLI_ERR_SIZE];
    staged_output staged;
    file_sink sink;
    mode_candidate cand;
    const int to_stdout = strcmp(a->output, "-") == 0;
    char stdout_path[4096];
    const char *path = staging_path(a, "mixed", stdout_path, sizeof stdout_path);
    int result = CLI_EXIT_ERROR;
    memset(&staged, 0, sizeof staged);
    memset(&sink, 0, sizeof sink);
    err[0] = 0;
    if (auto_bounds && scan_bounds(a, config, err, sizeof err) != 0)
        goto done;
    if (encode_mixed_search(a, config, path, to_stdout || a->force, &staged, &sink, &cand, err, sizeof err) != 0)
        goto done;
    if (to_stdout) {
        if (copy_to_stdout(cand.path, err, sizeof err) != 0) goto done;
    } else if (staged_output_commit(&staged, err, sizeof err) != 0) {
        goto done;
    }
    print_summary(a, config, cand.bytes, cand.vertices, cand.frames, &sink);
    result = CLI_EXIT_OK;
done:
    if (result != CLI_EXIT_OK)
        cli_print_error(command_name, err);
    staged_output_abort(&staged);
    return result;
}

/* --mode auto: encodes the input in each mode, measures each stream's KG error on
 * its own decoded frames, keeps the one with the lower rate at equal error
 * (cli/mode_choice.h) and removes the other. A mode the encoder refuses (the basis
 * mode's tables for a mesh too large for memory, say) leaves the other. */
static int run_auto(const encode_args *a, ml_encoder_config *config, int auto_bounds)
{
    enum { MODES = 3 };
    static const ml_mode modes[MODES] = { ML_MODE_LIFTING, ML_MODE_MIXED, ML_MODE_BASIS };
    static const char *const names[MODES] = { "lifting", "mixed", "basis" };
    char err[CLI_ERR_SIZE], cand_err[MODES][CLI_ERR_SIZE];
    staged_output staged[MODES];
    file_sink sink[MODES];
    ml_encoder_config cfg[MODES];
    mode_candidate cand[MODES];
    const int to_stdout = strcmp(a->output, "-") == 0;
    char stdout_path[4096];
    const char *path = staging_path(a, "auto", stdout_path, sizeof stdout_path);
    int i, ok = 0, pick, result = CLI_EXIT_ERROR;
    uint64_t frames_in = 0;

    memset(staged, 0, sizeof staged);
    memset(sink, 0, sizeof sink);
    memset(cand, 0, sizeof cand);
    err[0] = 0;
    if (auto_bounds && scan_bounds(a, config, err, sizeof err) != 0)
        goto done;
    {
        /* the clip's length, where the input tells it (0: not known) */
        seq_reader *reader = NULL;
        if (open_input(a, config, &reader, err, sizeof err) == 0) frames_in = seq_reader_frame_count(reader);
        seq_reader_close(reader);
        err[0] = 0;
    }
    for (i = 0; i < MODES; i++) {
        cfg[i] = *config;
        cfg[i].mode = modes[i];
        cand[i].mode_name = names[i];
        cand_err[i][0] = 0;
        if (modes[i] == ML_MODE_MIXED) {
            /* its own search for a target; measured on the way */
            mixed_segment(a, &cfg[i]);
            if (frames_in >= 1 && frames_in <= ((uint64_t)cfg[i].segment_gops << cfg[i].levels)) {
                /* a clip of one segment: its one choice, lifting or basis at one
                 * slope, is what the two other candidates already measure (each
                 * at its own slope), so encoding it too only doubles the time */
                continue;
            }
            if (encode_mixed_search(a, &cfg[i], path, to_stdout || a->force, &staged[i], &sink[i], &cand[i],
                                    cand_err[i], sizeof cand_err[i]) != 0) {
                staged_output_abort(&staged[i]);
                memset(&cand[i], 0, sizeof cand[i]);
                cand[i].mode_name = names[i];
                continue;
            }
            if (cfg[i].target == ML_TARGET_RATE &&
                mode_bpvf(cand[i].bytes, cand[i].vertices, cand[i].frames) < 0.98 * cfg[i].target_value) {
                /* a rate the mixed mode cannot spend (its finest quality codes
                 * fewer bits): the rate asks for a finer stream than it gives */
                snprintf(cand_err[i], sizeof cand_err[i], "it codes no finer than %.4f bpvf, below the %g asked for",
                         mode_bpvf(cand[i].bytes, cand[i].vertices, cand[i].frames), cfg[i].target_value);
                staged_output_abort(&staged[i]);
                memset(&cand[i], 0, sizeof cand[i]);
                cand[i].mode_name = names[i];
                continue;
            }
            ok++;
            continue;
        }
        if (encode_candidate(a, &cfg[i], path, to_stdout || a->force, &staged[i], &sink[i], &cand[i].frames,
                             &cand[i].vertices, cand_err[i], sizeof cand_err[i]) != 0) {
            staged_output_abort(&staged[i]);
            continue;
        }
        cand[i].bytes = sink[i].bytes;
        cand[i].path = staged[i].temp_path;
        {
            /* the KG error of the stream's own decoded frames against the input */
            seq_reader *reader = NULL;
            if (open_input(a, &cfg[i], &reader, cand_err[i], sizeof cand_err[i]) != 0 ||
                mode_candidate_measure(&cand[i], reader, cfg[i].reorder, cfg[i].triangle_list, cand_err[i],
                                       sizeof cand_err[i]) != 0) {
                seq_reader_close(reader);
                staged_output_abort(&staged[i]);
                cand[i].path = NULL;
                continue;
            }
            seq_reader_close(reader);
        }
        cand[i].usable = 1;
        ok++;
    }
    if (!ok) {
        /* the lifting mode's failure is the one to explain: it takes any input */
        snprintf(err, sizeof err, "%s", cand_err[0][0] ? cand_err[0] : cand_err[1]);
        goto done;
    }
    {
        mode_target t;
        t.kind = a->rate ? MODE_TARGET_RATE : a->kg_error ? MODE_TARGET_KG : a->rmse ? MODE_TARGET_RMSE
                                                                        : MODE_TARGET_NONE;
        t.value = config->target_value;
        pick = mode_choose(cand, MODES, &t);
    }
    for (i = 0; i < MODES; i++)
        if (!cand[i].usable && cand_err[i][0])
            fprintf(stderr, "meshlift encode: note: --mode auto: the %s mode is left out: %s\n",
                    cand[i].mode_name, cand_err[i]);
    if (to_stdout) {
        if (copy_to_stdout(cand[pick].path, err, sizeof err) != 0) goto done;
    } else if (staged_output_commit(&staged[pick], err, sizeof err) != 0) {
        goto done;
    }
    print_summary(a, &cfg[pick], cand[pick].bytes, cand[pick].vertices, cand[pick].frames, &sink[pick]);
    mode_choice_print(to_stdout ? stderr : stdout, cand, MODES, pick);
    result = CLI_EXIT_OK;

done:
    if (result != CLI_EXIT_OK)
        cli_print_error(command_name, err);
    for (i = 0; i < MODES; i++) {
        if (sink[i].file) fclose(sink[i].file);
        staged_output_abort(&staged[i]);
    }
    return result;
}

/* Encodes once, into the output (staged, so a failure leaves no file behind). */
static int run_encode(const encode_args *a, ml_encoder_config *config, int auto_bounds)
{
    char err[CLI_ERR_SIZE];
    staged_output staged;
    file_sink sink;
    uint32_t frames = 0, vertices = 0;
    int got, result = CLI_EXIT_ERROR;
    int to_stdout = strcmp(a->output, "-") == 0;

    memset(&staged, 0, sizeof staged);
    memset(&sink, 0, sizeof sink);
    if (auto_bounds && scan_bounds(a, config, err, sizeof err) != 0)
        goto done;
    if (to_stdout) {
        /* A pipe cannot be staged: a failure leaves a stream the reader will find
         * truncated, which is the best a pipe allows. */
        sink.file = stdout;
    } else if (staged_output_begin(&staged, a->output, 0, a->force, err, sizeof err) != 0) {
        goto done;
    } else {
        sink.file = fopen(staged.temp_path, "wb");
    }
    if (!sink.file) {
        cli_set_error(err, sizeof err, "%s: cannot write the temporary file: %s", a->output,
                      strerror(errno));
        goto done;
    }
    if (encode_into(a, config, &sink, &frames, &vertices, err, sizeof err) != 0)
        goto done;
    got = to_stdout ? fflush(stdout) : fclose(sink.file);
    sink.file = NULL;
    if (got != 0) {
        cli_set_error(err, sizeof err, "%s: write error: %s", a->output, strerror(errno));
        goto done;
    }
    if (!to_stdout && staged_output_commit(&staged, err, sizeof err) != 0)
        goto done;
    print_summary(a, config, sink.bytes, vertices, frames, &sink);
    result = CLI_EXIT_OK;

done:
    if (result != CLI_EXIT_OK)
        cli_print_error(command_name, err);
    if (sink.file && sink.file != stdout)
        fclose(sink.file);
    staged_output_abort(&staged);
    return result;
}

/* Bytes of frames an encode keeps between the reads of its input. */
#define ENCODE_CACHE_BUDGET ((size_t)256 << 20)

/* The encode in the mode and way the options ask for. */
static int encode_dispatch(const encode_args *a, ml_encoder_config *config, int auto_bounds)
{
    /* --mode auto, the default for a file (not standard input) when the basis
     * mode can code it at all: lossy, rate-distortion allocation */
    if (a->mode ? strcmp(a->mode, "auto") == 0
                : strcmp(a->input, "-") != 0 && !a->lossless && config->allocation == ML_ALLOCATION_RD)
        return run_auto(a, config, auto_bounds);
    if (config->mode == ML_MODE_MIXED) {
        mixed_segment(a, config);
        /* --quality streams as any mode does, and so does a target in one pass
         * (standard input, --one-pass: each segment meets its share in the
         * library); on a file a target may be searched for, reading the input
         * once per try */
        if (config->target == ML_TARGET_QUALITY || a->one_pass || strcmp(a->input, "-") == 0)
            return run_encode(a, config, auto_bounds);
        return run_mixed(a, config, auto_bounds);
    }
    return run_encode(a, config, auto_bounds);
}

int cmd_encode(int argc, char **argv)
{
    encode_args a = {0};
    ml_encoder_config config;
    const char *positional[1];
    size_t count;
    int parsed, status, auto_bounds;
    cli_option options[] = {
        {"output", 'o', &a.output, NULL},
        {"quality", 0, &a.quality, NULL},
        {"rate", 0, &a.rate, NULL},
        {"kg-error", 0, &a.kg_error, NULL},
        {"rmse", 0, &a.rmse, NULL},
        {"two-pass", 0, NULL, &a.two_pass},
        {"one-pass", 0, NULL, &a.one_pass},
        {"allocation", 0, &a.allocation, NULL},
        {"lossless", 0, NULL, &a.lossless},
        {"mode", 0, &a.mode, NULL},
        {"filter", 0, &a.filter, NULL},
        {"levels", 0, &a.levels, NULL},
        {"segment", 0, &a.segment, NULL},
        {"bits", 0, &a.bits, NULL},
        {"bounds", 0, &a.bounds, NULL},
        {"fps", 0, &a.fps, NULL},
        {"topology", 0, &a.topology, NULL},
        {"reorder", 0, NULL, &a.reorder},
        {"reorder-triangles", 0, NULL, &a.reorder_triangles},
        {"force", 0, NULL, &a.force},
        {"animation", 0, &a.animation, NULL},
        {"scene", 0, &a.scene, NULL},
        {"keep-normals", 0, NULL, &a.keep_normals},
        {"mesh", 0, &a.mesh, NULL},
    };

    parsed = cli_parse_args(command_name, argc, argv, options, sizeof options / sizeof options[0],
                            positional, 1, &count);
    if (parsed == CLI_ARGS_HELP) {
        print_usage(stdout);
        return CLI_EXIT_OK;
    }
    if (parsed != CLI_ARGS_OK)
        return CLI_EXIT_USAGE;
    if (count != 1)
        return cli_usage_error(command_name, "expected one input (an OBJ folder, .pc2, .obj, .mlf, "
                               ".gltf or .glb)");
    a.input = positional[0];
    if (!a.output)
        return cli_usage_error(command_name, "missing the output: -o OUT.mlf");
    if (strcmp(a.output, "-") == 0 && isatty(STDOUT_FILENO))
        return cli_usage_error(command_name, "-o - writes a binary stream to standard output, "
                               "which is a terminal here; redirect it or name a file");

    if (strcmp(a.input, "-") != 0 && gltf_is_gltf_path(a.input)) {
        if (a.reorder)
            return cli_usage_error(command_name, "--reorder is not available for glTF input: the "
                                   "parts table, UVs and normals stored with the stream refer to "
                                   "the vertices in their input order");
        if (a.reorder_triangles)
            return cli_usage_error(command_name, "--reorder-triangles is not available for glTF "
                                   "input: the parts table stored with the stream gives each "
                                   "primitive as a range of the triangles in their input order");
    } else if (a.animation || a.scene || a.keep_normals) {
        return cli_usage_error(command_name, "--animation, --scene and --keep-normals are for glTF "
                               "input (.gltf, .glb)");
    }
    ml_encoder_config_default(&config);
    status = configure(&a, &config, &auto_bounds);
    if (status != CLI_EXIT_OK)
        return status;
    /* A quality target on a file: two passes by default, since the slope found over
     * the whole sequence meets it with the fewest bits (streaming estimates the slope
     * as GOPs arrive, up to 5% more bits). A rate target streams by default: per GOP on
     * the real coded size it lands within 1%, two passes within 3%. Standard input
     * can only stream. */
    if ((a.kg_error || a.rmse) && !a.one_pass && strcmp(a.input, "-") != 0)
        a.two_pass = 1;
    /* the frames of an OBJ folder are kept for the later reads (frame_cache.h): without
     * memory for the cache the input is read from its files each time */
    if (a.mesh) {
        /* the encoder names its connectivity; this command's own decodes (--mode
         * auto's measurement, an .mlf input of the mesh) need it too */
        char err[CLI_ERR_SIZE];
        ml_mesh *mesh = NULL;
        if (mesh_file_load(a.mesh, &mesh, err, sizeof err) != 0) {
            cli_print_error(command_name, err);
            return CLI_EXIT_ERROR;
        }
        config.mesh = mesh;
        mlf_source_use_mesh(mesh);
    }
    a.cache = frame_cache_create(ENCODE_CACHE_BUDGET);
    status = encode_dispatch(&a, &config, auto_bounds);
    frame_cache_free(a.cache);
    mlf_source_use_mesh(NULL);
    ml_mesh_destroy((ml_mesh *)config.mesh);
    return status;
}
