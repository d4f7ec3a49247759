/* mlgen: generates synthetic animated meshes for the tests and the demo, so no
 * external data is needed.
 *
 *   mlgen OUT_PREFIX [--frames T] [--grid N] [--kind wave|twist|blob] [--walk A]
 *         [--obj-folder DIR]
 *
 * writes OUT_PREFIX.obj (frame 0 with its faces), OUT_PREFIX.pc2 (every frame) and,
 * with --obj-folder, DIR/frame_0.obj ... DIR/frame_<T-1>.obj (deliberately not
 * zero-padded, so a reader that sorts names as text instead of by number is caught).
 *
 * The motion is smooth and non-rigid (travelling waves, twisting, breathing) plus a
 * slow rigid rotation, so it compresses like a real animation. --walk makes a clip
 * of two characters (for the mixed mode's choice per segment): from the middle
 * frame on, every coordinate also follows a random walk of its own (deterministic),
 * motion with no structure shared across the mesh. The output depends
 * only on the arguments. This program is self-contained: it is built on its own
 * from this one file, so it carries its own small OBJ and PC2 writers. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

#define PI 3.14159265358979323846

static const char usage[] =
    "Usage: mlgen OUT_PREFIX [--frames T] [--grid N] [--kind wave|twist|blob]\n"
    "             [--walk A] [--obj-folder DIR]\n"
    "\n"
    "Writes OUT_PREFIX.obj (frame 0 with faces) and OUT_PREFIX.pc2 (all frames) of a\n"
    "synthetic animation; --obj-folder also writes one OBJ per frame into DIR.\n"
    "  --frames T   number of frames, 1 to 100000 (default 64)\n"
    "  --grid N     surface resolution, 3 to 1024 (default 64: 4096 vertices)\n"
    "  --kind K     wave: a torus with travelling waves (closed surface, default)\n"
    "               twist: a twisting, bending tube (open surface)\n"
    "               blob: a breathing, wobbling sphere (closed, with poles)\n"
    "  --walk A     from the middle frame on, each coordinate adds its own random\n"
    "               walk of steps up to A/2 (default 0: none): a clip of two characters\n";

/* The --walk steps: xorshift64, the same on every platform. */
static double walk_step(uint64_t *s, double amplitude)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return amplitude * ((double)(*s >> 11) / 9007199254740992.0 - 0.5);
}

typedef enum kind { KIND_WAVE, KIND_TWIST, KIND_BLOB } kind;

typedef struct mesh {
    unsigned long vertex_count, triangle_count;
    double *param;       /* two surface parameters per vertex */
    unsigned long *tris; /* 0-based */
} mesh;

/* ------------------------------------------------------------------ topology */

static void add_quad(mesh *m, unsigned long *t, unsigned long a, unsigned long b,
                     unsigned long c, unsigned long d)
{
    unsigned long *p = m->tris + 3 * *t;
    p[0] = a; p[1] = b; p[2] = c;
    p[3] = a; p[4] = c; p[5] = d;
    *t += 2;
}

