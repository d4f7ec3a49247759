/* meshlift info: describes a stream. The whole stream is decoded, so a stream that
 * info reports on is known to be valid; the chunk list comes from the decoder's
 * on_chunk callback, which sees every verified chunk in order. */
#include "cli_common.h"
#include "commands.h"
#include "json_out.h"
#include "meshlift.h"
#include "ml_names.h"
#include "mlf_source.h"
#include "mesh_file.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const command_name = "info";

static const char usage[] =
    "Usage: meshlift info IN.mlf [--json]\n"
    "\n"
    "Prints the header of a meshlift stream (IN may be '-' for standard input), how\n"
    "its connectivity is coded (valence coding or the triangle-list fallback, its bytes\n"
    "and bits per vertex, the permutation to the input order if present, and its name:\n"
    "the size and hash a clip encoded with --mesh of it carries), its chunks,\n"
    "the bytes of each GOP, the seek points (each segment's first frame and byte\n"
    "offset), the total size and the bits per vertex per frame.\n"
    "The stream is decoded completely to check it; the decoder's peak memory in that\n"
    "decode is reported too (what ml_decoder_config.max_memory_bytes must allow).\n"
    "\n"
    "Options:\n"
    "  --json              machine-readable output\n"
    "  --mesh FILE         the stream whose connectivity IN names (IN encoded with\n"
    "                      --mesh: CONN method 2)\n"
    "  -h, --help          show this help\n";

typedef struct chunk_entry {
    char type[4];
    uint64_t offset;
    uint32_t payload_size;
    uint32_t frames_before;   /* frames decoded before the chunk was read */
} chunk_entry;

typedef struct chunk_list {
    chunk_entry *items;
    size_t count, capacity;
    int out_of_memory;
    const uint32_t *frames_now; /* the frames decoded so far, or NULL */
} chunk_list;

static void record_chunk(void *user, const char type[4], uint64_t offset, uint32_t payload_size)
{
    chunk_list *list = user;
    if (list->out_of_memory)
        return;
    if (list->count == list->capacity) {
        size_t grown = list->capacity ? 2 * list->capacity : 64;
        chunk_entry *bigger = realloc(list->items, grown * sizeof *bigger);
        if (!bigger) {
            list->out_of_memory = 1;
            return;
        }
        list->items = bigger;
        list->capacity = grown;
    }
    memcpy(list->items[list->count].type, type, 4);
    list->items[list->count].offset = offset;
    list->items[list->count].payload_size = payload_size;
    list->items[list->count].frames_before = list->frames_now ? *list->frames_now : 0;
    list->count++;
}

/* A chunk's full size (header, payload, CRC) is the distance to the next one. */
static uint64_t chunk_bytes(const chunk_list *list, size_t i, uint64_t total)
{
    uint64_t end = i + 1 < list->count ? list->items[i + 1].offset : total;
    return end >= list->items[i].offset ? end - list->items[i].offset : 0;
}

static int is_gop(const chunk_entry *c)
{
    return memcmp(c->type, "GOPD", 4) == 0 || memcmp(c->type, "BSEG", 4) == 0;
}

static const char *mode_text(ml_mode m)
{
    return m == ML_MODE_BASIS ? "basis" : m == ML_MODE_MIXED ? "mixed" : "lifting";
}

/* What the mode means for latency (spec/format.md sections 11 and 14). */
static const char *latency_text(ml_mode m)
{
    if (m == ML_MODE_MIXED)
        return "one segment: the encoder codes each segment both ways once its last frame is in and "
               "writes the better; the decoder gives a basis segment's first frame once its chunk is "
               "in, a lifting segment's frames as the inverse transform completes them";
    return m == ML_MODE_BASIS
         ? "one segment: the encoder writes a segment's BSEG chunk after its last frame, and the "
           "decoder gives the segment's first frame once the whole chunk is in"
         : "a few GOPs: the encoder writes a GOP's chunk once its coefficients are final, and the "
           "decoder gives frames as the inverse transform completes them";
}

static void printable_type(const chunk_entry *c, char out[5])
{
    int i;
    for (i = 0; i < 4; i++)
        out[i] = (c->type[i] >= 0x20 && c->type[i] < 0x7f) ? c->type[i] : '?';
    out[4] = '\0';
}

