/* Reads an animation frame by frame, whatever it is stored in:
 *   - a folder of OBJ frames (natural order of the file names; topology from the
 *     first file, which every later file must repeat),
 *   - a .pc2 point cache, with the faces from a topology OBJ (or a folder holding
 *     one .pc2 and one .obj: read as that pair),
 *   - a single .obj (one frame),
 *   - a meshlift stream (.mlf, or "-" for standard input), decoded incrementally,
 *   - a glTF 2.0 file (.gltf, .glb), one animation baked frame by frame (gltf_io.h).
 * Only the current frame is held, so memory does not grow with the frame count. */
#ifndef SEQ_READER_H
#define SEQ_READER_H

#include "frame_cache.h"
#include "gltf_io.h"
#include "meshlift.h"

#include <stddef.h>
#include <stdint.h>

typedef struct seq_reader seq_reader;

/* Flags for seq_reader_open. */
#define SEQ_READER_FACES_OPTIONAL 1u /* accept a .pc2 without a topology file */

/* Opens path. topology_path (may be NULL) is the OBJ that gives a .pc2 its faces;
 * it is required for .pc2 input unless SEQ_READER_FACES_OPTIONAL is set, and
 * refused for other inputs. Returns 0, or -1 with a message naming the file. */
int seq_reader_open(const char *path, const char *topology_path, unsigned flags,
                    seq_reader **out, char *err, size_t errlen);

/* What seq_reader_open_ex takes beyond seq_reader_open (a zeroed struct, or NULL,
 * means none of it). */
typedef struct seq_reader_options {
    const gltf_import_options *gltf; /* glTF input: animation, scene, rate, normals */
    ml_ancillary_fn on_ancillary;    /* receives the input's application chunks: a
                                      * stream's as they are decoded, a glTF file's
                                      * (gltf_io.h) during open */
    void *ancillary_user;
    int resilient;                   /* a stream: go on past damaged data, reporting
                                      * it and filling the frames lost (mlf_source.h) */
    int has_range;                   /* a stream: only frames first_frame..last_frame */
    uint32_t first_frame, last_frame; /* (inclusive; last UINT32_MAX: to the end), found
                                      * by seeking when the stream is a file */
    frame_cache *cache;              /* an OBJ folder: frames from and into it
                                      * (frame_cache.h), or NULL */
} seq_reader_options;

/* Frames lost to damage and filled in (a resilient stream; 0 otherwise). */
uint32_t seq_reader_frames_lost(const seq_reader *reader);

int seq_reader_open_ex(const char *path, const char *topology_path, unsigned flags,
                       const seq_reader_options *options, seq_reader **out, char *err,
                       size_t errlen);

/* The application chunks to store with a stream encoded from this input (glTF
 * input only; 0 for the others). */
size_t seq_reader_app_chunk_count(const seq_reader *reader);
void seq_reader_app_chunk(const seq_reader *reader, size_t index, char type[4], const void **data,
                          size_t *size);

/* Nonzero for glTF input. */
int seq_reader_is_gltf(const seq_reader *reader);
/* Nonzero for a .mlf stream encoded with `reorder`: its vertices come in the
 * connectivity coder's order, not its input's. */
int seq_reader_in_coder_order(const seq_reader *reader);
/* The coder's order of this input's mesh (ml_encoder_vertex_order of its triangles;
 * triangle_list as the encoder was told): a V-entry array to free, or NULL with a
 * message (no triangles, out of memory). */
uint32_t *seq_reader_coder_order(const seq_reader *reader, int triangle_list, char *err, size_t errlen);
/* A frame of a stream in the coder's order, given back in the input's: out[v] =
 * coded[order[v]] (xyz each). */
void seq_frame_to_input_order(const uint32_t *order, uint32_t vertex_count, const float *coded, float *out);

uint32_t seq_reader_vertex_count(const seq_reader *reader);

/* Number of frames, or 0 when unknown (a stream whose header does not say). */
uint32_t seq_reader_frame_count(const seq_reader *reader);

/* The triangles (3 * count 0-based indices), or NULL with *count 0 without faces. */
const uint32_t *seq_reader_triangles(const seq_reader *reader, uint32_t *count);

/* Gives the frame rate and returns 1 if the input records one, else returns 0. */
int seq_reader_fps(const seq_reader *reader, uint32_t *num, uint32_t *den);

/* Short description of the input kind for messages: "OBJ folder", "PC2", ... */
const char *seq_reader_kind_name(const seq_reader *reader);

/* Reads the next frame into xyz (3 * vertex_count floats). Returns 1 with a frame,
 * 0 after the last one, -1 on an error (with the file, and line for OBJ). */
int seq_reader_next(seq_reader *reader, float *xyz, char *err, size_t errlen);

/* The file the last frame came from, for messages about that frame: the frame's
 * OBJ for a folder, else the input itself. Valid until the next call. */
const char *seq_reader_frame_source(seq_reader *reader);

/* Frames returned so far. */
uint32_t seq_reader_frames_read(const seq_reader *reader);

void seq_reader_close(seq_reader *reader);

#endif
