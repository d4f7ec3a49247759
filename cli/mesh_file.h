/* The --mesh option: a stream whose connectivity other streams name (CONN method
 * 2, spec/format.md 4.5), loaded into an ml_mesh for the encoder (which names it)
 * and the decoders (which need it). */
#ifndef MESHLIFT_CLI_MESH_FILE_H
#define MESHLIFT_CLI_MESH_FILE_H

#include <stddef.h>
#include "meshlift.h"

/* Reads PATH's chunks up to the end of its CONN chunk (no more: a whole clip may
 * be given) and makes the mesh. Returns 0, or -1 with a message naming the file
 * and what is wrong with it. */
int mesh_file_load(const char *path, ml_mesh **mesh, char *err, size_t errlen);

#endif
