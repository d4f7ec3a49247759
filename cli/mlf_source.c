/* Incremental decoding of a meshlift stream (see mlf_source.h). */
#include "mlf_source.h"

#include "cli_common.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct mlf_source {
    FILE *file;
    int owns_file;
    char *name;
    ml_decoder *decoder;
    unsigned char *block;
    size_t block_pos, block_len;   /* bytes not yet taken by the decoder */
    int input_ended;               /* end of input seen and declared to the decoder */
    ml_status finish_status;
    int stalled_pushes;            /* consecutive pushes that took no byte */
    uint64_t bytes_read;
    ml_stream_info info;
    const uint32_t *triangles;
    uint32_t triangle_count;
};

enum { FED = 1, INPUT_OVER = 0, FEED_ERROR = -1, DECODER_FULL = 2 };

static int stream_error(const mlf_source *s, ml_status status, char *err, size_t errlen)
{
    cli_set_error(err, errlen, "%s: %s (byte offset %llu)", s->name, ml_status_string(status),
                  (unsigned long long)ml_decoder_error_offset(s->decoder));
    return FEED_ERROR;
}

/* One step of moving input into the decoder: push what is buffered, else read a
 * block, else declare the end of input. DECODER_FULL means the decoder took no
 * byte because decoded frames wait to be pulled. */
static int feed(mlf_source *s, char *err, size_t errlen)
{
    if (s->block_pos < s->block_len) {
        size_t consumed = 0;
        ml_status status = ml_decoder_push(s->decoder, s->block + s->block_pos,
                                           s->block_len - s->block_pos, &consumed);
        if (status < 0)
            return stream_error(s, status, err, errlen);
        if (consumed > s->block_len - s->block_pos)
            consumed = s->block_len - s->block_pos;
        s->block_pos += consumed;
        return consumed > 0 ? FED : DECODER_FULL;
    }
    if (s->input_ended)
        return INPUT_OVER;
    s->block_pos = 0;
    s->block_len = fread(s->block, 1, MLF_SOURCE_BLOCK, s->file);
    if (s->block_len > 0) {
        s->bytes_read += s->block_len;
        return FED;
    }
    if (ferror(s->file)) {
        cli_set_error(err, errlen, "%s: read error: %s", s->name, strerror(errno));
        return FEED_ERROR;
    }
    /* Frames that are already reconstructible can still be pulled after finish;
     * its verdict is reported once they have been taken. */
    s->input_ended = 1;
    s->finish_status = ml_decoder_finish(s->decoder);
    return FED;
}

/* What to report when the input is over but the decoder still wants more. */
static int ended_early(const mlf_source *s, char *err, size_t errlen)
{
    return stream_error(s, s->finish_status < 0 ? s->finish_status : ML_ERR_TRUNCATED, err, errlen);
}

int mlf_source_open(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                    mlf_source **out, char *err, size_t errlen)
{
    return mlf_source_open_ex(path, on_chunk, chunk_user, NULL, NULL, out, err, errlen);
}

