/* PC2 reading and writing (see pc2.h). */
#include "pc2.h"

#include "cli_common.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char pc2_magic[12] = "POINTCACHE2"; /* the 12th byte is the NUL */

static uint32_t get_u32le(const unsigned char *b)
{
    return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
}

static void put_u32le(unsigned char *b, uint32_t v)
{
    b[0] = (unsigned char)(v & 0xff);
    b[1] = (unsigned char)((v >> 8) & 0xff);
    b[2] = (unsigned char)((v >> 16) & 0xff);
    b[3] = (unsigned char)((v >> 24) & 0xff);
}

/* Floats travel as their IEEE-754 bit patterns; memcpy keeps this free of aliasing
 * and alignment problems. */
static float get_f32le(const unsigned char *b)
{
    uint32_t bits = get_u32le(b);
    float f;
    memcpy(&f, &bits, sizeof f);
    return f;
}

static void put_f32le(unsigned char *b, float f)
{
    uint32_t bits;
    memcpy(&bits, &f, sizeof bits);
    put_u32le(b, bits);
}

/* A two's complement int32 stored in 32 bits. */
static int64_t get_i32le(const unsigned char *b)
{
    uint32_t u = get_u32le(b);
    return u >= 0x80000000u ? (int64_t)u - 0x100000000LL : (int64_t)u;
}

struct pc2_reader {
    FILE *file;
    char *path;
    uint32_t point_count, sample_count, next_sample;
    float start_frame, sample_rate;
    unsigned char *buffer; /* one sample's bytes */
};

static int reader_fail(pc2_reader *r, char *err, size_t errlen, const char *what)
{
    cli_set_error(err, errlen, "%s: %s", r->path, what);
    return -1;
}

int pc2_reader_open(const char *path, pc2_reader **out, char *err, size_t errlen)
{
    unsigned char header[PC2_HEADER_SIZE];
    struct stat st;
    pc2_reader *r;
    int64_t version, points, samples;
    uint64_t expected;
    char what[256];

    *out = NULL;
    r = calloc(1, sizeof *r);
    if (!r || !(r->path = cli_copy_string(path))) {
        free(r);
        cli_set_error(err, errlen, "%s: out of memory", path);
        return -1;
    }
    r->file = fopen(path, "rb");
    if (!r->file) {
        cli_set_error(err, errlen, "%s: cannot open: %s", path, strerror(errno));
        goto failed;
    }
    if (fstat(fileno(r->file), &st) != 0 || !S_ISREG(st.st_mode)) {
        reader_fail(r, err, errlen, "not a regular file");
        goto failed;
    }
    if (fread(header, 1, sizeof header, r->file) != sizeof header) {
        if (ferror(r->file))
            cli_set_error(err, errlen, "%s: read error: %s", path, strerror(errno));
        else
            reader_fail(r, err, errlen, "too short for a PC2 header (32 bytes)");
        goto failed;
    }
    if (memcmp(header, pc2_magic, sizeof pc2_magic) != 0) {
        reader_fail(r, err, errlen, "not a PC2 file (it does not start with \"POINTCACHE2\")");
        goto failed;
    }
    version = get_i32le(header + 12);
    points = get_i32le(header + 16);
    r->start_frame = get_f32le(header + 20);
    r->sample_rate = get_f32le(header + 24);
    samples = get_i32le(header + 28);
    if (version != 1) {
        snprintf(what, sizeof what, "unsupported PC2 version %lld (only 1 is known)",
                 (long long)version);
        reader_fail(r, err, errlen, what);
        goto failed;
    }
    if (points <= 0 || points > (int64_t)CLI_MAX_VERTICES) {
        snprintf(what, sizeof what, "invalid number of points %lld (must be 1 to %lu)",
                 (long long)points, (unsigned long)CLI_MAX_VERTICES);
        reader_fail(r, err, errlen, what);
        goto failed;
    }
    if (samples < 0) {
        snprintf(what, sizeof what, "invalid number of samples %lld", (long long)samples);
        reader_fail(r, err, errlen, what);
        goto failed;
    }
    /* At most 2^31 samples of 2^24 points of 12 bytes: fits easily in 64 bits. */
    expected = PC2_HEADER_SIZE + (uint64_t)samples * (uint64_t)points * 12u;
    if ((uint64_t)st.st_size != expected) {
        snprintf(what, sizeof what, "file size %llu does not match its header "
                 "(%lld points x %lld samples need %llu bytes)%s",
                 (unsigned long long)st.st_size, (long long)points, (long long)samples,
                 (unsigned long long)expected,
                 (uint64_t)st.st_size < expected ? "; the file is truncated" : "");
        reader_fail(r, err, errlen, what);
        goto failed;
    }
    r->point_count = (uint32_t)points;
    r->sample_count = (uint32_t)samples;
    /* the sample buffer comes with the first sample (pc2_reader_next), when the
     * file's size has shown the data are there: a 32-byte header of 2^24 points and
     * no samples allocates nothing */
    *out = r;
    return 0;

failed:
    pc2_reader_close(r);
    return -1;
}