static int build_mesh(mesh *m, kind k, unsigned long n)
{
    unsigned long i, j, t = 0;
    if (k == KIND_WAVE) {           /* torus: wraps in both directions */
        m->vertex_count = n * n;
        m->triangle_count = 2 * n * n;
    } else if (k == KIND_TWIST) {   /* tube: wraps around, open at both ends */
        m->vertex_count = n * n;
        m->triangle_count = 2 * n * (n - 1);
    } else {                        /* sphere: n-1 rings of n vertices and two poles */
        m->vertex_count = (n - 1) * n + 2;
        m->triangle_count = 2 * n + 2 * n * (n - 2);
    }
    m->param = malloc(2 * sizeof(double) * m->vertex_count);
    m->tris = malloc(3 * sizeof(unsigned long) * m->triangle_count);
    if (!m->param || !m->tris)
        return -1;

    if (k == KIND_WAVE || k == KIND_TWIST) {
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) {
                m->param[2 * (i * n + j)] = (double)i / (double)n;
                m->param[2 * (i * n + j) + 1] =
                    k == KIND_WAVE ? (double)j / (double)n : (double)j / (double)(n - 1);
            }
        for (i = 0; i < n; i++) {
            unsigned long i1 = (i + 1) % n;
            for (j = 0; j < (k == KIND_WAVE ? n : n - 1); j++) {
                unsigned long j1 = (j + 1) % n;
                add_quad(m, &t, i * n + j, i1 * n + j, i1 * n + j1, i * n + j1);
            }
        }
    } else {
        unsigned long rings = n - 1, top = rings * n, bottom = top + 1;
        for (i = 0; i < rings; i++)
            for (j = 0; j < n; j++) {
                m->param[2 * (i * n + j)] = (double)(i + 1) / (double)n; /* latitude 0..1 */
                m->param[2 * (i * n + j) + 1] = (double)j / (double)n;   /* longitude */
            }
        m->param[2 * top] = 0.0;
        m->param[2 * top + 1] = 0.0;
        m->param[2 * bottom] = 1.0;
        m->param[2 * bottom + 1] = 0.0;
        for (j = 0; j < n; j++) {
            unsigned long j1 = (j + 1) % n, *p = m->tris + 3 * t;
            p[0] = top; p[1] = j1; p[2] = j;
            p += 3;
            p[0] = bottom; p[1] = (rings - 1) * n + j; p[2] = (rings - 1) * n + j1;
            t += 2;
        }
        for (i = 0; i + 1 < rings; i++)
            for (j = 0; j < n; j++) {
                unsigned long j1 = (j + 1) % n;
                add_quad(m, &t, i * n + j, i * n + j1, (i + 1) * n + j1, (i + 1) * n + j);
            }
    }
    return 0;
}

/* ------------------------------------------------------------------ motion */

/* Rigid part shared by every kind: a slow rotation about y with a little tilt. */
static void rotate(double p[3], double time)
{
    double a = 0.35 * time, b = 0.15 * sin(0.5 * time);
    double x = p[0] * cos(a) + p[2] * sin(a);
    double z = -p[0] * sin(a) + p[2] * cos(a);
    double y = p[1] * cos(b) - z * sin(b);
    p[2] = p[1] * sin(b) + z * cos(b);
    p[0] = x;
    p[1] = y;
}

static void position(kind k, double s, double u, double time, double out[3])
{
    if (k == KIND_WAVE) {
        /* Torus (R = 1, r = 0.35) with two waves travelling around it. */
        double a = 2.0 * PI * s, b = 2.0 * PI * u;
        double r = 0.35 + 0.06 * sin(3.0 * a - 2.0 * time) + 0.03 * sin(5.0 * b + 4.0 * a + 3.0 * time);
        double ring = 1.0 + r * cos(b);
        out[0] = ring * cos(a);
        out[1] = r * sin(b) + 0.1 * sin(2.0 * a + time);
        out[2] = ring * sin(a);
    } else if (k == KIND_TWIST) {
        /* Tube of radius 0.4 along y in [-1, 1], twisting and bending over time. */
        double a = 2.0 * PI * s, h = 2.0 * u - 1.0;
        double twist = 1.2 * sin(0.8 * time) * h;
        double r = 0.4 + 0.05 * sin(4.0 * h + 2.0 * time);
        out[0] = r * cos(a + twist) + 0.3 * sin(0.6 * time) * h * h;
        out[1] = h;
        out[2] = r * sin(a + twist) + 0.2 * cos(0.7 * time) * h * h;
    } else {
        /* Unit sphere that breathes and wobbles. */
        double lat = PI * s, lon = 2.0 * PI * u;
        double r = 1.0 + 0.08 * sin(1.5 * time) + 0.12 * sin(3.0 * lat + time) * cos(2.0 * lon - 1.3 * time);
        out[0] = r * sin(lat) * cos(lon);
        out[1] = r * cos(lat);
        out[2] = r * sin(lat) * sin(lon);
    }
    rotate(out, time);
}

