/* meshlift decode: pulls frames from a stream as the bytes arrive and writes each
 * one as it comes, so decoding from a pipe streams. The output is staged and only
 * appears under its name if the whole stream decoded. */
#include "cli_common.h"
#include "commands.h"
#include "gltf_io.h"
#include "progress.h"
#include "seq_reader.h"
#include "seq_writer.h"
#include "mesh_file.h"
#include "mlf_source.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const command_name = "decode";

static const char usage[] =
    "Usage: meshlift decode IN.mlf -o OUT [--force]\n"
    "\n"
    "Decompresses a meshlift stream; IN may be '-' for standard input. OUT ending in\n"
    ".pc2 is written as a PC2 point cache; OUT ending in .glb or .gltf as glTF 2.0\n"
    "(binary, or JSON with the buffer embedded): the parts of a stream encoded from\n"
    "glTF as meshes with their materials and UVs (else one mesh), every frame a morph\n"
    "target, played by a STEP weight animation at the stream's frame rate; any other\n"
    "name as a folder of OBJ frames (frame_000000.obj, ...). Other inputs that\n"
    "'encode' accepts are converted.\n"
    "\n"
    "Options:\n"
    "  -o, --output OUT    the folder, .pc2, .glb or .gltf file to write (required)\n"
    "  --force             replace OUT if it exists\n"
    "  --frames A:B        only frames A to B (0-based, inclusive; 'A:' to the end); a\n"
    "                      file is entered at the segment holding A (seeking)\n"
    "  --resilient         go on past damaged data (CRC mismatch, garbled chunks): skip to\n"
    "                      the next segment, report each damage and the frames lost on\n"
    "                      standard error, write every frame (a lost one as the nearest\n"
    "                      decoded frame) and exit with status 3 if any was lost\n"
    "  --mesh FILE         the stream whose connectivity IN names (IN was encoded with\n"
    "                      --mesh FILE: CONN method 2); any clip of that mesh encoded\n"
    "                      with the same order options serves\n"
    "  --animation A, --scene N, --fps F, --keep-normals\n"
    "                      for glTF input, as for 'encode'\n"
    "  -h, --help          show this help\n";

typedef struct decode_args {
    const char *input, *output, *animation, *scene, *fps, *frames, *mesh;
    int force, keep_normals, resilient;
} decode_args;

/* The exit status of a decode that wrote its output. */
static int decoded_status(const decode_args *a, const seq_reader *reader)
{
    const uint32_t lost = seq_reader_frames_lost(reader);
    if (lost == 0)
        return CLI_EXIT_OK;
    fprintf(stderr, "meshlift decode: %s: %lu frames lost to damage, replaced by their nearest decoded "
            "frames\n", cli_display_name(a->input), (unsigned long)lost);
    return CLI_EXIT_DAMAGED;
}

/* Application chunks arrive while the reader opens and decodes; a glTF writer
 * created after the reader gets them through this buffer. */
typedef struct chunk_store {
    struct stored_chunk { char type[4]; unsigned char *data; uint32_t size; } *items;
    size_t count;
    int failed;
} chunk_store;

static int store_chunk(void *user, const char type[4], const void *payload, uint32_t size)
{
    chunk_store *st = user;
    struct stored_chunk *grown = realloc(st->items, (st->count + 1) * sizeof *grown);
    if (!grown) {
        st->failed = 1;
        return 1;
    }
    st->items = grown;
    memcpy(grown[st->count].type, type, 4);
    grown[st->count].data = malloc(size ? size : 1);
    if (!grown[st->count].data) {
        st->failed = 1;
        return 1;
    }
    if (size)
        memcpy(grown[st->count].data, payload, size);
    grown[st->count].size = size;
    st->count++;
    return 0;
}

static void free_chunks(chunk_store *st)
{
    size_t i;
    for (i = 0; i < st->count; i++)
        free(st->items[i].data);
    free(st->items);
}

