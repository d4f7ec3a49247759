/* Wavefront OBJ: the subset an animated triangle mesh needs.
 *
 * Reading: "v x y z [w]" (extra numbers such as vertex colours are checked and
 * ignored), "f" with the forms v, v/vt, v//vn and v/vt/vn, 1-based or negative
 * (relative) indices, polygons fan-triangulated (a b c d -> a b c, a c d). "vt",
 * "vn" and every other statement are ignored, as are comments ('#' to the end of
 * the line), blank lines and CR before LF. Errors are reported as "path:line: what".
 *
 * Writing: "v" lines with %.9g (enough digits to give back the same float) and
 * 1-based "f" lines. */
#ifndef OBJ_H
#define OBJ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef struct obj_mesh {
    float *xyz;              /* 3 * vertex_count coordinates */
    uint32_t vertex_count;
    uint32_t *triangles;     /* 3 * triangle_count 0-based vertex indices */
    uint32_t triangle_count;
} obj_mesh;

/* Reads a whole mesh. On success fills *mesh (free it with obj_mesh_free) and
 * returns 0; on error returns -1, leaves *mesh empty and describes the problem. */
int obj_read_mesh(const char *path, obj_mesh *mesh, char *err, size_t errlen);

/* Reads another frame of an animation whose first frame is topology: the file must
 * have exactly topology->vertex_count vertices and the same triangles in the same
 * order. Writes the positions to xyz (3 * vertex_count floats) and allocates
 * nothing per vertex, so reading many frames uses constant memory.
 * Returns 0, or -1 with the file and line of the first difference in err. */
int obj_read_frame(const char *path, const obj_mesh *topology, float *xyz,
                   char *err, size_t errlen);

void obj_mesh_free(obj_mesh *mesh);

/* Writes a mesh to an open stream. Returns 0, or -1 when a write failed (errno). */
int obj_write(FILE *file, const float *xyz, uint32_t vertex_count,
              const uint32_t *triangles, uint32_t triangle_count);

/* Creates (or truncates) path and writes the mesh into it. Returns 0 or -1. */
int obj_write_file(const char *path, const float *xyz, uint32_t vertex_count,
                   const uint32_t *triangles, uint32_t triangle_count,
                   char *err, size_t errlen);

#endif
