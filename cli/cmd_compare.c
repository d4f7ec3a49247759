/* meshlift compare: reads two animations in lockstep, one frame of each at a time,
 * and reports how far B is from A (metrics.h). */
#include "cli_common.h"
#include "commands.h"
#include "json_out.h"
#include "metrics.h"
#include "progress.h"
#include "seq_reader.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const command_name = "compare";

static const char usage[] =
    "Usage: meshlift compare A B [--json] [--topology FRAME0.obj]\n"
    "\n"
    "Compares animation B with the reference A, frame by frame. A and B are any input\n"
    "'encode' accepts (an OBJ folder, a .pc2 -- no topology needed here --, an .obj,\n"
    "or a .mlf / '-'); they must have the same number of vertices and frames. A .mlf\n"
    "encoded with --reorder is compared vertex by vertex through the coder's order,\n"
    "which the other side's triangles give (an OBJ with its faces, or a .pc2 with\n"
    "--topology).\n"
    "\n"
    "Prints the KG error of Karni & Gotsman in percent, the RMSE over all coordinates\n"
    "and the largest per-vertex error, both divided by the bounding-box diagonal of\n"
    "A's first frame, and the frame with the largest RMSE.\n"
    "\n"
    "Options:\n"
    "  --json              machine-readable output\n"
    "  --topology FILE     the OBJ whose faces a .pc2 side uses (for a stream\n"
    "                      encoded with --reorder on the other side)\n"
    "  -h, --help          show this help\n";

static void print_text(const metrics_result *r, uint32_t vertices)
{
    printf("frames: %lu\n", (unsigned long)r->frames);
    printf("vertices: %lu\n", (unsigned long)vertices);
    /* The scoreboard greps this line: keep "KG error: NUMBER %" as it is. */
    printf("KG error: %.6f %%\n", r->kg_error_percent);
    printf("RMSE/diag: %.6e\n", r->rmse_over_diag);
    printf("max error/diag: %.6e\n", r->max_error_over_diag);
    printf("worst frame: %lu (RMSE/diag %.6e)\n", (unsigned long)r->worst_frame,
           r->worst_frame_rmse_over_diag);
    printf("bounding box diagonal: %.9g\n", r->diagonal);
}

static void print_json(const metrics_result *r, uint32_t vertices, const char *a, const char *b)
{
    printf("{\n  \"a\": ");
    json_string(stdout, a);
    printf(",\n  \"b\": ");
    json_string(stdout, b);
    printf(",\n  \"frames\": %lu,\n  \"vertices\": %lu", (unsigned long)r->frames,
           (unsigned long)vertices);
    printf(",\n  \"kg_error_percent\": ");
    json_number(stdout, r->kg_error_percent);
    printf(",\n  \"rmse\": ");
    json_number(stdout, r->rmse);
    printf(",\n  \"rmse_over_diag\": ");
    json_number(stdout, r->rmse_over_diag);
    printf(",\n  \"max_error\": ");
    json_number(stdout, r->max_error);
    printf(",\n  \"max_error_over_diag\": ");
    json_number(stdout, r->max_error_over_diag);
    printf(",\n  \"worst_frame\": %lu", (unsigned long)r->worst_frame);
    printf(",\n  \"worst_frame_rmse_over_diag\": ");
    json_number(stdout, r->worst_frame_rmse_over_diag);
    printf(",\n  \"bbox_diagonal\": ");
    json_number(stdout, r->diagonal);
    printf("\n}\n");
}

/* A .pc2 by its name (the side --topology is for). */
static int is_pc2(const char *path)
{
    const size_t n = strlen(path);
    return n >= 4 && (strcmp(path + n - 4, ".pc2") == 0 || strcmp(path + n - 4, ".PC2") == 0);
}