/* Decoding to glTF: every frame is held until the end (the file is written at once). */
static int run_decode_gltf(const decode_args *a, const seq_reader_options *options,
                           chunk_store *store)
{
    char err[CLI_ERR_SIZE];
    seq_reader *reader = NULL;
    gltf_writer *writer = NULL;
    float *xyz = NULL;
    const uint32_t *triangles;
    uint32_t vertices, triangle_count, frames, num = 30, den = 1;
    int got, result = CLI_EXIT_ERROR;
    size_t i;
    progress prog;

    if (seq_reader_open_ex(a->input, NULL, 0, options, &reader, err, sizeof err) != 0)
        goto done;
    vertices = seq_reader_vertex_count(reader);
    triangles = seq_reader_triangles(reader, &triangle_count);
    seq_reader_fps(reader, &num, &den);
    xyz = malloc(3 * sizeof(float) * (size_t)vertices);
    if (!xyz) {
        cli_set_error(err, sizeof err, "%s: out of memory", cli_display_name(a->input));
        goto done;
    }
    if (gltf_writer_open(a->output, a->force, vertices, triangles, triangle_count, num, den, &writer,
                         err, sizeof err) != 0)
        goto done;
    progress_begin(&prog, "decoding");
    while ((got = seq_reader_next(reader, xyz, err, sizeof err)) == 1) {
        if (gltf_writer_frame(writer, xyz, err, sizeof err) != 0) {
            got = -1;
            break;
        }
        progress_update(&prog, seq_reader_frames_read(reader), seq_reader_frame_count(reader));
    }
    progress_end(&prog);
    if (got < 0)
        goto done;
    if (store->failed) {
        cli_set_error(err, sizeof err, "%s: out of memory", cli_display_name(a->input));
        goto done;
    }
    for (i = 0; i < store->count; i++)
        gltf_writer_chunk(writer, store->items[i].type, store->items[i].data, store->items[i].size);
    frames = gltf_writer_frames_written(writer);
    got = gltf_writer_finish(writer, err, sizeof err);
    writer = NULL;
    if (got != 0)
        goto done;
    printf("%s: %lu frames, %lu vertices\n", a->output, (unsigned long)frames, (unsigned long)vertices);
    result = decoded_status(a, reader);
done:
    if (result != CLI_EXIT_OK && result != CLI_EXIT_DAMAGED)
        cli_print_error(command_name, err);
    gltf_writer_abort(writer);
    seq_reader_close(reader);
    free(xyz);
    return result;
}

static int run_decode(const decode_args *a, const seq_reader_options *options)
{
    const char *input = a->input, *output = a->output;
    int force = a->force;
    char err[CLI_ERR_SIZE];
    seq_reader *reader = NULL;
    seq_writer *writer = NULL;
    float *xyz = NULL;
    const uint32_t *triangles;
    uint32_t vertices, triangle_count, frames;
    int got, result = CLI_EXIT_ERROR;
    progress prog;

    /* Faces are optional so a .pc2 can be converted to another .pc2. */
    if (seq_reader_open_ex(input, NULL, SEQ_READER_FACES_OPTIONAL, options, &reader, err,
                           sizeof err) != 0)
        goto done;
    vertices = seq_reader_vertex_count(reader);
    triangles = seq_reader_triangles(reader, &triangle_count);
    xyz = malloc(3 * sizeof(float) * (size_t)vertices);
    if (!xyz) {
        cli_set_error(err, sizeof err, "%s: out of memory", cli_display_name(input));
        goto done;
    }
    if (seq_writer_open(output, force, vertices, triangles, triangle_count, &writer, err,
                        sizeof err) != 0)
        goto done;

    progress_begin(&prog, "decoding");
    while ((got = seq_reader_next(reader, xyz, err, sizeof err)) == 1) {
        if (seq_writer_frame(writer, xyz, err, sizeof err) != 0) {
            got = -1;
            break;
        }
        progress_update(&prog, seq_reader_frames_read(reader), seq_reader_frame_count(reader));
    }
    progress_end(&prog);
    if (got < 0)
        goto done;
    frames = seq_writer_frames_written(writer);
    got = seq_writer_finish(writer, err, sizeof err);
    writer = NULL;
    if (got != 0)
        goto done;
    printf("%s: %lu frames, %lu vertices\n", output, (unsigned long)frames, (unsigned long)vertices);
    result = decoded_status(a, reader);

done:
    if (result != CLI_EXIT_OK && result != CLI_EXIT_DAMAGED)
        cli_print_error(command_name, err);
    seq_writer_abort(writer);
    seq_reader_close(reader);
    free(xyz);
    return result;
}

