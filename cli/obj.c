/* OBJ reading and writing (see obj.h). One parser serves both the first frame,
 * which builds the mesh, and later frames, which are checked against it while they
 * are read so a mismatch is reported at the line where it occurs. */
#include "obj.h"

#include "cli_common.h"
#include "line_reader.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

typedef struct obj_parser {
    const char *path;
    unsigned long line;
    char *err;
    size_t errlen;

    /* Building the first frame: grow these arrays. */
    obj_mesh *mesh;
    size_t vertex_capacity, triangle_capacity;
    /* Positive indices may point forward to vertices defined later, so they are
     * checked once the file is read: the largest one and where it was. */
    uint64_t max_index;
    unsigned long max_index_line;

    /* Reading a later frame: compare against this and write positions here. */
    const obj_mesh *expect;
    float *frame_xyz;

    uint32_t vertex_count, triangle_count;
} obj_parser;

static int fail(obj_parser *p, const char *fmt, ...) CLI_PRINTF(2, 3);

static int fail(obj_parser *p, const char *fmt, ...)
{
    char what[CLI_ERR_SIZE];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    cli_set_error(p->err, p->errlen, "%s:%lu: %s", p->path, p->line, what);
    return -1;
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/* Splits off the next white-space separated token, or returns NULL at the end. */
static char *next_token(char **cursor)
{
    char *s = *cursor, *start;
    while (is_blank(*s))
        s++;
    if (*s == '\0') {
        *cursor = s;
        return NULL;
    }
    start = s;
    while (*s != '\0' && !is_blank(*s))
        s++;
    if (*s != '\0')
        *s++ = '\0';
    *cursor = s;
    return start;
}

/* 10^0 .. 10^22, each exact in a double: the number reader's and writer's powers. */
static const double pow10_exact[23] = { 1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                        1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22 };

/* A plain decimal ([+-]digits[.digits][e[+-]digits]) whose power of ten, once
 * its digits are an integer m (the first 19 significant ones), is within 10^+-22
 * (exact in a double), without strtod, whose general algorithm was half of
 * `meshlift encode` on an OBJ folder. The reader keeps floats, so what must match
 * is (float)strtod(token):
 *  - up to 15 significant digits: m is exact too, and one IEEE multiply or divide
 *    of two exact values rounds correctly (Clinger's fast path): strtod's double;
 *  - more: m * 10^e is within 2^-51 of the decimal's value (m rounded to a
 *    double, the operation rounded, the digits past 19 dropped: 10^-18), and so is
 *    strtod's double; when the interval of 2^-46 around the result rounds to one
 *    float (it does unless the value is within 2^-46 of a midpoint between two
 *    floats), that float is strtod's, and the result is returned for it. Values
 *    outside 1e-37 .. 1e38 (subnormal floats, overflow) go to strtod.
 * Returns 0 with *value (whose float is strtod's float), else -1 (strtod decides). */
static int parse_decimal_fast(const char *s, double *value)
{
    uint64_t m = 0;
    int negative = 0, digits = 0, significant = 0, scale = 0, e = 0, dropped = 0;
    double v, lo, hi, a;
    if (*s == '-' || *s == '+') negative = *s++ == '-';
    for (; *s >= '0' && *s <= '9'; s++, digits++) {
        if (m == 0 && *s == '0') continue;          /* leading zeros carry nothing */
        if (significant < 19) {
            m = m * 10 + (uint64_t)(*s - '0');
            significant++;
        } else {
            scale++;                                /* a digit dropped before the dot */
            dropped = 1;
        }
    }
    if (*s == '.') {
        for (s++; *s >= '0' && *s <= '9'; s++, digits++) {
            if (m == 0 && *s == '0') { scale--; continue; }
            if (significant < 19) {
                m = m * 10 + (uint64_t)(*s - '0');
                significant++;
                scale--;
            } else {
                dropped = 1;
            }
        }
    }
    if (digits == 0) return -1;
    if (*s == 'e' || *s == 'E') {
        int eneg = 0, edigits = 0;
        s++;
        if (*s == '-' || *s == '+') eneg = *s++ == '-';
        for (; *s >= '0' && *s <= '9'; s++, edigits++) {
            if (e > 1000) return -1;
            e = e * 10 + (*s - '0');
        }
        if (edigits == 0) return -1;
        if (eneg) e = -e;
    }
    if (*s != '\0') return -1;
    if (m == 0) {
        *value = negative ? -0.0 : 0.0;
        return 0;
    }
    e += scale;
    if (e < -22 || e > 22) return -1;
    v = e >= 0 ? (double)m * pow10_exact[e] : (double)m / pow10_exact[-e];
    if (significant > 15 || dropped) {
        if (!(v > 1e-37 && v < 1e38)) return -1;
        a = v * 0x1p-46;
        lo = v - a;
        hi = v + a;
        if ((float)lo != (float)hi) return -1;     /* near a midpoint: strtod rounds */
    }
    *value = negative ? -v : v;
    return 0;
}

static int parse_real(const char *token, double *value)
{
    char *end;
    if (parse_decimal_fast(token, value) == 0) return 0;
    errno = 0;
    *value = strtod(token, &end);
    return (end != token && *end == '\0') ? 0 : -1;
}

/* Parses an optionally signed decimal integer at *s and advances past it. Values
 * too large to be any index saturate, which the range checks then reject. */
static int parse_int(const char **s, long long *value)
{
    const char *p = *s;
    int negative = 0;
    long long v = 0;
    if (*p == '-' || *p == '+')
        negative = *p++ == '-';
    if (*p < '0' || *p > '9')
        return -1;
    while (*p >= '0' && *p <= '9') {
        if (v < 1000000000000LL)
            v = v * 10 + (*p - '0');
        p++;
    }
    *value = negative ? -v : v;
    *s = p;
    return 0;
}

static int add_vertex(obj_parser *p, const float xyz[3])
{
    float *dst;
    if (p->expect) {
        if (p->vertex_count >= p->expect->vertex_count)
            return fail(p, "more vertices than the first frame (%lu)",
                        (unsigned long)p->expect->vertex_count);
        dst = p->frame_xyz + 3 * (size_t)p->vertex_count;
    } else {
        if (p->vertex_count >= CLI_MAX_VERTICES)
            return fail(p, "more than %lu vertices", (unsigned long)CLI_MAX_VERTICES);
        if (p->vertex_count == p->vertex_capacity) {
            size_t grown = p->vertex_capacity ? 2 * p->vertex_capacity : 1024;
            float *bigger = realloc(p->mesh->xyz, grown * 3 * sizeof(float));
            if (!bigger)
                return fail(p, "out of memory");
            p->mesh->xyz = bigger;
            p->vertex_capacity = grown;
        }
        dst = p->mesh->xyz + 3 * (size_t)p->vertex_count;
    }
    memcpy(dst, xyz, 3 * sizeof(float));
    p->vertex_count++;
    return 0;
}

static int parse_vertex(obj_parser *p, char *cursor)
{
    /* x y z, then optionally w or vertex colours: at most 7 numbers in all. */
    char *token;
    float xyz[3];
    int count = 0;
    while ((token = next_token(&cursor)) != NULL) {
        double value;
        if (count == 7)
            return fail(p, "too many numbers on a vertex line (expected x y z [w])");
        if (parse_real(token, &value) != 0)
            return fail(p, "malformed number '%.40s'", token);
        if (!isfinite(value) || fabs(value) > FLT_MAX)
            return fail(p, "coordinate '%.40s' is not a finite single-precision number", token);
        if (count < 3)
            xyz[count] = (float)value;
        count++;
    }
    if (count < 3)
        return fail(p, "a vertex needs x, y and z; found %d number%s", count,
                    count == 1 ? "" : "s");
    return add_vertex(p, xyz);
}

/* Parses one face corner "v", "v/vt", "v//vn" or "v/vt/vn" into a 0-based index. */
static int parse_corner(obj_parser *p, const char *token, uint32_t *index)
{
    const char *s = token;
    long long v, ignored;

    if (parse_int(&s, &v) != 0)
        return fail(p, "malformed face vertex '%.40s'", token);
    if (*s == '/') {
        s++;
        if (*s != '/' && parse_int(&s, &ignored) != 0)
            return fail(p, "malformed face vertex '%.40s'", token);
        if (*s == '/') {
            s++;
            if (parse_int(&s, &ignored) != 0)
                return fail(p, "malformed face vertex '%.40s'", token);
        }
    }
    if (*s != '\0')
        return fail(p, "malformed face vertex '%.40s'", token);

    if (v == 0)
        return fail(p, "vertex index 0 is invalid (OBJ indices start at 1)");
    if (v < 0) {
        long long resolved = (long long)p->vertex_count + v;
        if (resolved < 0)
            return fail(p, "relative vertex index %lld is out of range (%lu vertices so far)",
                        v, (unsigned long)p->vertex_count);
        *index = (uint32_t)resolved;
        return 0;
    }
    if (p->expect) {
        if (v > (long long)p->expect->vertex_count)
            return fail(p, "vertex index %lld is out of range (the first frame has %lu vertices)",
                        v, (unsigned long)p->expect->vertex_count);
    } else {
        if (v > (long long)CLI_MAX_VERTICES)
            return fail(p, "vertex index %lld is out of range", v);
        if ((uint64_t)v > p->max_index) {
            p->max_index = (uint64_t)v;
            p->max_index_line = p->line;
        }
    }
    *index = (uint32_t)(v - 1);
    return 0;
}

static int add_triangle(obj_parser *p, uint32_t a, uint32_t b, uint32_t c)
{
    if (p->expect) {
        const uint32_t *want;
        if (p->triangle_count >= p->expect->triangle_count)
            return fail(p, "more faces than the first frame (%lu triangles)",
                        (unsigned long)p->expect->triangle_count);
        want = p->expect->triangles + 3 * (size_t)p->triangle_count;
        if (want[0] != a || want[1] != b || want[2] != c)
            return fail(p, "face differs from the first frame (triangle %lu is %lu %lu %lu there, "
                        "%lu %lu %lu here)", (unsigned long)p->triangle_count + 1,
                        (unsigned long)want[0] + 1, (unsigned long)want[1] + 1,
                        (unsigned long)want[2] + 1, (unsigned long)a + 1,
                        (unsigned long)b + 1, (unsigned long)c + 1);
    } else {
        uint32_t *dst;
        if (p->triangle_count >= CLI_MAX_TRIANGLES)
            return fail(p, "more than %lu triangles", (unsigned long)CLI_MAX_TRIANGLES);
        if (p->triangle_count == p->triangle_capacity) {
            size_t grown = p->triangle_capacity ? 2 * p->triangle_capacity : 2048;
            uint32_t *bigger = realloc(p->mesh->triangles, grown * 3 * sizeof(uint32_t));
            if (!bigger)
                return fail(p, "out of memory");
            p->mesh->triangles = bigger;
            p->triangle_capacity = grown;
        }
        dst = p->mesh->triangles + 3 * (size_t)p->triangle_count;
        dst[0] = a;
        dst[1] = b;
        dst[2] = c;
    }
    p->triangle_count++;
    return 0;
}

static int parse_face(obj_parser *p, char *cursor)
{
    char *token;
    uint32_t first = 0, previous = 0;
    unsigned long corners = 0;
    while ((token = next_token(&cursor)) != NULL) {
        uint32_t index = 0;
        if (parse_corner(p, token, &index) != 0)
            return -1;
        if (corners == 0)
            first = index;
        else if (corners >= 2 && add_triangle(p, first, previous, index) != 0)
            return -1;
        previous = index;
        corners++;
    }
    if (corners < 3)
        return fail(p, "a face needs at least 3 vertices, this one has %lu", corners);
    return 0;
}

static int parse_line(obj_parser *p, char *line, size_t length)
{
    char *cursor = line, *hash, *keyword;
    if (memchr(line, '\0', length) != NULL)
        return fail(p, "the line contains a NUL byte (not a text OBJ file?)");
    hash = strchr(line, '#');
    if (hash)
        *hash = '\0';
    keyword = next_token(&cursor);
    if (!keyword)
        return 0;
    if (strcmp(keyword, "v") == 0)
        return parse_vertex(p, cursor);
    if (strcmp(keyword, "f") == 0)
        return parse_face(p, cursor);
    return 0; /* vt, vn, g, o, s, usemtl, ...: not needed for the animation */
}

static int parse_file(obj_parser *p)
{
    FILE *file = fopen(p->path, "rb");
    line_reader reader;
    int status = 0;

    if (!file) {
        cli_set_error(p->err, p->errlen, "%s: cannot open: %s", p->path, strerror(errno));
        return -1;
    }
    if (line_reader_init(&reader, file) != 0) {
        fclose(file);
        cli_set_error(p->err, p->errlen, "%s: out of memory", p->path);
        return -1;
    }
    for (;;) {
        char *line;
        size_t length;
        int got = line_reader_next(&reader, &line, &length);
        if (got == LINE_END)
            break;
        if (got != LINE_OK) {
            if (got == LINE_TOO_LONG)
                cli_set_error(p->err, p->errlen, "%s:%lu: line longer than %lu bytes", p->path,
                              reader.line_number + 1, (unsigned long)LINE_READER_MAX_LINE);
            else if (got == LINE_READ_ERROR)
                cli_set_error(p->err, p->errlen, "%s: read error: %s", p->path, strerror(errno));
            else
                cli_set_error(p->err, p->errlen, "%s: out of memory", p->path);
            status = -1;
            break;
        }
        p->line = reader.line_number;
        if (parse_line(p, line, length) != 0) {
            status = -1;
            break;
        }
    }
    line_reader_free(&reader);
    fclose(file);
    return status;
}

void obj_mesh_free(obj_mesh *mesh)
{
    free(mesh->xyz);
    free(mesh->triangles);
    memset(mesh, 0, sizeof *mesh);
}

int obj_read_mesh(const char *path, obj_mesh *mesh, char *err, size_t errlen)
{
    obj_parser p;
    memset(&p, 0, sizeof p);
    memset(mesh, 0, sizeof *mesh);
    p.path = path;
    p.err = err;
    p.errlen = errlen;
    p.mesh = mesh;

    if (parse_file(&p) != 0)
        goto failed;
    if (p.vertex_count == 0) {
        cli_set_error(err, errlen, "%s: no vertices ('v' lines) in the file", path);
        goto failed;
    }
    if (p.max_index > p.vertex_count) {
        cli_set_error(err, errlen, "%s:%lu: vertex index %lu is out of range (the file has %lu vertices)",
                      path, p.max_index_line, (unsigned long)p.max_index,
                      (unsigned long)p.vertex_count);
        goto failed;
    }
    mesh->vertex_count = p.vertex_count;
    mesh->triangle_count = p.triangle_count;
    return 0;

failed:
    obj_mesh_free(mesh);
    return -1;
}

int obj_read_frame(const char *path, const obj_mesh *topology, float *xyz,
                   char *err, size_t errlen)
{
    obj_parser p;
    memset(&p, 0, sizeof p);
    p.path = path;
    p.err = err;
    p.errlen = errlen;
    p.expect = topology;
    p.frame_xyz = xyz;

    if (parse_file(&p) != 0)
        return -1;
    if (p.vertex_count != topology->vertex_count) {
        cli_set_error(err, errlen, "%s:%lu: the file ends after %lu vertices; the first frame has %lu",
                      path, p.line, (unsigned long)p.vertex_count,
                      (unsigned long)topology->vertex_count);
        return -1;
    }
    if (p.triangle_count != topology->triangle_count) {
        cli_set_error(err, errlen, "%s:%lu: the file ends after %lu triangles; the first frame has %lu",
                      path, p.line, (unsigned long)p.triangle_count,
                      (unsigned long)topology->triangle_count);
        return -1;
    }
    return 0;
}

/* printf's "%.9g" of a float, the same characters, without printf where that is
 * sure: for 1e-4 <= |v| < 1e9 (the fixed notation of %.9g), v times the power of
 * ten that puts nine digits before the point is one IEEE multiply of exact
 * values, within 2^-53 of the exact product (at most 1.2e-7 at 1e9), so unless its
 * fraction is within 2.5e-7 of one half, rounding it to an integer gives the nine
 * digits printf rounds the exact value to. Near a half, outside that range, zero
 * and non-finite values: snprintf. printf was four fifths of `meshlift decode` to
 * an OBJ folder. Writes at most 32 characters and a NUL; returns the length. */
static int format_g9(float f, char *out)
{
    static const double below[14] = { 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9 };
    const double d = fabs((double)f);
    char digits[9];
    double sc, r, frac;
    uint32_t n;
    int k, i, len = 0, last;
    if (!(d >= 1e-4 && d < 1e9)) return snprintf(out, 33, "%.9g", (double)f);
    for (k = -4; d >= below[k + 5]; k++) continue;   /* 10^k <= d < 10^(k+1) */
    sc = d * pow10_exact[8 - k];                      /* in [1e8, 1e9) */
    r = floor(sc);
    frac = sc - r;
    if (fabs(frac - 0.5) < 2.5e-7) return snprintf(out, 33, "%.9g", (double)f);
    n = (uint32_t)r + (frac > 0.5);
    if (n == 1000000000u) {                           /* rounded up to the next power */
        n = 100000000u;
        if (++k == 9) return snprintf(out, 33, "%.9g", (double)f);
    }
    for (i = 8; i >= 0; i--, n /= 10) digits[i] = (char)('0' + n % 10);
    for (last = 8; last > k && last > 0 && digits[last] == '0'; last--) continue;   /* trailing zeros of the fraction */
    if (f < 0) out[len++] = '-';
    if (k < 0) {
        out[len++] = '0';
        out[len++] = '.';
        for (i = k + 1; i < 0; i++) out[len++] = '0';
        for (i = 0; i <= last; i++) out[len++] = digits[i];
    } else {
        for (i = 0; i <= k; i++) out[len++] = digits[i];
        if (last > k) {
            out[len++] = '.';
            for (i = k + 1; i <= last; i++) out[len++] = digits[i];
        }
    }
    out[len] = '\0';
    return len;
}

static int format_index(unsigned long v, char *out)
{
    char t[24];
    int n = 0, len = 0;
    do { t[n++] = (char)('0' + v % 10); v /= 10; } while (v);
    while (n) out[len++] = t[--n];
    return len;
}

int obj_write(FILE *file, const float *xyz, uint32_t vertex_count,
              const uint32_t *triangles, uint32_t triangle_count)
{
    char line[128];
    uint32_t i;
    int j, n;
    for (i = 0; i < vertex_count; i++) {
        const float *v = xyz + 3 * (size_t)i;
        n = 0;
        line[n++] = 'v';
        for (j = 0; j < 3; j++) {
            line[n++] = ' ';
            n += format_g9(v[j], line + n);
        }
        line[n++] = '\n';
        if (fwrite(line, 1, (size_t)n, file) != (size_t)n)
            return -1;
    }
    for (i = 0; i < triangle_count; i++) {
        const uint32_t *t = triangles + 3 * (size_t)i;
        n = 0;
        line[n++] = 'f';
        for (j = 0; j < 3; j++) {
            line[n++] = ' ';
            n += format_index((unsigned long)t[j] + 1, line + n);
        }
        line[n++] = '\n';
        if (fwrite(line, 1, (size_t)n, file) != (size_t)n)
            return -1;
    }
    return ferror(file) ? -1 : 0;
}

int obj_write_file(const char *path, const float *xyz, uint32_t vertex_count,
                   const uint32_t *triangles, uint32_t triangle_count,
                   char *err, size_t errlen)
{
    FILE *file = fopen(path, "wb");
    int failed;
    if (!file) {
        cli_set_error(err, errlen, "%s: cannot create: %s", path, strerror(errno));
        return -1;
    }
    failed = obj_write(file, xyz, vertex_count, triangles, triangle_count) != 0;
    if (fclose(file) != 0)
        failed = 1;
    if (failed) {
        cli_set_error(err, errlen, "%s: write error: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}
