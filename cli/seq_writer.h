/* Writes an animation frame by frame, either as a .pc2 point cache (when the
 * output name ends in .pc2) or as a folder of OBJ frames named frame_%06d.obj,
 * each with the faces. The output is staged (see staged_output.h): it appears
 * under its name only when seq_writer_finish succeeds. */
#ifndef SEQ_WRITER_H
#define SEQ_WRITER_H

#include <stddef.h>
#include <stdint.h>

typedef struct seq_writer seq_writer;

/* Prepares the output. triangles (3 * triangle_count) are copied. Refuses an
 * existing output unless force is set. Returns 0, or -1 with a message. */
int seq_writer_open(const char *path, int force, uint32_t vertex_count,
                    const uint32_t *triangles, uint32_t triangle_count,
                    seq_writer **out, char *err, size_t errlen);

/* Appends a frame of 3 * vertex_count floats. Returns 0 or -1. */
int seq_writer_frame(seq_writer *writer, const float *xyz, char *err, size_t errlen);

uint32_t seq_writer_frames_written(const seq_writer *writer);

/* Completes the output and moves it into place; frees the writer either way.
 * Returns 0, or -1 (then nothing new is left behind). */
int seq_writer_finish(seq_writer *writer, char *err, size_t errlen);

/* Discards everything written and frees the writer. Accepts NULL. */
void seq_writer_abort(seq_writer *writer);

#endif