int cmd_decode(int argc, char **argv)
{
    decode_args a;
    const char *positional[1];
    size_t count;
    int parsed, status;
    gltf_import_options gltf;
    seq_reader_options reader_options;
    chunk_store store;
    ml_mesh *mesh = NULL;
    cli_option options[] = {
        {"output", 'o', &a.output, NULL},
        {"force", 0, NULL, &a.force},
        {"animation", 0, &a.animation, NULL},
        {"scene", 0, &a.scene, NULL},
        {"fps", 0, &a.fps, NULL},
        {"keep-normals", 0, NULL, &a.keep_normals},
        {"resilient", 0, NULL, &a.resilient},
        {"frames", 0, &a.frames, NULL},
        {"mesh", 0, &a.mesh, NULL},
    };
    memset(&a, 0, sizeof a);
    memset(&gltf, 0, sizeof gltf);
    memset(&reader_options, 0, sizeof reader_options);
    memset(&store, 0, sizeof store);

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
    a.input = positional[0];
    if (!a.output)
        return cli_usage_error(command_name, "missing the output: -o OUT (a folder, .pc2, .glb or "
                               ".gltf file)");
    if (strcmp(a.output, "-") == 0)
        return cli_usage_error(command_name, "frames cannot be written to standard output; "
                               "name a folder, .pc2, .glb or .gltf file");
    if ((a.animation || a.scene || a.fps || a.keep_normals) &&
        (strcmp(a.input, "-") == 0 || !gltf_is_gltf_path(a.input)))
        return cli_usage_error(command_name, "--animation, --scene, --fps and --keep-normals are "
                               "for glTF input (.gltf, .glb)");
    if (a.fps && cli_parse_fps(a.fps, &gltf.fps_num, &gltf.fps_den) != 0)
        return cli_usage_error(command_name, "--fps must be a positive rate such as 30, 29.97 or "
                               "30000/1001, not '%s'", a.fps);
    gltf.animation = a.animation;
    gltf.scene = a.scene;
    gltf.keep_normals = a.keep_normals;
    reader_options.gltf = &gltf;
    reader_options.resilient = a.resilient;
    if (a.frames) {
        char *end;
        unsigned long first, last = 0xFFFFFFFFul;
        if (gltf_is_gltf_path(a.input) || !(cli_has_extension(a.input, ".mlf") || strcmp(a.input, "-") == 0))
            return cli_usage_error(command_name, "--frames is for meshlift streams (.mlf or '-')");
        first = strtoul(a.frames, &end, 10);
        if (end == a.frames || *end != ':' || first > 0xFFFFFFFEul)
            return cli_usage_error(command_name, "--frames takes A:B or A: (frame numbers from 0), not '%s'", a.frames);
        if (end[1] != 0) {
            char *end2;
            last = strtoul(end + 1, &end2, 10);
            if (*end2 != 0 || last < first || last > 0xFFFFFFFEul)
                return cli_usage_error(command_name, "--frames A:B needs A <= B, not '%s'", a.frames);
        }
        reader_options.has_range = 1;
        reader_options.first_frame = (uint32_t)first;
        reader_options.last_frame = (uint32_t)last;
    }
    if (a.mesh) {
        char err[CLI_ERR_SIZE];
        if (mesh_file_load(a.mesh, &mesh, err, sizeof err) != 0) {
            cli_print_error(command_name, err);
            return CLI_EXIT_ERROR;
        }
        mlf_source_use_mesh(mesh);
    }
    if (cli_has_extension(a.output, ".glb") || cli_has_extension(a.output, ".gltf")) {
        reader_options.on_ancillary = store_chunk;
        reader_options.ancillary_user = &store;
        status = run_decode_gltf(&a, &reader_options, &store);
        free_chunks(&store);
    } else {
        status = run_decode(&a, &reader_options);
    }
    mlf_source_use_mesh(NULL);
    ml_mesh_destroy(mesh);
    return status;
}