uint32_t pc2_reader_point_count(const pc2_reader *reader) { return reader->point_count; }
uint32_t pc2_reader_sample_count(const pc2_reader *reader) { return reader->sample_count; }
float pc2_reader_start_frame(const pc2_reader *reader) { return reader->start_frame; }
float pc2_reader_sample_rate(const pc2_reader *reader) { return reader->sample_rate; }

int pc2_reader_next(pc2_reader *r, float *xyz, char *err, size_t errlen)
{
    size_t bytes = (size_t)r->point_count * 12u, i;
    if (r->next_sample >= r->sample_count)
        return 0;
    if (!r->buffer && !(r->buffer = malloc(bytes))) {
        cli_set_error(err, errlen, "%s: out of memory for a sample of %lu points", r->path,
                      (unsigned long)r->point_count);
        return -1;
    }
    if (fread(r->buffer, 1, bytes, r->file) != bytes) {
        /* The size was checked at open; only a concurrent change or an I/O error
         * can get us here. */
        if (ferror(r->file))
            cli_set_error(err, errlen, "%s: read error in sample %lu: %s", r->path,
                          (unsigned long)r->next_sample, strerror(errno));
        else
            cli_set_error(err, errlen, "%s: file ends inside sample %lu", r->path,
                          (unsigned long)r->next_sample);
        return -1;
    }
    for (i = 0; i < 3 * (size_t)r->point_count; i++) {
        xyz[i] = get_f32le(r->buffer + 4 * i);
        if (!isfinite(xyz[i])) {
            cli_set_error(err, errlen, "%s: sample %lu, point %lu: coordinate is not a finite number",
                          r->path, (unsigned long)r->next_sample, (unsigned long)(i / 3));
            return -1;
        }
    }
    r->next_sample++;
    return 1;
}

void pc2_reader_close(pc2_reader *reader)
{
    if (!reader)
        return;
    if (reader->file)
        fclose(reader->file);
    free(reader->buffer);
    free(reader->path);
    free(reader);
}

struct pc2_writer {
    FILE *file;
    char *path;
    uint32_t point_count, sample_count;
    unsigned char *buffer;
};

int pc2_writer_open(const char *path, uint32_t point_count, float start_frame,
                    float sample_rate, pc2_writer **out, char *err, size_t errlen)
{
    unsigned char header[PC2_HEADER_SIZE];
    pc2_writer *w;

    *out = NULL;
    if (point_count == 0 || point_count > CLI_MAX_VERTICES) {
        cli_set_error(err, errlen, "%s: cannot write %lu points to a PC2 file", path,
                      (unsigned long)point_count);
        return -1;
    }
    w = calloc(1, sizeof *w);
    if (!w || !(w->path = cli_copy_string(path)) ||
        !(w->buffer = malloc((size_t)point_count * 12u))) {
        if (w)
            free(w->path);
        free(w);
        cli_set_error(err, errlen, "%s: out of memory", path);
        return -1;
    }
    w->point_count = point_count;
    w->file = fopen(path, "wb");
    if (!w->file) {
        cli_set_error(err, errlen, "%s: cannot create: %s", path, strerror(errno));
        pc2_writer_abort(w);
        return -1;
    }
    memcpy(header, pc2_magic, sizeof pc2_magic);
    put_u32le(header + 12, 1);
    put_u32le(header + 16, point_count);
    put_f32le(header + 20, start_frame);
    put_f32le(header + 24, sample_rate);
    put_u32le(header + 28, 0);
    if (fwrite(header, 1, sizeof header, w->file) != sizeof header) {
        cli_set_error(err, errlen, "%s: write error: %s", path, strerror(errno));
        pc2_writer_abort(w);
        return -1;
    }
    *out = w;
    return 0;
}

int pc2_writer_frame(pc2_writer *w, const float *xyz, char *err, size_t errlen)
{
    size_t i, bytes = (size_t)w->point_count * 12u;
    if (w->sample_count >= 0x7fffffffu) {
        cli_set_error(err, errlen, "%s: too many samples for a PC2 file", w->path);
        return -1;
    }
    for (i = 0; i < 3 * (size_t)w->point_count; i++)
        put_f32le(w->buffer + 4 * i, xyz[i]);
    if (fwrite(w->buffer, 1, bytes, w->file) != bytes) {
        cli_set_error(err, errlen, "%s: write error: %s", w->path, strerror(errno));
        return -1;
    }
    w->sample_count++;
    return 0;
}

int pc2_writer_close(pc2_writer *w, char *err, size_t errlen)
{
    unsigned char count[4];
    int failed = 0;
    put_u32le(count, w->sample_count);
    if (fseek(w->file, 28, SEEK_SET) != 0 || fwrite(count, 1, 4, w->file) != 4)
        failed = 1;
    if (fclose(w->file) != 0)
        failed = 1;
    w->file = NULL;
    if (failed)
        cli_set_error(err, errlen, "%s: write error: %s", w->path, strerror(errno));
    pc2_writer_abort(w);
    return failed ? -1 : 0;
}

void pc2_writer_abort(pc2_writer *w)
{
    if (!w)
        return;
    if (w->file)
        fclose(w->file);
    free(w->buffer);
    free(w->path);
    free(w);
}