static const char *filter_text(ml_filter f)
{
    const char *name = ml_filter_name(f);
    return name ? name : "unknown";
}

typedef struct stream_summary {
    const char *name;
    const ml_stream_info *info;
    uint32_t frames;
    uint64_t total_bytes;
    double bpvf;
    ml_conn_info conn;
    uint64_t decoder_peak;    /* bytes, ml_decoder_peak_memory after the whole stream */
    ml_conn_name conn_name;
} stream_summary;

/* Connectivity bits per vertex of the CONN chunk, without and with the permutation. */
static double conn_bpv(const stream_summary *s, uint32_t bytes)
{
    return s->info->vertex_count ? 8.0 * (double)bytes / (double)s->info->vertex_count : 0.0;
}

static void print_connectivity_text(const stream_summary *s)
{
    const ml_conn_info *c = &s->conn;
    uint32_t coded = c->payload_bytes - c->permutation_bytes;
    if (c->method == ML_CONN_METHOD_EXTERNAL) {
        /* decoded with --mesh: the description is the named stream's */
        printf("connectivity: another stream's (CONN method 2, %lu bytes: the --mesh stream's, named by its "
               "size and hash)\n", (unsigned long)c->payload_bytes);
        printf("connectivity name: %lu bytes, FNV-1a hash %016llx (the CONN payload of the stream it needs)\n",
               (unsigned long)s->conn_name.payload_bytes, (unsigned long long)s->conn_name.hash);
        printf("permutation: %s\n", c->has_permutation && c->triangles_reordered
                                        ? "in the named stream (vertices in the input order, triangles in the coder's order)"
                                    : c->has_permutation ? "in the named stream (vertices and triangles in the input order)"
                                    : c->traversal_order ? "none (vertices and triangles in the coder's traversal order)"
                                                         : "none (the triangle list keeps the input order)");
        return;
    }
    if (c->method == ML_CONN_METHOD_VALENCE)
        printf("connectivity: valence coding (CONN method 1), %lu bytes, %.4f bits per vertex\n",
               (unsigned long)coded, conn_bpv(s, coded));
    else
        printf("connectivity: triangle list (CONN method 0: the fallback for meshes the valence "
               "coder cannot take), %lu bytes, %.4f bits per vertex\n", (unsigned long)coded,
               conn_bpv(s, coded));
    if (c->has_permutation && c->triangles_reordered)
        printf("permutation: %lu bytes, %.4f bits per vertex (vertices in the input order, triangles in the "
               "coder's order)\n", (unsigned long)c->permutation_bytes, conn_bpv(s, c->permutation_bytes));
    else if (c->has_permutation)
        printf("permutation: %lu bytes, %.4f bits per vertex (vertices and triangles in the input order)\n",
               (unsigned long)c->permutation_bytes, conn_bpv(s, c->permutation_bytes));
    else if (c->traversal_order)
        printf("permutation: none (vertices and triangles in the coder's traversal order)\n");
    else
        printf("permutation: none (the triangle list keeps the input order)\n");
    printf("connectivity name: %lu bytes, FNV-1a hash %016llx (what a clip encoded with --mesh of this "
           "stream names, CONN method 2)\n", (unsigned long)s->conn_name.payload_bytes,
           (unsigned long long)s->conn_name.hash);
}

/* The stream's seek points: each segment's first frame and the byte offset to seek
 * to (right after the critical chunk before its first GOPD, so padding in between is
 * read). Calls fn for each; returns how many. */
static size_t seek_points(const stream_summary *s, const chunk_list *chunks,
                          void (*fn)(void *user, size_t i, uint64_t frame, uint64_t offset), void *user)
{
    const uint64_t K = s->info->segment_gops, G = (uint64_t)1 << s->info->levels;
    const int mixed = s->info->mode == ML_MODE_MIXED;
    uint64_t after_critical = 8, gop = 0;
    size_t i, n = 0;
    for (i = 0; i < chunks->count; i++) {
        const chunk_entry *c = &chunks->items[i];
        if (memcmp(c->type, "BSEG", 4) == 0) {
            /* every BSEG starts a segment (the mixed mode's lifting run restarts) */
            if (fn) fn(user, n, c->frames_before, after_critical);
            n++;
            gop = 0;
        } else if (is_gop(c)) {
            if (gop == 0 || (K && gop % K == 0)) {
                /* the mixed mode's lifting segments have K GOPs but the last, and the
                 * decoder has given every earlier frame when a segment's first GOP
                 * is read (it reads no byte while a frame waits) */
                if (fn) fn(user, n, mixed ? c->frames_before : gop * G, after_critical);
                n++;
            }
            gop++;
        }
        if (c->type[0] >= 'A' && c->type[0] <= 'Z')
            after_critical = c->offset + 12 + c->payload_size;
    }
    return n;
}

