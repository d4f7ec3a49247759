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

    /* resilient mode: lost frames are filled so the output keeps every index */
    int resilient;
    uint32_t next_index;           /* the next frame index to hand out */
    uint32_t known_end;            /* frames the stream has, as the damage reports say */
    uint32_t lost;
    float *last, *pending;         /* the last frame handed out; a frame after a gap */
    int have_last, have_pending;
    uint32_t pending_index;

    uint32_t range_first, range_last;  /* the frames to hand out */
};

static void report_damage(void *user, const ml_damage *d)
{
    mlf_source *s = user;
    char type[5];
    int i;
    for (i = 0; i < 4; i++) {
        char c = d->chunk_type[i];
        type[i] = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ? c : '?';
    }
    type[4] = 0;
    if (d->frame_count > 0)
        fprintf(stderr, "meshlift: %s: damaged data at byte %llu (%s chunk: %s): frames %lu-%lu lost "
                "(each replaced by the nearest decoded frame); decoding resumed at byte %llu\n",
                s->name, (unsigned long long)d->offset, type, ml_status_string(d->status),
                (unsigned long)d->first_frame, (unsigned long)(d->first_frame + d->frame_count - 1),
                (unsigned long long)d->resume_offset);
    else
        fprintf(stderr, "meshlift: %s: damaged data at byte %llu (%s chunk: %s): no frame lost; "
                "decoding resumed at byte %llu\n", s->name, (unsigned long long)d->offset, type,
                ml_status_string(d->status), (unsigned long long)d->resume_offset);
    s->lost += d->frame_count;
    if (d->first_frame + d->frame_count > s->known_end)
        s->known_end = d->first_frame + d->frame_count;
}

enum { FED = 1, INPUT_OVER = 0, FEED_ERROR = -1, DECODER_FULL = 2 };

/* The command's --mesh, for every source it opens (one command per process). */
static const ml_mesh *command_mesh;

void mlf_source_use_mesh(const ml_mesh *mesh) { command_mesh = mesh; }