static void make_frame(const mesh *m, kind k, unsigned long frame, float *xyz)
{
    double time = (double)frame / 24.0; /* seconds at 24 frames per second */
    unsigned long i;
    for (i = 0; i < m->vertex_count; i++) {
        double p[3];
        position(k, m->param[2 * i], m->param[2 * i + 1], time, p);
        xyz[3 * i] = (float)p[0];
        xyz[3 * i + 1] = (float)p[1];
        xyz[3 * i + 2] = (float)p[2];
    }
}

/* ------------------------------------------------------------------ writers */

static void put_u32le(unsigned char *b, uint32_t v)
{
    b[0] = (unsigned char)(v & 0xff);
    b[1] = (unsigned char)((v >> 8) & 0xff);
    b[2] = (unsigned char)((v >> 16) & 0xff);
    b[3] = (unsigned char)((v >> 24) & 0xff);
}

/* Floats are stored as their IEEE-754 bit pattern, least significant byte first. */
static void put_f32le(unsigned char *b, float f)
{
    uint32_t bits;
    memcpy(&bits, &f, sizeof bits);
    put_u32le(b, bits);
}

static int write_obj(const char *path, const mesh *m, const float *xyz)
{
    FILE *f = fopen(path, "wb");
    unsigned long i;
    int failed = 0;
    if (!f) {
        fprintf(stderr, "mlgen: %s: cannot create: %s\n", path, strerror(errno));
        return -1;
    }
    fprintf(f, "# mlgen synthetic animation frame\n");
    for (i = 0; i < m->vertex_count; i++)
        fprintf(f, "v %.9g %.9g %.9g\n", xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    for (i = 0; i < m->triangle_count; i++)
        fprintf(f, "f %lu %lu %lu\n", m->tris[3 * i] + 1, m->tris[3 * i + 1] + 1,
                m->tris[3 * i + 2] + 1);
    if (ferror(f))
        failed = 1;
    if (fclose(f) != 0)
        failed = 1;
    if (failed) {
        fprintf(stderr, "mlgen: %s: write error: %s\n", path, strerror(errno));
        return -1;
    }
    return 0;
}

static int write_pc2_header(FILE *f, unsigned long points, unsigned long samples)
{
    unsigned char h[32];
    memcpy(h, "POINTCACHE2", 12); /* includes the terminating NUL */
    put_u32le(h + 12, 1);
    put_u32le(h + 16, (uint32_t)points);
    put_f32le(h + 20, 0.0f);  /* start frame */
    put_f32le(h + 24, 1.0f);  /* sample rate: one sample per frame */
    put_u32le(h + 28, (uint32_t)samples);
    return fwrite(h, 1, sizeof h, f) == sizeof h ? 0 : -1;
}

static int write_pc2_frame(FILE *f, const float *xyz, unsigned long points, unsigned char *buf)
{
    unsigned long i;
    for (i = 0; i < 3 * points; i++)
        put_f32le(buf + 4 * i, xyz[i]);
    return fwrite(buf, 1, 12 * points, f) == 12 * points ? 0 : -1;
}

/* ------------------------------------------------------------------ main */

static int parse_count(const char *text, unsigned long lo, unsigned long hi, unsigned long *out)
{
    char *end;
    unsigned long v;
    if (text[0] < '0' || text[0] > '9')
        return -1;
    errno = 0;
    v = strtoul(text, &end, 10);
    if (errno != 0 || *end != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int usage_error(const char *message, const char *value)
{
    fprintf(stderr, "mlgen: %s%s%s\n%s", message, value ? " " : "", value ? value : "", usage);
    return 2;
}

int main(int argc, char **argv)
{
    const char *prefix = NULL, *folder = NULL;
    unsigned long frames = 64, n = 64, t, c;
    kind k = KIND_WAVE;
    double walk_amplitude = 0.0, *walk = NULL;
    uint64_t walk_state = 0x9E3779B97F4A7C15ull;
    mesh m;
    float *xyz = NULL;
    unsigned char *buf = NULL;
    char *path = NULL;
    FILE *pc2 = NULL;
    int i, status = 1;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            fputs(usage, stdout);
            return 0;
        }
        if (a[0] == '-' && a[1] != '\0') {
            const char *v = i + 1 < argc ? argv[i + 1] : NULL;
            if (!v)
                return usage_error("missing value for", a);
            i++;
            if (strcmp(a, "--frames") == 0) {
                if (parse_count(v, 1, 100000, &frames) != 0)
                    return usage_error("--frames must be 1 to 100000, not", v);
            } else if (strcmp(a, "--grid") == 0) {
                if (parse_count(v, 3, 1024, &n) != 0)
                    return usage_error("--grid must be 3 to 1024, not", v);
            } else if (strcmp(a, "--kind") == 0) {
                if (strcmp(v, "wave") == 0) k = KIND_WAVE;
                else if (strcmp(v, "twist") == 0) k = KIND_TWIST;
                else if (strcmp(v, "blob") == 0) k = KIND_BLOB;
                else return usage_error("--kind must be wave, twist or blob, not", v);
            } else if (strcmp(a, "--walk") == 0) {
                char *end;
                walk_amplitude = strtod(v, &end);
                if (*end != '\0' || !(walk_amplitude >= 0.0 && walk_amplitude <= 1.0))
                    return usage_error("--walk must be a number from 0 to 1, not", v);
            } else if (strcmp(a, "--obj-folder") == 0) {
                folder = v;
            } else {
                return usage_error("unknown option", a);
            }
        } else if (!prefix) {
            prefix = a;
        } else {
            return usage_error("unexpected argument", a);
        }
    }
    if (!prefix)
        return usage_error("missing OUT_PREFIX", NULL);

    memset(&m, 0, sizeof m);
    path = malloc(strlen(prefix) + (folder ? strlen(folder) : 0) + 32);
    if (!path || build_mesh(&m, k, n) != 0 ||
        !(xyz = malloc(3 * sizeof(float) * m.vertex_count)) ||
        !(buf = malloc(12 * m.vertex_count)) ||
        !(walk = calloc(3 * m.vertex_count, sizeof(double)))) {
        fprintf(stderr, "mlgen: out of memory\n");
        goto done;
    }
    if (folder && mkdir(folder, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "mlgen: %s: cannot create the folder: %s\n", folder, strerror(errno));
        goto done;
    }
    sprintf(path, "%s.pc2", prefix);
    pc2 = fopen(path, "wb");
    if (!pc2 || write_pc2_header(pc2, m.vertex_count, frames) != 0) {
        fprintf(stderr, "mlgen: %s: cannot write: %s\n", path, strerror(errno));
        goto done;
    }
    for (t = 0; t < frames; t++) {
        make_frame(&m, k, t, xyz);
        for (c = 0; walk_amplitude > 0.0 && t >= frames / 2 && c < 3 * m.vertex_count; c++) {
            walk[c] += walk_step(&walk_state, walk_amplitude);
            xyz[c] += (float)walk[c];
        }
        if (write_pc2_frame(pc2, xyz, m.vertex_count, buf) != 0) {
            sprintf(path, "%s.pc2", prefix);
            fprintf(stderr, "mlgen: %s: write error: %s\n", path, strerror(errno));
            goto done;
        }
        if (t == 0) {
            sprintf(path, "%s.obj", prefix);
            if (write_obj(path, &m, xyz) != 0)
                goto done;
        }
        if (folder) {
            sprintf(path, "%s/frame_%lu.obj", folder, t);
            if (write_obj(path, &m, xyz) != 0)
                goto done;
        }
    }
    if (fclose(pc2) != 0) {
        pc2 = NULL;
        fprintf(stderr, "mlgen: %s.pc2: write error: %s\n", prefix, strerror(errno));
        goto done;
    }
    pc2 = NULL;
    status = 0;

done:
    if (pc2)
        fclose(pc2);
    free(path);
    free(m.param);
    free(m.tris);
    free(xyz);
    free(buf);
    free(walk);
    return status;
}
