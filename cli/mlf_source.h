/* Frames from a meshlift stream, read from a file or standard input in blocks and
 * decoded incrementally: memory holds one block and the decoder's state, never the
 * whole stream, so decoding from a pipe streams. */
#ifndef MLF_SOURCE_H
#define MLF_SOURCE_H

#include "meshlift.h"

#include <stddef.h>
#include <stdint.h>

/* Bytes read from the input per call; large enough to amortise the calls, small
 * enough that a pipe delivers frames as they arrive. */
#define MLF_SOURCE_BLOCK ((size_t)64 * 1024)

typedef struct mlf_source mlf_source;

/* Opens path ("-" = standard input) and reads until the header and connectivity
 * are known. on_chunk (may be NULL) is passed to the decoder config and sees every
 * verified chunk. Returns 0, or -1 with "FILE: status (byte offset N)" in err. */
int mlf_source_open(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                    mlf_source **out, char *err, size_t errlen);

/* As mlf_source_open, with on_ancillary (may be NULL) passed to the decoder config:
 * it receives the payload of every application chunk (ml_decoder_config). */
int mlf_source_open_ex(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                       ml_ancillary_fn on_ancillary, void *ancillary_user,
                       mlf_source **out, char *err, size_t errlen);

/* As mlf_source_open_ex, decoding in resilient mode when resilient is nonzero
 * (ml_decoder_config.resilient): each damage is reported on standard error with the
 * file name, the damaged chunk and its byte offset, the frames lost and where
 * decoding resumed; mlf_source_next gives every frame index in order all the same,
 * each lost frame replaced by the last frame decoded before it (or, at the start,
 * by the first one after it). */
int mlf_source_open_resilient(const char *path, ml_ancillary_fn on_ancillary, void *ancillary_user,
                              int resilient, mlf_source **out, char *err, size_t errlen);

/* The mesh (may be NULL) every source opened after this call gives its decoder
 * (ml_decoder_config.mesh): the --mesh option of the commands, for streams whose
 * connectivity another stream holds (CONN method 2). The caller keeps it alive
 * while those sources are open. */
void mlf_source_use_mesh(const ml_mesh *mesh);

/* Limits the frames mlf_source_next gives to first..last (inclusive; last may be
 * UINT32_MAX for "to the end"). For a file, the decoder seeks to the segment that
 * holds `first` (found by walking the chunk headers, payloads skipped); from a pipe
 * the frames before it are decoded and dropped. Call once, after open, before the
 * first mlf_source_next. Returns 0, or -1 with a message. */
int mlf_source_set_range(mlf_source *source, uint32_t first, uint32_t last, char *err, size_t errlen);

/* Resilient mode: frames lost to damage so far (replaced in the output). */
uint32_t mlf_source_frames_lost(const mlf_source *source);

const ml_stream_info *mlf_source_info(const mlf_source *source);

/* The triangle list (owned by the decoder); *count is 0 for a stream without faces. */
const uint32_t *mlf_source_triangles(const mlf_source *source, uint32_t *count);

/* How the stream codes its connectivity (valid once open succeeded). */
void mlf_source_connectivity(const mlf_source *source, ml_conn_info *info);
/* The name of its connectivity (ml_decoder_get_conn_name; valid once open succeeded). */
void mlf_source_conn_name(const mlf_source *source, ml_conn_name *name);

/* Decodes the next frame into xyz (3 * vertex_count floats). Returns 1 with a
 * frame, 0 at the normal end of the stream, -1 on an error (truncation, CRC, ...)
 * with the status string, byte offset and file name in err. */
int mlf_source_next(mlf_source *source, float *xyz, char *err, size_t errlen);

/* Bytes read from the input so far (the whole stream once next returned 0). */
uint64_t mlf_source_bytes_read(const mlf_source *source);
/* The decoder's peak memory so far (ml_decoder_peak_memory). */
uint64_t mlf_source_decoder_peak_memory(const mlf_source *source);

/* Closes the file (never standard input) and destroys the decoder. Accepts NULL. */
void mlf_source_close(mlf_source *source);

#endif
