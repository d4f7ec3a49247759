#include "mesh_file.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli_common.h"

/* A chunk's payload above this is refused before it is read (the decoder's default
 * limit, spec/format.md 13). */
#define MESH_FILE_MAX_CHUNK (1u << 28)

static int append(unsigned char **buf, size_t *size, size_t *cap, size_t extra)
{
    if (*size + extra > *cap) {
        size_t cap2 = *cap ? *cap : 4096;
        unsigned char *p;
        while (cap2 < *size + extra) cap2 *= 2;
        if (!(p = realloc(*buf, cap2))) return -1;
        *buf = p;
        *cap = cap2;
    }
    return 0;
}

int mesh_file_load(const char *path, ml_mesh **mesh, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t size = 0, cap = 0;
    int found = 0, result = -1;
    ml_decoder_config config;
    ml_status status;
    *mesh = NULL;
    if (!f) {
        cli_set_error(err, errlen, "--mesh %s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    /* the signature, then chunk by chunk up to CONN */
    if (append(&buf, &size, &cap, 8) != 0) goto oom;
    size = fread(buf, 1, 8, f);
    while (size >= 8 && !found) {
        unsigned char h[8];
        uint32_t n;
        if (fread(h, 1, 8, f) != 8) break;
        n = (uint32_t)h[0] | (uint32_t)h[1] << 8 | (uint32_t)h[2] << 16 | (uint32_t)h[3] << 24;
        if (n > MESH_FILE_MAX_CHUNK) break;   /* the decoder below says what is wrong */
        if (append(&buf, &size, &cap, 8 + (size_t)n + 4) != 0) goto oom;
        memcpy(buf + size, h, 8);
        size += 8;
        size += fread(buf + size, 1, (size_t)n + 4, f);
        found = memcmp(h + 4, "CONN", 4) == 0;
    }
    if (ferror(f)) {
        cli_set_error(err, errlen, "--mesh %s: read error: %s", path, strerror(errno));
        goto done;
    }
    ml_decoder_config_default(&config);
    config.max_vertices = CLI_MAX_VERTICES;
    config.max_triangles = CLI_MAX_TRIANGLES;
    status = ml_mesh_create(buf, size, &config, mesh);
    if (status == ML_ERR_NEED_MESH)
        cli_set_error(err, errlen, "--mesh %s: its connectivity is itself another stream's (CONN method 2): "
                      "give the stream that holds it", path);
    else if (status == ML_ERR_TRUNCATED)
        cli_set_error(err, errlen, "--mesh %s: the file ends before its connectivity chunk does", path);
    else if (status != ML_OK)
        cli_set_error(err, errlen, "--mesh %s: no mesh from it: %s", path, ml_status_string(status));
    else
        result = 0;
    goto done;
oom:
    cli_set_error(err, errlen, "--mesh %s: out of memory", path);
done:
    fclose(f);
    free(buf);
    return result;
}
