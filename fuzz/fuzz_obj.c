/* Fuzz target: the command line's OBJ reader (cli/obj.c), which takes files from
 * users. The input is two files: a mesh (the first frame of an OBJ sequence, or a
 * --topology) and a later frame that must match it.
 *
 * Input: bytes 0-1 = the mesh file's length n (little-endian, clipped to what is
 * there), then n bytes of the mesh file, then the frame file. Invariants: every
 * call returns 0 or -1, an error names the file it was reading and a line; an
 * accepted mesh has indices below its vertex count and finite coordinates, each
 * the float strtod reads from its token; the mesh read again as a frame of itself
 * succeeds with the same coordinates; a frame
 * read against it succeeds or fails, leaving nothing allocated. */
#include "fuzz_common.h"
#include <math.h>
#include <unistd.h>
#include "obj.h"

/* The fuzzer's bytes as a file the reader can open (one path per process, so
 * parallel fuzzing jobs do not share it). */
static void obj_fuzz_path(char *path, size_t size, const char *which)
{
    snprintf(path, size, "/tmp/meshlift-fuzz-obj-%ld-%s.obj", (long)getpid(), which);
}

static void obj_fuzz_write(const char *path, const uint8_t *data, size_t size)
{
    FILE *f = fopen(path, "wb");
    FUZZ_CHECK(f != NULL);
    FUZZ_CHECK(size == 0 || fwrite(data, 1, size, f) == size);
    FUZZ_CHECK(fclose(f) == 0);
}

/* An error names the file and says something after it ("path:line: what" or
 * "path: what"). */
static void obj_fuzz_error(const char *err, const char *path)
{
    const size_t n = strlen(path);
    FUZZ_CHECK(strncmp(err, path, n) == 0 && err[n] == ':' && err[n + 1] != '\0');
}

/* The mesh's coordinates as strtod reads them, the harness's own way through the
 * file (lines, '#' comments, the reader's blanks, a first token "v"): the reader's
 * numbers must be these floats, bit for bit (its fast paths are strtod's). */
static void obj_fuzz_numbers(const uint8_t *data, size_t size, const obj_mesh *mesh)
{
    char *text = (char *)malloc(size + 1), *line, *next;
    uint32_t v = 0;
    FUZZ_CHECK(text != NULL);
    memcpy(text, data, size);
    text[size] = '\0';
    for (line = text; line; line = next) {
        char *tok[4], *c;
        int n = 0;
        next = strchr(line, '\n');
        if (next) *next++ = '\0';
        if ((c = strchr(line, '#')) != NULL) *c = '\0';
        for (c = line; *c && n < 4;) {
            while (*c == ' ' || *c == '\t' || *c == '\r' || *c == '\v' || *c == '\f') *c++ = '\0';
            if (!*c) break;
            tok[n++] = c;
            while (*c && *c != ' ' && *c != '\t' && *c != '\r' && *c != '\v' && *c != '\f') c++;
        }
        if (n == 4 && strcmp(tok[0], "v") == 0) {
            int k;
            FUZZ_CHECK(v < mesh->vertex_count);
            for (k = 0; k < 3; k++) {
                /* (each token ends at its first blank, written as a NUL above, or at
                 * the 4th token's blank: strtod stops there too) */
                const float want = (float)strtod(tok[k + 1], NULL);
                FUZZ_CHECK(memcmp(&want, &mesh->xyz[3 * v + k], sizeof want) == 0);
            }
            v++;
        }
    }
    FUZZ_CHECK(v == mesh->vertex_count);
    free(text);
}

FUZZ_ENTRY(obj)
{
    char mesh_path[128], frame_path[128], err[512];
    obj_mesh mesh;
    size_t n;
    uint32_t i;
    if (size < 2) return 0;
    n = (size_t)data[0] | ((size_t)data[1] << 8);
    if (n > size - 2) n = size - 2;
    obj_fuzz_path(mesh_path, sizeof(mesh_path), "mesh");
    obj_fuzz_path(frame_path, sizeof(frame_path), "frame");
    obj_fuzz_write(mesh_path, data + 2, n);
    obj_fuzz_write(frame_path, data + 2 + n, size - 2 - n);
    err[0] = '\0';
    memset(&mesh, 0, sizeof(mesh));
    if (obj_read_mesh(mesh_path, &mesh, err, sizeof(err)) != 0) {
        obj_fuzz_error(err, mesh_path);
        FUZZ_CHECK(mesh.xyz == NULL && mesh.triangles == NULL);
    } else {
        float *xyz = (float *)malloc(3 * (size_t)mesh.vertex_count * sizeof(float) + 1);
        FUZZ_CHECK(xyz != NULL);
        for (i = 0; i < 3 * mesh.triangle_count; i++) FUZZ_CHECK(mesh.triangles[i] < mesh.vertex_count);
        for (i = 0; i < 3 * mesh.vertex_count; i++) FUZZ_CHECK(isfinite(mesh.xyz[i]));
        obj_fuzz_numbers(data + 2, n, &mesh);
        /* the same file as a frame of itself: the two parsers agree */
        FUZZ_CHECK(obj_read_frame(mesh_path, &mesh, xyz, err, sizeof(err)) == 0);
        FUZZ_CHECK(memcmp(xyz, mesh.xyz, 3 * (size_t)mesh.vertex_count * sizeof(float)) == 0);
        err[0] = '\0';
        if (obj_read_frame(frame_path, &mesh, xyz, err, sizeof(err)) != 0) {
            obj_fuzz_error(err, frame_path);
        } else {
            for (i = 0; i < 3 * mesh.vertex_count; i++) FUZZ_CHECK(isfinite(xyz[i]));
        }
        free(xyz);
        obj_mesh_free(&mesh);
    }
    remove(mesh_path);
    remove(frame_path);
    return 0;
}