static int stream_error(const mlf_source *s, ml_status status, char *err, size_t errlen)
{
    const char *chunk = ml_decoder_error_chunk(s->decoder);
    ml_conn_name named;
    char which[96] = "";
    if (status == ML_ERR_NEED_MESH && ml_decoder_get_conn_name(s->decoder, &named) == ML_OK && named.external)
        /* the name the clip carries, to find the stream it needs by (meshlift info prints each stream's) */
        sprintf(which, ": the stream whose CONN payload is %lu bytes with FNV-1a hash %016llx",
                (unsigned long)named.payload_bytes, (unsigned long long)named.hash);
    if (status == ML_ERR_NEED_MESH)
        cli_set_error(err, errlen, command_mesh
                      ? "%s: its connectivity is another stream's (CONN method 2%s), and not the --mesh stream's "
                        "(another mesh, or other order options)"
                      : "%s: its connectivity is another stream's (CONN method 2%s): give that stream with --mesh FILE",
                      s->name, which);
    else if (chunk[0])
        cli_set_error(err, errlen, "%s: %s (the %s chunk at byte offset %llu)", s->name,
                      ml_status_string(status), chunk, (unsigned long long)ml_decoder_error_offset(s->decoder));
    else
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

/* feed(), and a stop when the decoder twice refused bytes yet gave no frame (it
 * refuses them only while a frame waits), rather than spinning forever. */
static int feed_checked(mlf_source *s, char *err, size_t errlen)
{
    const int fed = feed(s, err, errlen);
    if (fed == DECODER_FULL && ++s->stalled_pushes >= 2) {
        cli_set_error(err, errlen, "%s: the decoder stopped taking input without producing a "
                      "frame (byte offset %llu)", s->name,
                      (unsigned long long)(s->bytes_read - (s->block_len - s->block_pos)));
        return FEED_ERROR;
    }
    if (fed == FED)
        s->stalled_pushes = 0;
    return fed;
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

static int open_source(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                       ml_ancillary_fn on_ancillary, void *ancillary_user, int resilient,
                       mlf_source **out, char *err, size_t errlen);

int mlf_source_open_ex(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                       ml_ancillary_fn on_ancillary, void *ancillary_user,
                       mlf_source **out, char *err, size_t errlen)
{
    return open_source(path, on_chunk, chunk_user, on_ancillary, ancillary_user, 0, out, err, errlen);
}

int mlf_source_open_resilient(const char *path, ml_ancillary_fn on_ancillary, void *ancillary_user,
                              int resilient, mlf_source **out, char *err, size_t errlen)
{
    return open_source(path, NULL, NULL, on_ancillary, ancillary_user, resilient, out, err, errlen);
}

uint32_t mlf_source_frames_lost(const mlf_source *source) { return source->lost; }

static int open_source(const char *path, ml_chunk_fn on_chunk, void *chunk_user,
                       ml_ancillary_fn on_ancillary, void *ancillary_user, int resilient,
                       mlf_source **out, char *err, size_t errlen)
{
    ml_decoder_config config;
    ml_status status;
    mlf_source *s;
    const char *name = cli_display_name(path);

    *out = NULL;
    s = calloc(1, sizeof *s);
    if (!s || !(s->name = cli_copy_string(name)) || !(s->block = malloc(MLF_SOURCE_BLOCK))) {
        if (s)
            free(s->name);
        free(s);
        cli_set_error(err, errlen, "%s: out of memory", name);
        return -1;
    }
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
    config.mesh = command_mesh;
    s->range_last = 0xFFFFFFFFu;
    if (resilient) {
        config.resilient = 1;
        config.on_damage = report_damage;
        config.damage_user = s;
        s->resilient = 1;
    }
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
    if (s->resilient && (!(s->last = malloc(3 * sizeof(float) * (size_t)s->info.vertex_count)) ||
                         !(s->pending = malloc(3 * sizeof(float) * (size_t)s->info.vertex_count)))) {
        cli_set_error(err, errlen, "%s: out of memory", name);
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

void mlf_source_conn_name(const mlf_source *source, ml_conn_name *name)
{
    if (ml_decoder_get_conn_name(source->decoder, name) != ML_OK) memset(name, 0, sizeof(*name));
}

void mlf_source_connectivity(const mlf_source *source, ml_conn_info *info)
{
    if (ml_decoder_get_connectivity(source->decoder, info) != ML_OK) memset(info, 0, sizeof(*info));
}

/* Resilient mode: hands out frame next_index from what is held, if it can. */
static int fill_gap(mlf_source *s, float *xyz, int at_end)
{
    const size_t bytes = 3 * sizeof(float) * (size_t)s->info.vertex_count;
    if (s->have_pending) {
        if (s->next_index < s->pending_index) {
            memcpy(xyz, s->have_last ? s->last : s->pending, bytes);
        } else {
            memcpy(xyz, s->pending, bytes);
            memcpy(s->last, s->pending, bytes);
            s->have_last = 1;
            s->have_pending = 0;
        }
        s->next_index++;
        return 1;
    }
    if (at_end && s->have_last && s->next_index < s->known_end) {
        memcpy(xyz, s->last, bytes);   /* frames lost at the end of the stream */
        s->next_index++;
        return 1;
    }
    return 0;
}

static int next_resilient(mlf_source *s, float *xyz, char *err, size_t errlen);

/* The byte offset where the segment holding stream frame `frame` begins: right after
 * the critical chunk before its first GOPD (so a padding chunk in between is read).
 * Walks the chunk headers of the file, skipping payloads. 0 when the walk fails. */
static uint64_t segment_offset(mlf_source *s, uint32_t frame)
{
    const uint32_t K = s->info.segment_gops, G = 1u << s->info.levels;
    const uint64_t target = K ? (uint64_t)(frame / ((uint64_t)K * G)) * K : 0;
    uint64_t at = 8, after_critical = 8, gop = 0;
    unsigned char head[8];
    if (s->info.mode == ML_MODE_BASIS) {
        /* every BSEG starts a segment: its first frame and length are in its payload */
        unsigned char bh[18];
        for (;;) {
            uint32_t len;
            if (fseek(s->file, (long)at, SEEK_SET) != 0 || fread(bh, 1, 18, s->file) != 18) return 0;
            len = (uint32_t)bh[0] | (uint32_t)bh[1] << 8 | (uint32_t)bh[2] << 16 | (uint32_t)bh[3] << 24;
            if (memcmp(bh + 4, "BSEG", 4) == 0) {
                const uint32_t first = (uint32_t)bh[12] | (uint32_t)bh[13] << 8 | (uint32_t)bh[14] << 16 |
                                       (uint32_t)bh[15] << 24;
                const uint32_t frames = (uint32_t)bh[16] | (uint32_t)bh[17] << 8;
                if (frame < first) return 0;
                if (frame - first < frames) return first == 0 ? 0 : after_critical;
            }
            at += 12 + (uint64_t)len;
            if (bh[4] >= 'A' && bh[4] <= 'Z') after_critical = at;
            if (at > ((uint64_t)1 << 62) || (long)at < 0) return 0;
        }
    }
    if (target == 0) return 0;
    for (;;) {
        uint32_t len;
        if (fseek(s->file, (long)at, SEEK_SET) != 0 || fread(head, 1, 8, s->file) != 8) return 0;
        len = (uint32_t)head[0] | (uint32_t)head[1] << 8 | (uint32_t)head[2] << 16 | (uint32_t)head[3] << 24;
        if (memcmp(head + 4, "GOPD", 4) == 0 && gop++ == target) return after_critical;
        at += 12 + (uint64_t)len;
        if (head[4] >= 'A' && head[4] <= 'Z') after_critical = at;
        if (at > ((uint64_t)1 << 62) || (long)at < 0) return 0;
    }
}

int mlf_source_set_range(mlf_source *s, uint32_t first, uint32_t last, char *err, size_t errlen)
{
    uint64_t offset;
    s->range_first = first;
    s->range_last = last;
    s->next_index = first;
    if (first == 0 || !s->owns_file)
        return 0;
    offset = segment_offset(s, first);
    if (offset == 0) {
        /* no seek: decode from here and drop the frames before `first` */
        if (fseek(s->file, (long)s->bytes_read, SEEK_SET) != 0) {
            cli_set_error(err, errlen, "%s: cannot seek: %s", s->name, strerror(errno));
            return -1;
        }
        return 0;
    }
    if (ml_decoder_seek(s->decoder, offset) != ML_OK || fseek(s->file, (long)offset, SEEK_SET) != 0) {
        cli_set_error(err, errlen, "%s: cannot seek to byte %llu", s->name, (unsigned long long)offset);
        return -1;
    }
    s->block_pos = s->block_len = 0;
    s->bytes_read = offset;
    return 0;
}

int mlf_source_next(mlf_source *s, float *xyz, char *err, size_t errlen)
{
    if (s->resilient)
        return next_resilient(s, xyz, err, errlen);
    for (;;) {
        uint32_t index;
        ml_status status = ml_decoder_pull_frame(s->decoder, xyz, &index);
        int fed;
        if (status == ML_OK) {
            s->stalled_pushes = 0;
            if (index < s->range_first)
                continue;
            if (index > s->range_last)
                return 0;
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
        fed = feed_checked(s, err, errlen);
        if (fed == FEED_ERROR)
            return -1;
        if (fed == INPUT_OVER)
            return ended_early(s, err, errlen);
    }
}

static int next_resilient(mlf_source *s, float *xyz, char *err, size_t errlen)
{
    for (;;) {
        uint32_t index;
        ml_status status;
        int fed;
        if (s->next_index > s->range_last)
            return 0;
        if (fill_gap(s, xyz, 0))
            return 1;
        status = ml_decoder_pull_frame(s->decoder, s->pending, &index);
        if (status == ML_OK) {
            s->stalled_pushes = 0;
            if (index < s->range_first)
                continue;
            s->have_pending = 1;
            s->pending_index = index;
            continue;
        }
        if (status == ML_END) {
            if (fill_gap(s, xyz, 1))
                return 1;
            if (s->finish_status < 0)
                return ended_early(s, err, errlen);
            return 0;
        }
        if (status < 0)
            return stream_error(s, status, err, errlen);
        fed = feed_checked(s, err, errlen);
        if (fed == FEED_ERROR)
            return -1;
        if (fed == INPUT_OVER) {
            /* resilient: held input may still decode after finish */
            status = ml_decoder_pull_frame(s->decoder, s->pending, &index);
            if (status == ML_OK) {
                s->have_pending = 1;
                s->pending_index = index;
                continue;
            }
            if (status == ML_END)
                continue;
            return stream_error(s, status < 0 ? status : ML_ERR_TRUNCATED, err, errlen);
        }
    }
}

uint64_t mlf_source_bytes_read(const mlf_source *source)
{
    return source->bytes_read;
}

uint64_t mlf_source_decoder_peak_memory(const mlf_source *source)
{
    return ml_decoder_peak_memory(source->decoder);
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
    free(s->last);
    free(s->pending);
    free(s);
}
