/* PC2 point caches (the format of 3ds Max / Blender "Point Cache 2").
 *
 * Layout, little-endian: char[12] "POINTCACHE2\0"; int32 version = 1; int32 number
 * of points V; float32 start frame; float32 sample rate; int32 number of samples T;
 * then T * V * 3 float32 (x, y, z per point, per sample). Both directions handle
 * the byte order explicitly, so they work on any host. */
#ifndef PC2_H
#define PC2_H

#include <stddef.h>
#include <stdint.h>

#define PC2_HEADER_SIZE 32

typedef struct pc2_reader pc2_reader;

/* Opens and validates a PC2 file: magic, version, a positive point count within
 * the CLI's limits, a non-negative sample count, and a file size that matches the
 * header exactly. Returns 0, or -1 with a message naming the file. */
int pc2_reader_open(const char *path, pc2_reader **out, char *err, size_t errlen);

uint32_t pc2_reader_point_count(const pc2_reader *reader);
uint32_t pc2_reader_sample_count(const pc2_reader *reader);
float pc2_reader_start_frame(const pc2_reader *reader);
float pc2_reader_sample_rate(const pc2_reader *reader);

/* Reads the next sample into xyz (3 * V floats). Returns 1 with a sample, 0 after
 * the last one, -1 on a read error or a non-finite coordinate. */
int pc2_reader_next(pc2_reader *reader, float *xyz, char *err, size_t errlen);

void pc2_reader_close(pc2_reader *reader);

typedef struct pc2_writer pc2_writer;

/* Creates path and writes a header with a sample count of 0; the count is patched
 * in by pc2_writer_close. Returns 0 or -1. */
int pc2_writer_open(const char *path, uint32_t point_count, float start_frame,
                    float sample_rate, pc2_writer **out, char *err, size_t errlen);

/* Appends one sample of 3 * V floats. Returns 0 or -1. */
int pc2_writer_frame(pc2_writer *writer, const float *xyz, char *err, size_t errlen);

/* Writes the final sample count and closes the file; frees the writer either way.
 * Returns 0, or -1 if any write failed. */
int pc2_writer_close(pc2_writer *writer, char *err, size_t errlen);

/* Closes without finishing (the caller removes the file). Accepts NULL. */
void pc2_writer_abort(pc2_writer *writer);

#endif