static void seek_point_text(void *user, size_t i, uint64_t frame, uint64_t offset)
{
    (void)user;
    printf("%s frame %llu at byte %llu", i ? "," : "", (unsigned long long)frame, (unsigned long long)offset);
}

static const char *segment_kind_at(const chunk_list *chunks, uint64_t offset);

/* user: the chunk list, for each segment's kind */
static void seek_point_json(void *user, size_t i, uint64_t frame, uint64_t offset)
{
    printf("%s{\"first_frame\": %llu, \"offset\": %llu, \"segment_mode\": \"%s\"}", i ? ", " : "",
           (unsigned long long)frame, (unsigned long long)offset, segment_kind_at((const chunk_list *)user, offset));
}

/* Each segment's kind and first frame (for the mixed mode, whose segments differ):
 * one line per seek point. */
static const char *segment_kind_at(const chunk_list *chunks, uint64_t offset)
{
    size_t i;
    for (i = 0; i < chunks->count; i++)
        if (chunks->items[i].offset >= offset && is_gop(&chunks->items[i]))
            return memcmp(chunks->items[i].type, "BSEG", 4) == 0 ? "basis" : "lifting";
    return "?";
}

static void segment_line(void *user, size_t i, uint64_t frame, uint64_t offset)
{
    printf("segment %lu: %s, from frame %llu\n", (unsigned long)i, segment_kind_at((const chunk_list *)user, offset),
           (unsigned long long)frame);
}

static void print_text(const stream_summary *s, const chunk_list *chunks)
{
    const ml_stream_info *in = s->info;
    size_t i, gops = 0;
    char type[5];

    printf("file: %s\n", s->name);
    printf("format version: %lu\n", (unsigned long)in->format_version);
    printf("vertices: %lu\n", (unsigned long)in->vertex_count);
    printf("triangles: %lu\n", (unsigned long)in->triangle_count);
    printf("fps: %lu/%lu", (unsigned long)in->fps_num, (unsigned long)in->fps_den);
    if (in->fps_den != 0)
        printf(" (%.6g)", (double)in->fps_num / (double)in->fps_den);
    printf("\n");
    printf("frames: %lu", (unsigned long)s->frames);
    if (in->frame_count == 0)
        printf(" (not in the header)");
    else if (in->frame_count != s->frames)
        printf(" (header says %lu)", (unsigned long)in->frame_count);
    printf("\n");
    printf("mode: %s\n", mode_text(in->mode));
    printf("latency: %s\n", latency_text(in->mode));
    printf("filter: %s%s\n", filter_text(in->filter), in->mode == ML_MODE_BASIS ? " (not used by the basis mode)" : "");
    printf("levels: %lu\n", (unsigned long)in->levels);
    printf("segment GOPs: %lu\n", (unsigned long)in->segment_gops);
    printf("grid bits: %lu\n", (unsigned long)in->grid_bits);
    printf("grid origin: %.9g %.9g %.9g\n", in->grid_origin[0], in->grid_origin[1],
           in->grid_origin[2]);
    printf("grid step: %.9g\n", in->grid_step);
    print_connectivity_text(s);
    printf("chunks: %lu\n", (unsigned long)chunks->count);
    for (i = 0; i < chunks->count; i++) {
        const chunk_entry *c = &chunks->items[i];
        printable_type(c, type);
        printf("  %s offset %llu payload %lu bytes %llu\n", type, (unsigned long long)c->offset,
               (unsigned long)c->payload_size,
               (unsigned long long)chunk_bytes(chunks, i, s->total_bytes));
    }
    for (i = 0; i < chunks->count; i++)
        if (is_gop(&chunks->items[i]))
            printf("%s %lu: %llu bytes\n", in->mode == ML_MODE_BASIS ? "segment" : "GOP", (unsigned long)gops++,
                   (unsigned long long)chunk_bytes(chunks, i, s->total_bytes));
    if (in->mode == ML_MODE_MIXED) seek_points(s, chunks, segment_line, (void *)chunks);
    printf("seek points (segment starts, for decode --frames and ml_decoder_seek): %lu:",
           (unsigned long)seek_points(s, chunks, NULL, NULL));
    seek_points(s, chunks, seek_point_text, NULL);
    printf("\n");
    printf("total bytes: %llu\n", (unsigned long long)s->total_bytes);
    printf("bpvf: %.4f\n", s->bpvf);
    printf("decoder peak memory: %llu bytes (this decode, the stream read in pieces of %u bytes; "
           "what max_memory_bytes must allow)\n", (unsigned long long)s->decoder_peak, (unsigned)MLF_SOURCE_BLOCK);
}