int mlf_source_open_ex(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                       ml_ancillary_fn on_ancillary, void *ancillary_user,
                       mlf_source **out, char *err, size_t errlen)
{
    ml_decoder_config config;
    ml_status status;
    mlf_source *s;
    const char *name = cli_display_name(path);

    *out = NULL;
    s = calloc(1, sizeof *s);
    if (!s || !(s->name = malloc(strlen(name) + 1)) || !(s->block = malloc(MLF_SOURCE_BLOCK))) {
        if (s)
            free(s->name);
        free(s);
        cli_set_error(err, errlen, "%s: out of memory", name);
        return -1;
    }
    strcpy(s->name, name);
    if (strcmp(path, "-") == 0) {
        s->file = stdin;
    } else {
        s->file = fopen(path, "rb");
        if (!s->file) {
            cli_set_error(err, errlen, "%s: cannot open: %s", name, strerror(errno));
            goto failed;
        }
        s->owns_file = 1;
    }

    ml_decoder_config_default(&config);
    config.on_chunk = on_chunk;
    config.chunk_user = chunk_user;
    config.on_ancillary = on_ancillary;
    config.ancillary_user = ancillary_user;
    config.max_vertices = CLI_MAX_VERTICES;
    config.max_triangles = CLI_MAX_TRIANGLES;
    status = ml_decoder_create(&config, &s->decoder);
    if (status != ML_OK) {
        cli_set_error(err, errlen, "%s: cannot create the decoder: %s", name,
                      ml_status_string(status));
        goto failed;
    }

    while (ml_decoder_get_info(s->decoder, &s->info) != ML_OK) {
        int fed = feed(s, err, errlen);
        if (fed == FEED_ERROR)
            goto failed;
        if (fed == INPUT_OVER) {
            ended_early(s, err, errlen);
            goto failed;
        }
        if (fed == DECODER_FULL) {
            cli_set_error(err, errlen, "%s: the decoder produced frames before the header", name);
            goto failed;
        }
    }
    if (s->info.vertex_count == 0) {
        cli_set_error(err, errlen, "%s: the stream header declares no vertices", name);
        goto failed;
    }
    while (ml_decoder_get_triangles(s->decoder, &s->triangles, &s->triangle_count) != ML_OK) {
        int fed;
        if (s->info.triangle_count == 0) {
            /* A point cloud may have no connectivity to wait for. */
            s->triangles = NULL;
            s->triangle_count = 0;
            break;
        }
        fed = feed(s, err, errlen);
        if (fed == FEED_ERROR)
            goto failed;
        if (fed == INPUT_OVER) {
            ended_early(s, err, errlen);
            goto failed;
        }
        if (fed == DECODER_FULL) {
            cli_set_error(err, errlen, "%s: the stream has frames before its connectivity", name);
            goto failed;
        }
    }
    *out = s;
    return 0;

failed:
    mlf_source_close(s);
    return -1;
}

const ml_stream_info *mlf_source_info(const mlf_source *source)
{
    return &source->info;
}

const uint32_t *mlf_source_triangles(const mlf_source *source, uint32_t *count)
{
    *count = source->triangle_count;
    return source->triangles;
}

void mlf_source_connectivity(const mlf_source *source, ml_conn_info *info)
{
    if (ml_decoder_get_connectivity(source->decoder, info) != ML_OK) memset(info, 0, sizeof(*info));
}

int mlf_source_next(mlf_source *s, float *xyz, char *err, size_t errlen)
{
    for (;;) {
        ml_status status = ml_decoder_pull_frame(s->decoder, xyz, NULL);
        int fed;
        if (status == ML_OK) {
            s->stalled_pushes = 0;
            return 1;
        }
        if (status == ML_END) {
            /* Defensive: never call a stream good that finish called incomplete. */
            if (s->finish_status < 0)
                return ended_early(s, err, errlen);
            return 0;
        }
        if (status < 0)
            return stream_error(s, status, err, errlen);
        fed = feed(s, err, errlen);
        if (fed == FEED_ERROR)
            return -1;
        if (fed == INPUT_OVER)
            return ended_early(s, err, errlen);
        /* The decoder refuses bytes only while a frame waits, yet none came out:
         * stop rather than spin forever. */
        if (fed == DECODER_FULL && ++s->stalled_pushes >= 2) {
            cli_set_error(err, errlen, "%s: the decoder stopped taking input without producing a "
                          "frame (byte offset %llu)", s->name,
                          (unsigned long long)(s->bytes_read - (s->block_len - s->block_pos)));
            return -1;
        }
        if (fed == FED)
            s->stalled_pushes = 0;
    }
}

uint64_t mlf_source_bytes_read(const mlf_source *source)
{
    return source->bytes_read;
}

void mlf_source_close(mlf_source *s)
{
    if (!s)
        return;
    ml_decoder_destroy(s->decoder);
    if (s->owns_file && s->file)
        fclose(s->file);
    free(s->block);
    free(s->name);
    free(s);
}