static int run_compare(const char *path_a, const char *path_b, const char *topology, int json)
{
    char err[CLI_ERR_SIZE];
    seq_reader *a = NULL, *b = NULL;
    float *xyz_a = NULL, *xyz_b = NULL, *xyz_c = NULL;
    uint32_t *order = NULL;
    int reordered_b = 0;
    const char *name_a = cli_display_name(path_a), *name_b = cli_display_name(path_b);
    uint32_t vertices, frames_a, frames_b;
    metrics m;
    metrics_result r;
    int got_a = 0, got_b = 0, result = CLI_EXIT_ERROR;
    progress prog;

    if (strcmp(path_a, "-") == 0 && strcmp(path_b, "-") == 0) {
        cli_set_error(err, sizeof err, "A and B cannot both be standard input");
        goto done;
    }
    if (seq_reader_open(path_a, is_pc2(path_a) ? topology : NULL, SEQ_READER_FACES_OPTIONAL, &a, err, sizeof err) != 0 ||
        seq_reader_open(path_b, is_pc2(path_b) ? topology : NULL, SEQ_READER_FACES_OPTIONAL, &b, err, sizeof err) != 0)
        goto done;
    vertices = seq_reader_vertex_count(a);
    if (seq_reader_vertex_count(b) != vertices) {
        cli_set_error(err, sizeof err, "%s has %lu vertices but %s has %lu", name_a,
                      (unsigned long)vertices, name_b, (unsigned long)seq_reader_vertex_count(b));
        goto done;
    }
    frames_a = seq_reader_frame_count(a);
    frames_b = seq_reader_frame_count(b);
    if (frames_a != 0 && frames_b != 0 && frames_a != frames_b) {
        cli_set_error(err, sizeof err, "%s has %lu frames but %s has %lu", name_a,
                      (unsigned long)frames_a, name_b, (unsigned long)frames_b);
        goto done;
    }
    xyz_a = malloc(3 * sizeof(float) * (size_t)vertices);
    xyz_b = malloc(3 * sizeof(float) * (size_t)vertices);
    if (!xyz_a || !xyz_b) {
        cli_set_error(err, sizeof err, "out of memory for %lu vertices", (unsigned long)vertices);
        goto done;
    }
    reordered_b = seq_reader_in_coder_order(b);
    if (seq_reader_in_coder_order(a) != reordered_b) {
        /* a stream encoded with --reorder gives its vertices in the coder's order:
         * the other side's triangles give the map */
        char why[CLI_ERR_SIZE];
        if (!(order = seq_reader_coder_order(reordered_b ? a : b, 0, why, sizeof why))) {
            cli_set_error(err, sizeof err, "%s is in the coder's vertex order (encoded with --reorder), and %s: %s "
                          "(give an OBJ with the faces, or --topology for a .pc2)", reordered_b ? name_b : name_a,
                          reordered_b ? name_a : name_b, why);
            goto done;
        }
        if (!(xyz_c = malloc(3 * sizeof(float) * (size_t)vertices))) {
            cli_set_error(err, sizeof err, "out of memory for %lu vertices", (unsigned long)vertices);
            goto done;
        }
    } else {
        reordered_b = 0;
    }

    metrics_init(&m, vertices);
    progress_begin(&prog, "comparing");
    for (;;) {
        got_a = seq_reader_next(a, xyz_a, err, sizeof err);
        if (got_a < 0)
            break;
        got_b = seq_reader_next(b, xyz_b, err, sizeof err);
        if (got_b < 0)
            break;
        if (got_a != got_b) {
            /* One ended first; the count of the longer one is not known yet. */
            cli_set_error(err, sizeof err, "%s has %lu frames but %s has more",
                          got_a ? name_b : name_a, (unsigned long)m.frames,
                          got_a ? name_a : name_b);
            got_a = -1;
            break;
        }
        if (got_a == 0)
            break;
        if (order) {
            float *coded = reordered_b ? xyz_b : xyz_a;
            seq_frame_to_input_order(order, vertices, coded, xyz_c);
            metrics_add_frame(&m, reordered_b ? xyz_a : xyz_c, reordered_b ? xyz_c : xyz_b);
        } else {
            metrics_add_frame(&m, xyz_a, xyz_b);
        }
        progress_update(&prog, m.frames, frames_a ? frames_a : frames_b);
    }
    progress_end(&prog);
    if (got_a < 0 || got_b < 0)
        goto done;
    if (m.frames == 0) {
        cli_set_error(err, sizeof err, "%s and %s have no frames", name_a, name_b);
        goto done;
    }
    metrics_get(&m, &r);
    if (json)
        print_json(&r, vertices, name_a, name_b);
    else
        print_text(&r, vertices);
    result = CLI_EXIT_OK;

done:
    if (result != CLI_EXIT_OK)
        cli_print_error(command_name, err);
    seq_reader_close(a);
    seq_reader_close(b);
    free(xyz_a);
    free(xyz_b);
    free(xyz_c);
    free(order);
    return result;
}

int cmd_compare(int argc, char **argv)
{
    int json = 0;
    const char *positional[2], *topology = NULL;
    size_t count;
    int parsed;
    cli_option options[] = {
        {"json", 0, NULL, &json},
        {"topology", 0, &topology, NULL},
    };

    parsed = cli_parse_args(command_name, argc, argv, options, sizeof options / sizeof options[0],
                            positional, 2, &count);
    if (parsed == CLI_ARGS_HELP) {
        fputs(usage, stdout);
        return CLI_EXIT_OK;
    }
    if (parsed != CLI_ARGS_OK)
        return CLI_EXIT_USAGE;
    if (count != 2)
        return cli_usage_error(command_name, "expected two animations, A and B");
    if (topology && !is_pc2(positional[0]) && !is_pc2(positional[1]))
        return cli_usage_error(command_name, "--topology is for a .pc2 side; neither A nor B is one");
    return run_compare(positional[0], positional[1], topology, json);
}
