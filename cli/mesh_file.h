/* The --mesh option: a stream whose connectivity other streams name (CONN method
 * 2, spec/format.md 4.5), loaded into an ml_mesh for the encoder (which names it)
 * and the decoders (which need it). */
#ifndef MESHLIFT_CLI_MESH_FILE_H
#define MESHLIFT_CLI_MESH_FILE_H

#include <stddef.h>
#include <stdint.h>
#include "meshlift.h"

/* Reads PATH's chunks up to the end of its CONN chunk (no more: a whole clip may
 * be given) and makes the mesh. Returns 0, or -1 with a message naming the file
 * and what is wrong with it. */
int mesh_file_load(const char *path, ml_mesh **mesh, char *err, size_t errlen);

/* The name of a stream's connectivity (spec/format.md 4.5): for a stream holding it
 * (CONN method 0 or 1), the size and FNV-1a hash of its CONN payload, which a clip
 * encoded with --mesh of it carries; for a clip naming another's (method 2), the
 * name it carries. */
typedef struct mesh_file_name {
    unsigned method;   /* the CONN chunk's method byte */
    uint32_t size;
    uint64_t hash;
} mesh_file_name;

/* Reads PATH up to its CONN chunk (not from standard input: the bytes are read
 * again). Returns 0, or -1 if the file has no whole CONN chunk with a matching CRC. */
int mesh_file_conn_name(const char *path, mesh_file_name *name);

#endif
