/* meshlift decode: pulls frames from a stream as the bytes arrive and writes each
 * one as it comes, so decoding from a pipe streams. The output is staged and only
 * appears under its name if the whole stream decoded. */
#include "cli_common.h"
#include "commands.h"
#include "progress.h"
#include "seq_reader.h"
#include "seq_writer.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const command_name = "decode";

static const char usage[] =
    "Usage: meshlift decode IN.mlf -o OUT [--force]\n"
    "\n"
    "Decompresses a meshlift stream; IN may be '-' for standard input. OUT ending in\n"
    ".pc2 is written as a PC2 point cache, any other name as a folder of OBJ frames\n"
    "(frame_000000.obj, ...). Other inputs that 'encode' accepts are converted.\n"
    "\n"
    "Options:\n"
    "  -o, --output OUT    the folder or .pc2 file to write (required)\n"
    "  --force             replace OUT if it exists\n"
    "  -h, --help          show this help\n";

static int run_decode(const char *input, const char *output, int force)
{
    char err[CLI_ERR_SIZE];
    seq_reader *reader = NULL;
    seq_writer *writer = NULL;
    float *xyz = NULL;
    const uint32_t *triangles;
    uint32_t vertices, triangle_count, frames;
    int got, result = CLI_EXIT_ERROR;
    progress prog;

    /* Faces are optional so a .pc2 can be converted to another .pc2. */
    if (seq_reader_open(input, NULL, SEQ_READER_FACES_OPTIONAL, &reader, err, sizeof err) != 0)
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
    result = CLI_EXIT_OK;

done:
    if (result != CLI_EXIT_OK)
        cli_print_error(command_name, err);
    seq_writer_abort(writer);
    seq_reader_close(reader);
    free(xyz);
    return result;
}

int cmd_decode(int argc, char **argv)
{
    const char *output = NULL;
    int force = 0;
    const char *positional[1];
    size_t count;
    int parsed;
    cli_option options[] = {
        {"output", 'o', &output, NULL},
        {"force", 0, NULL, &force},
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
    if (!output)
        return cli_usage_error(command_name, "missing the output: -o OUT (a folder or a .pc2 file)");
    if (strcmp(output, "-") == 0)
        return cli_usage_error(command_name, "frames cannot be written to standard output; "
                               "name a folder or a .pc2 file");
    return run_decode(positional[0], output, force);
}