static void print_json(const stream_summary *s, const chunk_list *chunks)
{
    const ml_stream_info *in = s->info;
    const char *filter = ml_filter_name(in->filter);
    size_t i;
    int first = 1;

    printf("{\n  \"file\": ");
    json_string(stdout, s->name);
    printf(",\n  \"format_version\": %lu", (unsigned long)in->format_version);
    printf(",\n  \"vertices\": %lu", (unsigned long)in->vertex_count);
    printf(",\n  \"triangles\": %lu", (unsigned long)in->triangle_count);
    printf(",\n  \"fps_num\": %lu,\n  \"fps_den\": %lu,\n  \"fps\": ",
           (unsigned long)in->fps_num, (unsigned long)in->fps_den);
    json_number(stdout, in->fps_den ? (double)in->fps_num / (double)in->fps_den : 0.0);
    printf(",\n  \"frames\": %lu", (unsigned long)s->frames);
    printf(",\n  \"header_frame_count\": %lu", (unsigned long)in->frame_count);
    printf(",\n  \"mode\": ");
    json_string(stdout, mode_text(in->mode));
    printf(",\n  \"latency\": ");
    json_string(stdout, in->mode == ML_MODE_LIFTING ? "a few GOPs" : "one segment");
    printf(",\n  \"filter\": ");
    if (filter)
        json_string(stdout, filter);
    else
        printf("null");
    printf(",\n  \"levels\": %lu", (unsigned long)in->levels);
    printf(",\n  \"segment_gops\": %lu", (unsigned long)in->segment_gops);
    printf(",\n  \"grid_bits\": %lu", (unsigned long)in->grid_bits);
    printf(",\n  \"grid_origin\": [");
    for (i = 0; i < 3; i++) {
        json_number(stdout, in->grid_origin[i]);
        if (i < 2)
            printf(", ");
    }
    printf("],\n  \"grid_step\": ");
    json_number(stdout, in->grid_step);
    printf(",\n  \"chunks\": [");
    for (i = 0; i < chunks->count; i++) {
        const chunk_entry *c = &chunks->items[i];
        printf("%s\n    {\"type\": ", i ? "," : "");
        json_bytes(stdout, c->type, 4);
        printf(", \"offset\": %llu, \"payload_size\": %lu, \"bytes\": %llu}",
               (unsigned long long)c->offset, (unsigned long)c->payload_size,
               (unsigned long long)chunk_bytes(chunks, i, s->total_bytes));
    }
    printf("%s],\n  \"gop_bytes\": [", chunks->count ? "\n  " : "");
    for (i = 0; i < chunks->count; i++)
        if (is_gop(&chunks->items[i])) {
            printf("%s%llu", first ? "" : ", ",
                   (unsigned long long)chunk_bytes(chunks, i, s->total_bytes));
            first = 0;
        }
    printf("],\n  \"seek_points\": [");
    seek_points(s, chunks, seek_point_json, (void *)chunks);
    printf("],\n  \"total_bytes\": %llu", (unsigned long long)s->total_bytes);
    printf(",\n  \"bpvf\": ");
    json_number(stdout, s->bpvf);
    printf(",\n  \"decoder_peak_bytes\": %llu", (unsigned long long)s->decoder_peak);
    printf(",\n  \"connectivity\": {\"method\": \"%s\", \"bytes\": %lu, \"bits_per_vertex\": ",
           s->conn.method == ML_CONN_METHOD_EXTERNAL ? "external"
           : s->conn.method == ML_CONN_METHOD_VALENCE ? "valence" : "triangle_list",
           (unsigned long)(s->conn.payload_bytes - s->conn.permutation_bytes));
    json_number(stdout, conn_bpv(s, s->conn.payload_bytes - s->conn.permutation_bytes));
    printf(", \"permutation\": %s, \"permutation_bytes\": %lu, \"permutation_bits_per_vertex\": ",
           s->conn.has_permutation ? "true" : "false", (unsigned long)s->conn.permutation_bytes);
    json_number(stdout, conn_bpv(s, s->conn.permutation_bytes));
    printf(", \"traversal_order\": %s, \"triangles_reordered\": %s", s->conn.traversal_order ? "true" : "false",
           s->conn.triangles_reordered ? "true" : "false");
    printf(", \"name\": {\"bytes\": %lu, \"fnv1a64\": \"%016llx\"}", (unsigned long)s->conn_name.payload_bytes,
           (unsigned long long)s->conn_name.hash);
    printf("}");
    printf("\n}\n");
}

