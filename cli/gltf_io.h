/* glTF 2.0 import and export for the meshlift command (cli/gltf_import.cpp,
 * cli/gltf_export.cpp, C++ on tinygltf), behind a C interface.
 *
 * Import bakes one animation of one scene: every triangle primitive of every mesh
 * instance becomes one part of a single vertex set and triangle list, and each
 * frame is the scene evaluated as the glTF 2.0 specification says (node hierarchy,
 * LINEAR/STEP/CUBICSPLINE channels, linear blend skinning, morph targets). What the
 * positions cannot carry (the parts, texture coordinates, materials, optionally the
 * normals) is given as application chunks, laid out in spec/app_chunks.md.
 *
 * Export writes a decoded animation as a .glb or .gltf (buffer embedded): the parts
 * as meshes with their materials and UVs when the chunks are there, the frames as
 * morph targets driven by a STEP weight animation. */
#ifndef GLTF_IO_H
#define GLTF_IO_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The application chunk types (spec/app_chunks.md). */
#define GLTF_CHUNK_PARTS "gPRT"      /* parts table */
#define GLTF_CHUNK_ATTRIBUTES "gATR" /* TEXCOORD_0 and kept normals, zlib */
#define GLTF_CHUNK_MATERIALS "gMAT"  /* materials and base colour images, zlib */

/* Nonzero when path names a glTF file: a .gltf or .glb name, or a file starting
 * with the binary glTF magic. */
int gltf_is_gltf_path(const char *path);

typedef struct gltf_import_options {
    const char *animation;   /* name or index; NULL: the first animation */
    const char *scene;       /* index; NULL: the default scene (else scene 0) */
    uint32_t fps_num, fps_den; /* sampling rate; 0/0: the animation's own key rate when
                              * its keys are regular, else 30 */
    int keep_normals;        /* nonzero: the first frame's normals go into gATR */
} gltf_import_options;

typedef struct gltf_scene gltf_scene;

/* Loads path and prepares the bake. Returns 0, or -1 with a message naming the
 * file and the element at fault. options may be NULL (all defaults). */
int gltf_scene_open(const char *path, const gltf_import_options *options, gltf_scene **out,
                    char *err, size_t errlen);

uint32_t gltf_scene_vertex_count(const gltf_scene *scene);
const uint32_t *gltf_scene_triangles(const gltf_scene *scene, uint32_t *count);
uint32_t gltf_scene_frame_count(const gltf_scene *scene);
void gltf_scene_fps(const gltf_scene *scene, uint32_t *num, uint32_t *den);
/* The time in seconds (glTF animation time) frame k is sampled at. */
double gltf_scene_frame_time(const gltf_scene *scene, uint32_t k);

/* Evaluates frame k (0 <= k < frame_count) into xyz (3 * vertex_count floats).
 * Returns 0, or -1 with a message (a coordinate that is not finite). */
int gltf_scene_frame(gltf_scene *scene, uint32_t k, float *xyz, char *err, size_t errlen);

/* Evaluates the scene at any time t (seconds) into xyz. */
int gltf_scene_eval(gltf_scene *scene, double t, float *xyz, char *err, size_t errlen);

/* The application chunks to store with the stream: index 0 .. count-1. */
size_t gltf_scene_chunk_count(const gltf_scene *scene);
void gltf_scene_chunk(const gltf_scene *scene, size_t index, char type[4], const void **data,
                      size_t *size);

/* Name of the baked animation ("" without one) and the number of parts. */
const char *gltf_scene_animation_name(const gltf_scene *scene);
uint32_t gltf_scene_part_count(const gltf_scene *scene);

void gltf_scene_close(gltf_scene *scene);

typedef struct gltf_writer gltf_writer;

/* Prepares a .glb (binary) or .gltf (JSON with the buffer embedded) output; it
 * appears under its name only when gltf_writer_finish succeeds. Refuses an existing
 * output unless force. fps_num/fps_den: the key rate of the animation written.
 * Returns 0, or -1 with a message. */
int gltf_writer_open(const char *path, int force, uint32_t vertex_count, const uint32_t *triangles,
                     uint32_t triangle_count, uint32_t fps_num, uint32_t fps_den,
                     gltf_writer **out, char *err, size_t errlen);

/* Hands the writer an application chunk of the stream (types it does not know are
 * ignored). Must come before finish. Returns 0. */
int gltf_writer_chunk(gltf_writer *writer, const char type[4], const void *data, size_t size);

/* Appends a frame of 3 * vertex_count floats. Returns 0 or -1. */
int gltf_writer_frame(gltf_writer *writer, const float *xyz, char *err, size_t errlen);

uint32_t gltf_writer_frames_written(const gltf_writer *writer);

/* Writes the file and moves it into place; frees the writer either way. Returns 0,
 * or -1 (nothing new is left behind), e.g. when a chunk does not fit the stream. */
int gltf_writer_finish(gltf_writer *writer, char *err, size_t errlen);

/* Discards everything and frees the writer. Accepts NULL. */
void gltf_writer_abort(gltf_writer *writer);

#ifdef __cplusplus
}
#endif

#endif
