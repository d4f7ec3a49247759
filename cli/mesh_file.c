#include "mesh_file.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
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

/* Reads f's signature and chunks up to the end of its CONN chunk into *buf (stops
 * early at the end of the file or at a chunk size no decoder takes: the decoder that
 * reads the bytes says what is wrong). *conn is the CONN chunk's offset in *buf, or
 * 0 if none was read whole. Returns 0, or -1 when out of memory. */
static int read_to_conn(FILE *f, unsigned char **buf, size_t *size, size_t *conn)
{
    size_t cap = 0;
    *buf = NULL;
    *size = 0;
    *conn = 0;
    if (append(buf, size, &cap, 8) != 0) return -1;
    *size = fread(*buf, 1, 8, f);
    while (*size >= 8 && !*conn) {
        unsigned char h[8];
        uint32_t n;
        size_t at = *size, got;
        if (fread(h, 1, 8, f) != 8) break;
        n = (uint32_t)h[0] | (uint32_t)h[1] << 8 | (uint32_t)h[2] << 16 | (uint32_t)h[3] << 24;
        if (n > MESH_FILE_MAX_CHUNK) break;
        if (append(buf, size, &cap, 8 + (size_t)n + 4) != 0) return -1;
        memcpy(*buf + at, h, 8);
        got = fread(*buf + at + 8, 1, (size_t)n + 4, f);
        *size = at + 8 + got;
        if (memcmp(h + 4, "CONN", 4) == 0 && got == (size_t)n + 4) *conn = at;
        else if (memcmp(h + 4, "CONN", 4) == 0) break;
    }
    return 0;
}

static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

int mesh_file_load(const char *path, ml_mesh **mesh, char *err, size_t errlen)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t size = 0, conn = 0;
    int result = -1;
    ml_decoder_config config;
    ml_status status;
    *mesh = NULL;
    if (!f) {
        cli_set_error(err, errlen, "--mesh %s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    if (read_to_conn(f, &buf, &size, &conn) != 0) goto oom;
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

/* spec/format.md 4.5: FNV-1a, 64 bits */
static uint64_t fnv1a64(const unsigned char *p, size_t n)
{
    uint64_t h = 0xcbf29ce484222325u;
    size_t i;
    for (i = 0; i < n; i++) h = (h ^ p[i]) * 0x100000001b3u;
    return h;
}

int mesh_file_conn_name(const char *path, mesh_file_name *name)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = NULL, *payload;
    size_t size = 0, conn = 0;
    uint32_t n;
    int result = -1;
    if (!f) return -1;
    if (read_to_conn(f, &buf, &size, &conn) != 0 || !conn) goto done;
    n = get_u32(buf + conn);
    payload = buf + conn + 8;
    /* a damaged chunk names nothing */
    if ((uint32_t)crc32(crc32(0L, buf + conn + 4, 4), payload, n) != get_u32(payload + n) || n < 1)
        goto done;
    name->method = payload[0];
    if (name->method == 2) {
        if (n != 13) goto done;
        name->size = get_u32(payload + 1);
        name->hash = (uint64_t)get_u32(payload + 5) | (uint64_t)get_u32(payload + 9) << 32;
    } else {
        name->size = n;
        name->hash = fnv1a64(payload, n);
    }
    result = 0;
done:
    fclose(f);
    free(buf);
    return result;
}