static int run_info(const char *input, int json)
{
    char err[CLI_ERR_SIZE];
    chunk_list chunks;
    mlf_source *source = NULL;
    stream_summary summary;
    float *xyz = NULL;
    int got, result = CLI_EXIT_ERROR;

    memset(&chunks, 0, sizeof chunks);
    memset(&summary, 0, sizeof summary);
    summary.name = cli_display_name(input);
    if (mlf_source_open(input, record_chunk, &chunks, &source, err, sizeof err) != 0)
        goto done;
    summary.info = mlf_source_info(source);
    mlf_source_connectivity(source, &summary.conn);
    mlf_source_conn_name(source, &summary.conn_name);
    xyz = malloc(3 * sizeof(float) * (size_t)summary.info->vertex_count);
    if (!xyz) {
        cli_set_error(err, sizeof err, "%s: out of memory", summary.name);
        goto done;
    }
    chunks.frames_now = &summary.frames;
    while ((got = mlf_source_next(source, xyz, err, sizeof err)) == 1)
        summary.frames++;
    if (got < 0)
        goto done;
    if (chunks.out_of_memory) {
        cli_set_error(err, sizeof err, "%s: out of memory for the chunk list", summary.name);
        goto done;
    }
    summary.total_bytes = mlf_source_bytes_read(source);
    summary.decoder_peak = mlf_source_decoder_peak_memory(source);
    summary.bpvf = summary.frames ? 8.0 * (double)summary.total_bytes /
                   ((double)summary.info->vertex_count * (double)summary.frames) : 0.0;
    if (json)
        print_json(&summary, &chunks);
    else
        print_text(&summary, &chunks);
    result = CLI_EXIT_OK;

done:
    if (result != CLI_EXIT_OK)
        cli_print_error(command_name, err);
    mlf_source_close(source);
    free(chunks.items);
    free(xyz);
    return result;
}

int cmd_info(int argc, char **argv)
{
    int json = 0;
    const char *positional[1];
    size_t count;
    int parsed;
    const char *mesh_path = NULL;
    ml_mesh *mesh = NULL;
    char err[CLI_ERR_SIZE];
    int status;
    cli_option options[] = {
        {"json", 0, NULL, &json},
        {"mesh", 0, &mesh_path, NULL},
    };

    parsed = cli_parse_args(command_name, argc, argv, options, sizeof options / sizeof options[0],
                            positional, 1, &count);
    if (parsed == CLI_ARGS_HELP) {
        fputs(usage, stdout);
        return CLI_EXIT_OK;
    }
    if (parsed != CLI_ARGS_OK)
        return CLI_EXIT_USAGE;
    if (count != 1)
        return cli_usage_error(command_name, "expected one input stream (a .mlf file or '-')");
    if (mesh_path && mesh_file_load(mesh_path, &mesh, err, sizeof err) != 0) {
        cli_print_error(command_name, err);
        return CLI_EXIT_ERROR;
    }
    mlf_source_use_mesh(mesh);
    status = run_info(positional[0], json);
    mlf_source_use_mesh(NULL);
    ml_mesh_destroy(mesh);
    return status;
}
