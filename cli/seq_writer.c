/* Staged writing of OBJ frame folders and PC2 files (see seq_writer.h). */
#include "seq_writer.h"

#include "cli_common.h"
#include "obj.h"
#include "pc2.h"
#include "staged_output.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct seq_writer {
    staged_output staged;
    int to_pc2;
    uint32_t vertex_count;
    uint32_t *triangles;
    uint32_t triangle_count;
    uint32_t frames;
    pc2_writer *pc2;
    char *frame_path;   /* scratch: temp folder + "/frame_NNNNNN.obj" */
};

int seq_writer_open(const char *path, int force, uint32_t vertex_count,
                    const uint32_t *triangles, uint32_t triangle_count,
                    seq_writer **out, char *err, size_t errlen)
{
    seq_writer *w;
    *out = NULL;

    if (cli_has_extension(path, ".obj") || cli_has_extension(path, ".mlf")) {
        /* A folder called x.obj would surprise everyone; say what is written. */
        cli_set_error(err, errlen, "%s: the output is a folder of OBJ frames or a .pc2 file; "
                      "choose a folder name or a name ending in .pc2", path);
        return -1;
    }
    w = calloc(1, sizeof *w);
    if (!w) {
        cli_set_error(err, errlen, "%s: out of memory", path);
        return -1;
    }
    w->to_pc2 = cli_has_extension(path, ".pc2");
    w->vertex_count = vertex_count;
    w->triangle_count = triangle_count;
    if (triangle_count > 0) {
        w->triangles = malloc(3 * sizeof(uint32_t) * (size_t)triangle_count);
        if (!w->triangles) {
            free(w);
            cli_set_error(err, errlen, "%s: out of memory", path);
            return -1;
        }
        memcpy(w->triangles, triangles, 3 * sizeof(uint32_t) * (size_t)triangle_count);
    }
    if (staged_output_begin(&w->staged, path, !w->to_pc2, force, err, errlen) != 0) {
        free(w->triangles);
        free(w);
        return -1;
    }
    if (w->to_pc2) {
        /* Start frame 0, one sample per frame: the usual meaning of these fields. */
        char detail[CLI_ERR_SIZE];
        if (pc2_writer_open(w->staged.temp_path, vertex_count, 0.0f, 1.0f, &w->pc2, detail,
                            sizeof detail) != 0) {
            cli_set_error(err, errlen, "%s: cannot write the temporary file (%s)", path, detail);
            seq_writer_abort(w);
            return -1;
        }
    } else {
        w->frame_path = malloc(strlen(w->staged.temp_path) + 32);
        if (!w->frame_path) {
            cli_set_error(err, errlen, "%s: out of memory", path);
            seq_writer_abort(w);
            return -1;
        }
    }
    *out = w;
    return 0;
}

int seq_writer_frame(seq_writer *w, const float *xyz, char *err, size_t errlen)
{
    char detail[CLI_ERR_SIZE];
    if (w->to_pc2) {
        if (pc2_writer_frame(w->pc2, xyz, detail, sizeof detail) != 0) {
            cli_set_error(err, errlen, "%s: cannot write frame %lu (%s)", w->staged.final_path,
                          (unsigned long)w->frames, detail);
            return -1;
        }
    } else {
        sprintf(w->frame_path, "%s/frame_%06lu.obj", w->staged.temp_path, (unsigned long)w->frames);
        if (obj_write_file(w->frame_path, xyz, w->vertex_count, w->triangles, w->triangle_count,
                           detail, sizeof detail) != 0) {
            cli_set_error(err, errlen, "%s: cannot write frame %lu (%s)", w->staged.final_path,
                          (unsigned long)w->frames, detail);
            return -1;
        }
    }
    w->frames++;
    return 0;
}

uint32_t seq_writer_frames_written(const seq_writer *writer)
{
    return writer->frames;
}

int seq_writer_finish(seq_writer *w, char *err, size_t errlen)
{
    int status = 0;
    if (w->pc2) {
        char detail[CLI_ERR_SIZE];
        status = pc2_writer_close(w->pc2, detail, sizeof detail);
        w->pc2 = NULL;
        if (status != 0)
            cli_set_error(err, errlen, "%s: %s", w->staged.final_path, detail);
    }
    if (status == 0)
        status = staged_output_commit(&w->staged, err, errlen);
    seq_writer_abort(w);
    return status;
}

void seq_writer_abort(seq_writer *w)
{
    if (!w)
        return;
    pc2_writer_abort(w->pc2);
    staged_output_abort(&w->staged);
    free(w->triangles);
    free(w->frame_path);
    free(w);
}
