/* Unit tests of the CLI's I/O modules: OBJ parsing and writing, frame folders,
 * PC2 reading and writing, staged outputs, the sequence reader and writer, the
 * metrics and the number parsers. Every file is written into a fresh temporary
 * folder, which is removed at the end. */
#include "testutil.h"

#include "cli_common.h"
#include "frame_folder.h"
#include "meshlift.h"
#include "metrics.h"
#include "mode_choice.h"
#include "obj.h"
#include "pc2.h"
#include "seq_reader.h"
#include "seq_writer.h"
#include "staged_output.h"

#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char tmpdir[64];

/* ------------------------------------------------------------------ helpers */

static const char *path_in(const char *name)
{
    static char buf[4][512];
    static int next;
    char *p = buf[next++ & 3];
    snprintf(p, 512, "%s/%s", tmpdir, name);
    return p;
}

static void write_bytes(const char *name, const void *data, size_t size)
{
    FILE *f = fopen(path_in(name), "wb");
    CHECK(f != NULL);
    if (!f)
        return;
    CHECK(fwrite(data, 1, size, f) == size);
    fclose(f);
}

static void write_text(const char *name, const char *text)
{
    write_bytes(name, text, strlen(text));
}

static int contains(const char *haystack, const char *needle)
{
    return strstr(haystack, needle) != NULL;
}

static void remove_tree(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return;
    if (S_ISDIR(st.st_mode)) {
        DIR *d = opendir(path);
        struct dirent *e;
        if (d) {
            while ((e = readdir(d)) != NULL) {
                char child[1024];
                if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
                    continue;
                snprintf(child, sizeof child, "%s/%s", path, e->d_name);
                remove_tree(child);
            }
            closedir(d);
        }
        rmdir(path);
    } else {
        unlink(path);
    }
}

static int count_entries(const char *path)
{
    DIR *d = opendir(path);
    struct dirent *e;
    int n = 0;
    if (!d)
        return -1;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            n++;
    closedir(d);
    return n;
}

static void put_u32(unsigned char *b, uint32_t v)
{
    b[0] = (unsigned char)v;
    b[1] = (unsigned char)(v >> 8);
    b[2] = (unsigned char)(v >> 16);
    b[3] = (unsigned char)(v >> 24);
}

static void put_f32(unsigned char *b, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(b, u);
}

/* A PC2 header with the given fields followed by data_bytes bytes of zeros. */
static void write_pc2_raw(const char *name, const char *magic, uint32_t version, uint32_t points,
                          uint32_t samples, size_t data_bytes)
{
    unsigned char *b = calloc(1, 32 + data_bytes);
    CHECK(b != NULL);
    if (!b)
        return;
    memcpy(b, magic, 12);
    put_u32(b + 12, version);
    put_u32(b + 16, points);
    put_f32(b + 20, 0.0f);
    put_f32(b + 24, 1.0f);
    put_u32(b + 28, samples);
    write_bytes(name, b, 32 + data_bytes);
    free(b);
}

/* ------------------------------------------------------------------ OBJ */

static void test_obj_forms(void)
{
    obj_mesh m;
    char err[CLI_ERR_SIZE] = "";
    /* Comments, blank lines, CRLF, w, vt/vn, every face form, a quad, a pentagon
     * and negative indices. */
    write_text("forms.obj",
               "# a comment\r\n"
               "\r\n"
               "mtllib x.mtl\n"
               "o thing\n"
               "v 0 0 0\n"
               "v 1 0 0 1.0\n"
               "v 1 1 0\r\n"
               "v 0 1 0   # trailing comment\n"
               "v 0.5 2 -1e-1\n"
               "vt 0 0\n"
               "vn 0 0 1\n"
               "s off\n"
               "f 1 2 3\n"
               "f 1/1 3/1 4/1\n"
               "f 1//1 2//1 5//1\n"
               "f 2/1/1 3/1/1 5/1/1\n"
               "f -5 -4 -3 -2\n"
               "\tf  1 2 3 4 5 \n");
    CHECK(obj_read_mesh(path_in("forms.obj"), &m, err, sizeof err) == 0);
    CHECK_MSG(err[0] == '\0', "%s", err);
    CHECK(m.vertex_count == 5);
    CHECK(m.triangle_count == 4 + 2 + 3);
    if (m.triangle_count == 9 && m.vertex_count == 5) {
        static const uint32_t want[27] = {
            0, 1, 2,  0, 2, 3,  0, 1, 4,  1, 2, 4,
            0, 1, 2,  0, 2, 3,                      /* quad via negative indices */
            0, 1, 2,  0, 2, 3,  0, 3, 4             /* pentagon fan */
        };
        CHECK(memcmp(m.triangles, want, sizeof want) == 0);
        CHECK(m.xyz[3] == 1.0f && m.xyz[4] == 0.0f);
        CHECK(m.xyz[12] == 0.5f && m.xyz[13] == 2.0f && m.xyz[14] == -0.1f);
    }
    obj_mesh_free(&m);

    /* Faces may come before the vertices they use (positive indices). */
    write_text("forward.obj", "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n");
    CHECK(obj_read_mesh(path_in("forward.obj"), &m, err, sizeof err) == 0);
    CHECK(m.triangle_count == 1);
    obj_mesh_free(&m);

    /* No final newline. */
    write_text("nonl.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3");
    CHECK(obj_read_mesh(path_in("nonl.obj"), &m, err, sizeof err) == 0);
    CHECK(m.triangle_count == 1);
    obj_mesh_free(&m);
}

/* The error for text must name file:line. */
static void check_obj_error(const char *name, const char *text, const char *where, const char *what)
{
    obj_mesh m;
    char err[CLI_ERR_SIZE] = "";
    char expect[600];
    write_text(name, text);
    CHECK_MSG(obj_read_mesh(path_in(name), &m, err, sizeof err) == -1, "%s parsed", name);
    snprintf(expect, sizeof expect, "%s:%s", path_in(name), where);
    CHECK_MSG(contains(err, expect), "'%s' lacks '%s'", err, expect);
    CHECK_MSG(contains(err, what), "'%s' lacks '%s'", err, what);
    CHECK(m.xyz == NULL && m.triangles == NULL);
}

/* The OBJ reader's numbers equal strtod's, rounded to float, whichever path reads
 * them (its fast paths take plain decimals within 10^+-22, exactly up to 15
 * significant digits, by an interval check beyond; strtod the rest): 3000
 * generated tokens of every shape, signs, leading and trailing zeros, dots first
 * and last, exponents in and out of that range, up to 25 digits, -0, and float
 * ties (where a value a little off rounds to the other float), some with digits
 * past the 19th. */
static void test_obj_numbers(void)
{
    enum { N = 3000 };
    static char tokens[N][64];
    obj_mesh m;
    char err[CLI_ERR_SIZE] = "";
    FILE *f = fopen(path_in("numbers.obj"), "wb");
    uint64_t x = 0x243F6A8885A308D3ull;
    unsigned i, bad = 0;
    CHECK(f != NULL);
    if (!f) return;
    for (i = 0; i < N; i++) {
        char *t = tokens[i];
        unsigned n = 0, digits, dot, j;
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        if (x & 1) t[n++] = '-'; else if (x & 2) t[n++] = '+';
        digits = 1 + (unsigned)((x >> 8) % 25);
        dot = (unsigned)((x >> 16) % (digits + 2));   /* digits + 1: no dot */
        for (j = 0; j < digits; j++) {
            if (j == dot) t[n++] = '.';
            /* a run of zeros now and then (leading, inner or trailing) */
            t[n++] = (char)('0' + ((x >> 24) & 4 ? 0 : (unsigned)((x >> (j % 40)) % 10)));
            if (j % 5 == 4) { x ^= x << 13; x ^= x >> 7; x ^= x << 17; }
        }
        if (dot == digits) t[n++] = '.';
        if ((x >> 40) % 3 == 0) {
            int e = (int)((x >> 44) % 49) - 30;   /* -30 .. 18: within float range */
            n += (unsigned)sprintf(t + n, "%s%d", (x >> 52) & 1 ? "E" : "e", e);
        }
        t[n] = '\0';
        if (i >= N - 400) {
            /* float ties: an odd integer in [2^24, 2^25) lies halfway between two
             * floats, so a double one unit off rounds it the other way; written
             * with fractional digits and exponents that cancel */
            static const char *const forms[6] = { "%s%lu", "%s%lu0e-1", "%s%lu00e-2", "%s%lu.000", "%s%lu000000e-6",
                                                  "%s%lu.0000000000000000001" };
            const unsigned long n = (1ul << 24) + 2 * (unsigned long)((x >> 20) % (1u << 23)) + 1;
            sprintf(t, forms[i % 6], (x & 1) ? "-" : "", n);
        }
        if (i >= N - 800 && i < N - 400) {
            /* a hair above a float tie, 18 digits: strtod's double is the tie itself
             * (rounded to even as a float) up to half a double unit above it, the
             * next double (rounded up) beyond: an estimate a unit off would differ */
            const unsigned long n = (1ul << 24) + 2 * (unsigned long)((x >> 20) % (1u << 23)) + 1;
            sprintf(t, "%s%lu.%010u", (x & 1) ? "-" : "", n, 10u + i % 20u);
        }
        if (i == 0) strcpy(t, "-0");
        if (i == 1) strcpy(t, "0.0000000000000000000001");
        if (i == 2) strcpy(t, "999999999999999e22");
        fprintf(f, "v %s 1 2\n", t);
    }
    fprintf(f, "f 1 2 3\n");
    fclose(f);
    CHECK_MSG(obj_read_mesh(path_in("numbers.obj"), &m, err, sizeof err) == 0, "%s", err);
    if (m.vertex_count != N) { obj_mesh_free(&m); CHECK(m.vertex_count == N); return; }
    for (i = 0; i < N; i++) {
        const float want = (float)strtod(tokens[i], NULL);
        if (memcmp(&want, &m.xyz[3 * i], sizeof want) != 0 && bad++ < 5)
            CHECK_MSG(0, "'%s' read as %.9g, strtod gives %.9g", tokens[i], m.xyz[3 * i], want);
    }
    CHECK_MSG(bad == 0, "%u of %u numbers differ from strtod", bad, N);
    obj_mesh_free(&m);
}

static void test_obj_errors(void)
{
    static const char nul_line[] = "v 0 0 0\nv 1\0 0 0\n";
    obj_mesh m;
    char err[CLI_ERR_SIZE] = "";

    check_obj_error("e1.obj", "v 0 0 0\nv 1 0 0\nv 1 x 0\n", "3:", "malformed number");
    check_obj_error("e2.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\n\nf 1 2 4\n", "5:", "out of range");
    check_obj_error("e3.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "3:", "at least 3");
    check_obj_error("e4.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 0 1 2\n", "4:", "index 0");
    check_obj_error("e5.obj", "v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 1 1 0\n", "3:", "out of range");
    check_obj_error("e6.obj", "v 0 0\n", "1:", "x, y and z");
    check_obj_error("e7.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1/ 2 3\n", "4:", "malformed face");
    check_obj_error("e8.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3x\n", "4:", "malformed face");
    check_obj_error("e9.obj", "v 0 nan 0\n", "1:", "not a finite");
    check_obj_error("e10.obj", "v 0 0 1e39\n", "1:", "not a finite");
    check_obj_error("e11.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3 99999999999999999999\n", "4:",
                    "out of range");

    write_bytes("nul.obj", nul_line, sizeof nul_line - 1);
    CHECK(obj_read_mesh(path_in("nul.obj"), &m, err, sizeof err) == -1);
    CHECK_MSG(contains(err, ":2:") && contains(err, "NUL"), "%s", err);

    write_text("empty.obj", "# nothing\n");
    CHECK(obj_read_mesh(path_in("empty.obj"), &m, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "no vertices"), "%s", err);

    CHECK(obj_read_mesh(path_in("missing.obj"), &m, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "missing.obj") && contains(err, "cannot open"), "%s", err);
}

static void test_obj_frames(void)
{
    obj_mesh first;
    float xyz[12];
    char err[CLI_ERR_SIZE] = "";

    write_text("f0.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
    CHECK(obj_read_mesh(path_in("f0.obj"), &first, err, sizeof err) == 0);

    /* Same faces written another way (negative indices, v/vt) are the same faces. */
    write_text("f1.obj", "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nf -4/1 -3/1 -2/1 -1/1\n");
    CHECK(obj_read_frame(path_in("f1.obj"), &first, xyz, err, sizeof err) == 0);
    CHECK(xyz[2] == 1.0f && xyz[9] == 0.0f && xyz[10] == 1.0f);

    write_text("more.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nf 1 2 3 4\n");
    CHECK(obj_read_frame(path_in("more.obj"), &first, xyz, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "more.obj:5:") && contains(err, "more vertices"), "%s", err);

    write_text("fewer.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n");
    CHECK(obj_read_frame(path_in("fewer.obj"), &first, xyz, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "fewer.obj:4:") && contains(err, "3 vertices"), "%s", err);

    write_text("fewer2.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\n");
    CHECK(obj_read_frame(path_in("fewer2.obj"), &first, xyz, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "fewer2.obj:3:") && contains(err, "3 vertices"), "%s", err);

    write_text("otherface.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 4 3\n");
    CHECK(obj_read_frame(path_in("otherface.obj"), &first, xyz, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "otherface.obj:6:") && contains(err, "differs"), "%s", err);

    write_text("noface.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n");
    CHECK(obj_read_frame(path_in("noface.obj"), &first, xyz, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "noface.obj:4:") && contains(err, "triangles"), "%s", err);

    obj_mesh_free(&first);
}

static void test_obj_write(void)
{
    static const float xyz[9] = {0.1f, -2.5f, 3.0f, 1e-7f, 12345.678f, 0.0f, 1.0f / 3.0f, 2.0f, 4.0f};
    static const uint32_t tri[3] = {0, 1, 2};
    obj_mesh m;
    char err[CLI_ERR_SIZE] = "";
    CHECK(obj_write_file(path_in("w.obj"), xyz, 3, tri, 1, err, sizeof err) == 0);
    CHECK(obj_read_mesh(path_in("w.obj"), &m, err, sizeof err) == 0);
    CHECK(m.vertex_count == 3 && m.triangle_count == 1);
    /* %.9g gives every float back exactly. */
    if (m.vertex_count == 3)
        CHECK(memcmp(m.xyz, xyz, sizeof xyz) == 0);
    if (m.triangle_count == 1)
        CHECK(memcmp(m.triangles, tri, sizeof tri) == 0);
    obj_mesh_free(&m);
}

/* obj_write's numbers are printf's "%.9g", character for character, whichever way
 * it formats them (its own digits for 1e-4 <= |v| < 1e9 away from a rounding half,
 * snprintf else): 200000 floats, a quarter of them random bit patterns (every
 * exponent, subnormals, infinities and NaNs), the others coordinates of every
 * scale, values just below powers of ten (rounding up to the next), integers,
 * and -0. */
static void test_obj_write_numbers(void)
{
    enum { N = 200000 };
    float *xyz = (float *)malloc(3 * sizeof(float) * N);
    uint32_t tri[3] = {0, 1, 2}, i;
    uint64_t x = 0x9E3779B97F4A7C15ull;
    char line[256], want[256];
    unsigned bad = 0, lines = 0;
    FILE *f;
    CHECK(xyz != NULL);
    if (!xyz) return;
    for (i = 0; i < 3 * N; i++) {
        uint32_t bits;
        float v;
        x ^= x << 13; x ^= x >> 7; x ^= x << 17;
        bits = (uint32_t)(x >> 32);
        switch (i % 8) {
        case 0: case 1: memcpy(&v, &bits, sizeof v); break;                       /* any pattern */
        case 2: v = (float)ldexp((double)(bits >> 8), (int)(x % 60) - 50); break;   /* every scale */
        case 3: v = (float)(int32_t)bits / 1024.0f; break;
        case 4: v = (float)pow(10.0, (double)((int)(x % 14) - 4)) * (1.0f - (float)(x >> 60) * 1e-9f); break;
        case 5: v = (float)(int32_t)(bits >> 4); break;                            /* integers */
        default: v = (float)((double)(int32_t)bits * 1e-9); break;
        }
        if (i == 0) v = -0.0f;
        xyz[i] = v;
    }
    f = fopen(path_in("numbers_w.obj"), "wb");
    CHECK(f != NULL && obj_write(f, xyz, N, tri, 1) == 0);
    if (f) fclose(f);
    f = fopen(path_in("numbers_w.obj"), "rb");
    CHECK(f != NULL);
    for (i = 0; f && i < N && fgets(line, sizeof line, f); i++, lines++) {
        snprintf(want, sizeof want, "v %.9g %.9g %.9g\n", xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
        if (strcmp(line, want) != 0 && bad++ < 5) CHECK_MSG(0, "obj_write wrote '%s', printf '%s'", line, want);
    }
    CHECK(lines == N);
    CHECK(f && fgets(line, sizeof line, f) && strcmp(line, "f 1 2 3\n") == 0);
    CHECK_MSG(bad == 0, "%u of %u vertex lines differ from printf's", bad, N);
    if (f) fclose(f);
    free(xyz);
}

/* ------------------------------------------------------------------ frame folders */

static void test_frame_names(void)
{
    CHECK(frame_name_compare("frame_2.obj", "frame_10.obj") < 0);
    CHECK(frame_name_compare("frame_10.obj", "frame_2.obj") > 0);
    CHECK(frame_name_compare("0001.obj", "0048.obj") < 0);
    CHECK(frame_name_compare("0009.obj", "0010.obj") < 0);
    CHECK(frame_name_compare("9.obj", "0010.obj") < 0);
    CHECK(frame_name_compare("a.obj", "a.obj") == 0);
    CHECK(frame_name_compare("01.obj", "1.obj") != 0);
    CHECK(frame_name_compare("01.obj", "1.obj") == -frame_name_compare("1.obj", "01.obj"));
    CHECK(frame_name_compare("shot1_f2.obj", "shot1_f10.obj") < 0);
    CHECK(frame_name_compare("shot2_f1.obj", "shot10_f1.obj") < 0);
    CHECK(frame_name_compare("99999999999999999999999.obj", "100000000000000000000000.obj") < 0);
}

static void test_frame_folder(void)
{
    frame_folder ff;
    char err[CLI_ERR_SIZE] = "";
    const char *tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

    CHECK(mkdir(path_in("ff"), 0700) == 0);
    write_text("ff/frame_10.obj", tri);
    write_text("ff/frame_2.obj", tri);
    write_text("ff/frame_1.OBJ", tri);
    write_text("ff/notes.txt", "not a frame");
    write_text("ff/.hidden.obj", tri);
    CHECK(mkdir(path_in("ff/sub.obj"), 0700) == 0);
    CHECK(frame_folder_open(path_in("ff"), &ff, err, sizeof err) == 0);
    CHECK(ff.count == 3);
    if (ff.count == 3) {
        CHECK(strcmp(ff.names[0], "frame_1.OBJ") == 0);
        CHECK(strcmp(ff.names[1], "frame_2.obj") == 0);
        CHECK(strcmp(ff.names[2], "frame_10.obj") == 0);
        CHECK(contains(frame_folder_path(&ff, 2), "ff/frame_10.obj"));
    }
    frame_folder_close(&ff);
    CHECK(frame_folder_open(path_in("no_such_folder"), &ff, err, sizeof err) == -1);
    CHECK(contains(err, "no_such_folder"));
}

/* ------------------------------------------------------------------ PC2 */

static void test_pc2_roundtrip(void)
{
    static const float f0[6] = {0, 1, 2, 3, 4, 5}, f1[6] = {-1.5f, 2.25f, 1e30f, 0, 0, 7};
    pc2_writer *w;
    pc2_reader *r;
    float back[6];
    unsigned char raw[32];
    FILE *f;
    char err[CLI_ERR_SIZE] = "";

    CHECK(pc2_writer_open(path_in("rt.pc2"), 2, 0.0f, 1.0f, &w, err, sizeof err) == 0);
    if (!w)
        return;
    CHECK(pc2_writer_frame(w, f0, err, sizeof err) == 0);
    CHECK(pc2_writer_frame(w, f1, err, sizeof err) == 0);
    CHECK(pc2_writer_close(w, err, sizeof err) == 0);

    /* The exact layout: magic, version 1, V = 2, T = 2, little-endian. */
    f = fopen(path_in("rt.pc2"), "rb");
    CHECK(f != NULL);
    if (f) {
        CHECK(fread(raw, 1, 32, f) == 32);
        fclose(f);
        CHECK(memcmp(raw, "POINTCACHE2\0", 12) == 0);
        CHECK(raw[12] == 1 && raw[13] == 0 && raw[14] == 0 && raw[15] == 0);
        CHECK(raw[16] == 2 && raw[17] == 0);
        CHECK(raw[24] == 0x00 && raw[25] == 0x00 && raw[26] == 0x80 && raw[27] == 0x3f); /* 1.0f */
        CHECK(raw[28] == 2 && raw[29] == 0 && raw[30] == 0 && raw[31] == 0);
    }

    CHECK(pc2_reader_open(path_in("rt.pc2"), &r, err, sizeof err) == 0);
    if (!r)
        return;
    CHECK(pc2_reader_point_count(r) == 2);
    CHECK(pc2_reader_sample_count(r) == 2);
    CHECK(pc2_reader_sample_rate(r) == 1.0f);
    CHECK(pc2_reader_next(r, back, err, sizeof err) == 1);
    CHECK(memcmp(back, f0, sizeof f0) == 0);
    CHECK(pc2_reader_next(r, back, err, sizeof err) == 1);
    CHECK(memcmp(back, f1, sizeof f1) == 0);
    CHECK(pc2_reader_next(r, back, err, sizeof err) == 0);
    pc2_reader_close(r);
}

static void check_pc2_error(const char *name, const char *what)
{
    pc2_reader *r = NULL;
    char err[CLI_ERR_SIZE] = "";
    CHECK_MSG(pc2_reader_open(path_in(name), &r, err, sizeof err) == -1, "%s opened", name);
    CHECK(r == NULL);
    CHECK_MSG(contains(err, name) && contains(err, what), "'%s' lacks '%s'", err, what);
}

static void test_pc2_errors(void)
{
    pc2_reader *r = NULL;
    char err[CLI_ERR_SIZE] = "";

    write_pc2_raw("magic.pc2", "POINTCACHE3\0", 1, 1, 1, 12);
    check_pc2_error("magic.pc2", "not a PC2");
    write_pc2_raw("version.pc2", "POINTCACHE2\0", 2, 1, 1, 12);
    check_pc2_error("version.pc2", "version");
    write_pc2_raw("points.pc2", "POINTCACHE2\0", 1, 0, 1, 0);
    check_pc2_error("points.pc2", "number of points");
    write_pc2_raw("negative.pc2", "POINTCACHE2\0", 1, 0xffffffffu, 1, 12);
    check_pc2_error("negative.pc2", "number of points");
    write_pc2_raw("samples.pc2", "POINTCACHE2\0", 1, 1, 0x80000000u, 12);
    check_pc2_error("samples.pc2", "number of samples");
    /* The header promises 1000 samples of 10 points; the file has one. */
    write_pc2_raw("short.pc2", "POINTCACHE2\0", 1, 10, 1000, 120);
    check_pc2_error("short.pc2", "truncated");
    write_pc2_raw("huge.pc2", "POINTCACHE2\0", 1, 0x7fffffffu, 0x7fffffffu, 12);
    check_pc2_error("huge.pc2", "points");
    write_pc2_raw("long.pc2", "POINTCACHE2\0", 1, 1, 1, 24);
    check_pc2_error("long.pc2", "does not match");
    write_bytes("tiny.pc2", "POINT", 5);
    check_pc2_error("tiny.pc2", "too short");

    /* A NaN in the data is reported with its sample and point. */
    {
        unsigned char b[32 + 24];
        memcpy(b, "POINTCACHE2\0", 12);
        put_u32(b + 12, 1);
        put_u32(b + 16, 2);
        put_f32(b + 20, 0.0f);
        put_f32(b + 24, 1.0f);
        put_u32(b + 28, 1);
        memset(b + 32, 0, 24);
        put_u32(b + 32 + 16, 0x7fc00000u); /* point 1, y */
        write_bytes("nan.pc2", b, sizeof b);
    }
    CHECK(pc2_reader_open(path_in("nan.pc2"), &r, err, sizeof err) == 0);
    if (r) {
        float two[6];
        CHECK(pc2_reader_next(r, two, err, sizeof err) == -1);
        CHECK_MSG(contains(err, "point 1") && contains(err, "finite"), "%s", err);
        pc2_reader_close(r);
    }
}

/* ------------------------------------------------------------------ sequence reader */

static void test_seq_reader_folder(void)
{
    seq_reader *r = NULL;
    float xyz[9];
    uint32_t count, num, den;
    const uint32_t *tri;
    char err[CLI_ERR_SIZE] = "";
    int i;

    CHECK(mkdir(path_in("seq"), 0700) == 0);
    for (i = 0; i < 12; i++) {
        char name[64], text[128];
        snprintf(name, sizeof name, "seq/f%d.obj", i);
        snprintf(text, sizeof text, "v %d 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", i);
        write_text(name, text);
    }
    CHECK(seq_reader_open(path_in("seq"), NULL, 0, &r, err, sizeof err) == 0);
    if (!r)
        return;
    CHECK(seq_reader_vertex_count(r) == 3);
    CHECK(seq_reader_frame_count(r) == 12);
    CHECK(seq_reader_fps(r, &num, &den) == 0);
    tri = seq_reader_triangles(r, &count);
    CHECK(count == 1 && tri && tri[0] == 0 && tri[1] == 1 && tri[2] == 2);
    for (i = 0; i < 12; i++) {
        CHECK(seq_reader_next(r, xyz, err, sizeof err) == 1);
        CHECK_MSG(xyz[0] == (float)i, "frame %d has x %g", i, xyz[0]);
    }
    CHECK(seq_reader_next(r, xyz, err, sizeof err) == 0);
    seq_reader_close(r);

    /* A frame with an extra vertex stops the sequence, naming the file and line. */
    write_text("seq/f7.obj", "v 7 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\nf 1 2 3\n");
    CHECK(seq_reader_open(path_in("seq"), NULL, 0, &r, err, sizeof err) == 0);
    if (!r)
        return;
    for (i = 0; i < 7; i++)
        CHECK(seq_reader_next(r, xyz, err, sizeof err) == 1);
    CHECK(seq_reader_next(r, xyz, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "seq/f7.obj:4:"), "%s", err);
    seq_reader_close(r);

    CHECK(mkdir(path_in("emptyseq"), 0700) == 0);
    CHECK(seq_reader_open(path_in("emptyseq"), NULL, 0, &r, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "emptyseq") && contains(err, "no .obj"), "%s", err);
    CHECK(seq_reader_open(path_in("seq"), path_in("seq/f0.obj"), 0, &r, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "topology"), "%s", err);
}

static void test_seq_reader_pc2(void)
{
    static const float f0[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    seq_reader *r = NULL;
    pc2_writer *w;
    float xyz[9];
    uint32_t count;
    char err[CLI_ERR_SIZE] = "";

    CHECK(pc2_writer_open(path_in("s.pc2"), 3, 0.0f, 1.0f, &w, err, sizeof err) == 0);
    if (w) {
        CHECK(pc2_writer_frame(w, f0, err, sizeof err) == 0);
        CHECK(pc2_writer_close(w, err, sizeof err) == 0);
    }
    write_text("s_topo.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 3 2 1\n");
    write_text("s_bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 3 2 1\n");

    CHECK(seq_reader_open(path_in("s.pc2"), path_in("s_topo.obj"), 0, &r, err, sizeof err) == 0);
    if (r) {
        const uint32_t *tri = seq_reader_triangles(r, &count);
        CHECK(count == 1 && tri && tri[0] == 2);
        CHECK(seq_reader_frame_count(r) == 1);
        CHECK(seq_reader_next(r, xyz, err, sizeof err) == 1);
        CHECK(memcmp(xyz, f0, sizeof f0) == 0);
        CHECK(seq_reader_next(r, xyz, err, sizeof err) == 0);
        seq_reader_close(r);
    }
    CHECK(seq_reader_open(path_in("s.pc2"), path_in("s_bad.obj"), 0, &r, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "s_bad.obj") && contains(err, "s.pc2") && contains(err, "4 vertices"),
              "%s", err);
    CHECK(seq_reader_open(path_in("s.pc2"), NULL, 0, &r, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "--topology"), "%s", err);
    CHECK(seq_reader_open(path_in("s.pc2"), NULL, SEQ_READER_FACES_OPTIONAL, &r, err, sizeof err) == 0);
    if (r) {
        CHECK(seq_reader_triangles(r, &count) == NULL && count == 0);
        CHECK(seq_reader_vertex_count(r) == 3);
        seq_reader_close(r);
    }
}

/* Encodes a small animation with the library, then reads it back as a .mlf. */
typedef struct byte_sink {
    FILE *file;
} byte_sink;

static int sink_write(void *user, const void *data, size_t size)
{
    byte_sink *s = user;
    return fwrite(data, 1, size, s->file) == size ? 0 : 1;
}

static void test_seq_reader_mlf(void)
{
    enum { V = 4, T = 20 };
    static const uint32_t tris[6] = {0, 1, 2, 0, 2, 3};
    ml_encoder_config config;
    ml_encoder *enc = NULL;
    byte_sink sink;
    seq_reader *r = NULL;
    float xyz[3 * V];
    uint32_t count, num, den;
    char err[CLI_ERR_SIZE] = "";
    int t, i, got;
    long size;

    sink.file = fopen(path_in("a.mlf"), "wb");
    CHECK(sink.file != NULL);
    if (!sink.file)
        return;
    ml_encoder_config_default(&config);
    config.write = sink_write;
    config.write_user = &sink;
    config.lossless = 1;
    config.fps_num = 25;
    config.fps_den = 1;
    config.frame_count = T;
    CHECK(ml_encoder_create(&config, V, tris, 2, &enc) == ML_OK);
    for (t = 0; t < T && enc; t++) {
        for (i = 0; i < V; i++) {
            xyz[3 * i] = (float)(i & 1) + 0.01f * (float)t;
            xyz[3 * i + 1] = (float)(i >> 1);
            xyz[3 * i + 2] = 0.1f * (float)sin(0.3 * t + i);
        }
        CHECK(ml_encoder_push_frame(enc, xyz) == ML_OK);
    }
    if (enc)
        CHECK(ml_encoder_finish(enc) == ML_OK);
    ml_encoder_destroy(enc);
    size = ftell(sink.file);
    fclose(sink.file);

    CHECK(seq_reader_open(path_in("a.mlf"), NULL, 0, &r, err, sizeof err) == 0);
    CHECK_MSG(err[0] == '\0', "%s", err);
    if (r) {
        CHECK(seq_reader_vertex_count(r) == V);
        CHECK(seq_reader_frame_count(r) == T);
        CHECK(seq_reader_fps(r, &num, &den) == 1 && num == 25 && den == 1);
        CHECK(seq_reader_triangles(r, &count) != NULL && count == 2);
        t = 0;
        while ((got = seq_reader_next(r, xyz, err, sizeof err)) == 1)
            t++;
        CHECK_MSG(got == 0, "%s", err);
        CHECK(t == T);
        seq_reader_close(r);
    }

    /* The same stream cut short: an error with the file and byte offset. */
    if (size > 40) {
        FILE *in = fopen(path_in("a.mlf"), "rb");
        unsigned char *bytes = malloc((size_t)size);
        if (in && bytes && fread(bytes, 1, (size_t)size, in) == (size_t)size)
            write_bytes("cut.mlf", bytes, (size_t)size - 30);
        if (in)
            fclose(in);
        free(bytes);
        got = 0;
        if (seq_reader_open(path_in("cut.mlf"), NULL, 0, &r, err, sizeof err) == 0) {
            while ((got = seq_reader_next(r, xyz, err, sizeof err)) == 1) {}
            seq_reader_close(r);
        } else {
            got = -1;
        }
        CHECK(got == -1);
        CHECK_MSG(contains(err, "cut.mlf") && contains(err, "byte offset"), "%s", err);
    }

    write_text("text.mlf", "this is not a stream");
    CHECK(seq_reader_open(path_in("text.mlf"), NULL, 0, &r, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "text.mlf"), "%s", err);
}

/* ------------------------------------------------------------------ writer, staging */

static void test_seq_writer(void)
{
    static const float f[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const uint32_t tri[3] = {0, 1, 2};
    seq_writer *w = NULL;
    seq_reader *r = NULL;
    float back[9];
    char err[CLI_ERR_SIZE] = "";

    CHECK(seq_writer_open(path_in("out_frames"), 0, 3, tri, 1, &w, err, sizeof err) == 0);
    if (w) {
        CHECK(access(path_in("out_frames"), F_OK) != 0); /* not visible until finished */
        CHECK(seq_writer_frame(w, f, err, sizeof err) == 0);
        CHECK(seq_writer_frame(w, f, err, sizeof err) == 0);
        CHECK(seq_writer_finish(w, err, sizeof err) == 0);
    }
    CHECK(count_entries(path_in("out_frames")) == 2);
    CHECK(access(path_in("out_frames/frame_000001.obj"), F_OK) == 0);
    CHECK(seq_reader_open(path_in("out_frames"), NULL, 0, &r, err, sizeof err) == 0);
    if (r) {
        CHECK(seq_reader_frame_count(r) == 2);
        CHECK(seq_reader_next(r, back, err, sizeof err) == 1);
        CHECK(memcmp(back, f, sizeof f) == 0);
        seq_reader_close(r);
    }

    /* Existing output: refused without force, replaced with it. */
    CHECK(seq_writer_open(path_in("out_frames"), 0, 3, tri, 1, &w, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "already exists"), "%s", err);
    CHECK(seq_writer_open(path_in("out_frames"), 1, 3, tri, 1, &w, err, sizeof err) == 0);
    if (w) {
        CHECK(seq_writer_frame(w, f, err, sizeof err) == 0);
        CHECK(seq_writer_finish(w, err, sizeof err) == 0);
    }
    CHECK(count_entries(path_in("out_frames")) == 1);

    /* An aborted write leaves nothing, and the old output stays. */
    CHECK(seq_writer_open(path_in("out_frames"), 1, 3, tri, 1, &w, err, sizeof err) == 0);
    if (w) {
        CHECK(seq_writer_frame(w, f, err, sizeof err) == 0);
        CHECK(seq_writer_frame(w, f, err, sizeof err) == 0);
        seq_writer_abort(w);
    }
    CHECK(count_entries(path_in("out_frames")) == 1);

    CHECK(seq_writer_open(path_in("o.pc2"), 0, 3, tri, 1, &w, err, sizeof err) == 0);
    if (w) {
        CHECK(seq_writer_frame(w, f, err, sizeof err) == 0);
        CHECK(seq_writer_finish(w, err, sizeof err) == 0);
    }
    CHECK(seq_reader_open(path_in("o.pc2"), NULL, SEQ_READER_FACES_OPTIONAL, &r, err, sizeof err) == 0);
    if (r) {
        CHECK(seq_reader_frame_count(r) == 1);
        seq_reader_close(r);
    }
    CHECK(seq_writer_open(path_in("x.obj"), 0, 3, tri, 1, &w, err, sizeof err) == -1);
}

static void test_staged_output(void)
{
    staged_output s;
    char err[CLI_ERR_SIZE] = "";
    FILE *f;
    char text[16] = "";
    int entries_before;

    write_text("stage.txt", "old");
    entries_before = count_entries(tmpdir);
    CHECK(staged_output_begin(&s, path_in("stage.txt"), 0, 0, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "stage.txt") && contains(err, "--force"), "%s", err);
    CHECK(staged_output_begin(&s, path_in("stage.txt"), 0, 1, err, sizeof err) == 0);
    CHECK(count_entries(tmpdir) == entries_before + 1);
    f = fopen(s.temp_path, "wb");
    if (f) {
        fputs("new", f);
        fclose(f);
    }
    staged_output_abort(&s);
    CHECK(count_entries(tmpdir) == entries_before);

    CHECK(staged_output_begin(&s, path_in("stage.txt"), 0, 1, err, sizeof err) == 0);
    f = fopen(s.temp_path, "wb");
    if (f) {
        fputs("new", f);
        fclose(f);
    }
    CHECK(staged_output_commit(&s, err, sizeof err) == 0);
    CHECK(count_entries(tmpdir) == entries_before);
    f = fopen(path_in("stage.txt"), "rb");
    if (f) {
        CHECK(fgets(text, sizeof text, f) != NULL);
        fclose(f);
    }
    CHECK(strcmp(text, "new") == 0);

    /* A folder of non-frames is never replaced, even with force. */
    CHECK(mkdir(path_in("keep"), 0700) == 0);
    write_text("keep/data.txt", "x");
    CHECK(staged_output_begin(&s, path_in("keep"), 1, 1, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "data.txt"), "%s", err);
    CHECK(staged_output_begin(&s, path_in("no_dir/out.pc2"), 0, 0, err, sizeof err) == -1);
    CHECK_MSG(contains(err, "no_dir/out.pc2"), "%s", err);
}

/* ------------------------------------------------------------------ metrics */

static int near(double a, double b)
{
    return fabs(a - b) <= 1e-12 * (fabs(b) > 1.0 ? fabs(b) : 1.0);
}

static void test_metrics(void)
{
    /* Two vertices, two frames. A: (0,0,0) (2,0,0), then (0,1,0) (2,1,0).
     * B equals A except vertex 1 of frame 0, which is 1 off in z.
     *   ||G - G'||^2 = 1
     *   frame means (1,0,0) and (1,1,0); deviations +-1 in x: ||G - E(G)||^2 = 4
     *   KG = 100 * 1 / 2 = 50 %
     *   RMSE = sqrt(1 / 12); bounding-box diagonal of A's first frame = 2
     *   max error = 1; worst frame 0 with RMSE sqrt(1 / 6) */
    static const float a0[6] = {0, 0, 0, 2, 0, 0}, a1[6] = {0, 1, 0, 2, 1, 0};
    static const float b0[6] = {0, 0, 0, 2, 0, 1};
    metrics m;
    metrics_result r;

    metrics_init(&m, 2);
    metrics_add_frame(&m, a0, b0);
    metrics_add_frame(&m, a1, a1);
    metrics_get(&m, &r);
    CHECK(r.frames == 2);
    CHECK_MSG(near(r.kg_error_percent, 50.0), "KG %.17g", r.kg_error_percent);
    CHECK(near(r.rmse, sqrt(1.0 / 12.0)));
    CHECK(near(r.diagonal, 2.0));
    CHECK(near(r.rmse_over_diag, sqrt(1.0 / 12.0) / 2.0));
    CHECK(near(r.max_error, 1.0));
    CHECK(near(r.max_error_over_diag, 0.5));
    CHECK(r.worst_frame == 0);
    CHECK(near(r.worst_frame_rmse, sqrt(1.0 / 6.0)));
    CHECK(near(r.worst_frame_rmse_over_diag, sqrt(1.0 / 6.0) / 2.0));

    /* The worst frame may come later; identical sequences give exactly 0. */
    metrics_init(&m, 2);
    metrics_add_frame(&m, a1, a1);
    metrics_add_frame(&m, a0, b0);
    metrics_get(&m, &r);
    CHECK(r.worst_frame == 1);
    CHECK(near(r.kg_error_percent, 50.0));
    metrics_init(&m, 2);
    metrics_add_frame(&m, a0, a0);
    metrics_get(&m, &r);
    CHECK(r.kg_error_percent == 0.0 && r.rmse == 0.0 && r.max_error == 0.0);

    /* Far from the origin the mean deviation must not cancel away. */
    {
        static const float f0[6] = {1e6f, 0, 0, 1e6f + 2, 0, 0};
        static const float g0[6] = {1e6f, 0, 0, 1e6f + 2, 0, 1};
        metrics_init(&m, 2);
        metrics_add_frame(&m, f0, g0);
        metrics_get(&m, &r);
        CHECK_MSG(near(r.kg_error_percent, 100.0 * 1.0 / sqrt(2.0)), "KG %.17g", r.kg_error_percent);
    }
}

/* ------------------------------------------------------------------ parsers */

static void test_parsers(void)
{
    uint32_t n = 0, d = 0, v = 0;
    double x = 0;

    CHECK(cli_parse_fps("29.97", &n, &d) == 0 && n == 2997 && d == 100);
    CHECK(cli_parse_fps("30", &n, &d) == 0 && n == 30 && d == 1);
    CHECK(cli_parse_fps("30.0", &n, &d) == 0 && n == 30 && d == 1);
    CHECK(cli_parse_fps("23.976", &n, &d) == 0 && n == 2997 && d == 125);
    CHECK(cli_parse_fps("30000/1001", &n, &d) == 0 && n == 30000 && d == 1001);
    CHECK(cli_parse_fps("60/2", &n, &d) == 0 && n == 30 && d == 1);
    CHECK(cli_parse_fps("0", &n, &d) == -1);
    CHECK(cli_parse_fps("0.0", &n, &d) == -1);
    CHECK(cli_parse_fps("30/0", &n, &d) == -1);
    CHECK(cli_parse_fps("-30", &n, &d) == -1);
    CHECK(cli_parse_fps("1e3", &n, &d) == -1);
    CHECK(cli_parse_fps("30.", &n, &d) == -1);
    CHECK(cli_parse_fps("", &n, &d) == -1);
    CHECK(cli_parse_fps("99999999999.999999999", &n, &d) == -1);

    CHECK(cli_parse_uint32("8", 0, 8, &v) == 0 && v == 8);
    CHECK(cli_parse_uint32("9", 0, 8, &v) == -1);
    CHECK(cli_parse_uint32("-1", 0, 8, &v) == -1);
    CHECK(cli_parse_uint32(" 1", 0, 8, &v) == -1);
    CHECK(cli_parse_uint32("1x", 0, 8, &v) == -1);
    CHECK(cli_parse_uint32("99999999999999999999", 0, UINT32_MAX, &v) == -1);
    CHECK(cli_parse_uint32("4294967295", 0, UINT32_MAX, &v) == 0 && v == UINT32_MAX);

    CHECK(cli_parse_double("75.5", &x) == 0 && x == 75.5);
    CHECK(cli_parse_double("nan", &x) == -1);
    CHECK(cli_parse_double("1e999", &x) == -1);
    CHECK(cli_parse_double("5%", &x) == -1);
    CHECK(cli_parse_double("", &x) == -1);

    CHECK(cli_has_extension("a/B.PC2", ".pc2"));
    CHECK(!cli_has_extension("pc2", ".pc2"));
}

/* --mode auto's choice: the score (rate at equal error), the target first. */
static void test_mode_choice(void)
{
    mode_candidate c[2];
    mode_target t;
    memset(c, 0, sizeof c);
    c[0].mode_name = "lifting"; c[1].mode_name = "basis";
    c[0].usable = c[1].usable = 1;
    c[0].vertices = c[1].vertices = 1000; c[0].frames = c[1].frames = 100;
    /* 4 bpvf at KG 0.3% against 2 bpvf at KG 0.3%: the cheaper */
    c[0].bytes = 50000; c[0].kg_error = 0.3;
    c[1].bytes = 25000; c[1].kg_error = 0.3;
    CHECK(mode_choose(c, 2, NULL) == 1);
    /* 2 bpvf at 0.6% stands for 5 bpvf at 0.3%: worse than 4 bpvf at 0.3% */
    c[1].kg_error = 0.6;
    CHECK(fabs(mode_score(&c[1]) - (2.0 + 3.0 * log2(0.6))) < 1e-12);
    CHECK(mode_choose(c, 2, NULL) == 0);
    /* a KG target of 0.5%: the basis stream misses it (0.6 > 1.05 x 0.5) */
    t.kind = MODE_TARGET_KG; t.value = 0.5;
    c[1].kg_error = 0.3; c[1].bytes = 25000;
    c[0].kg_error = 0.52;   /* within 5% */
    CHECK(mode_choose(c, 2, &t) == 1);
    c[1].kg_error = 0.6;
    CHECK(mode_choose(c, 2, &t) == 0);
    /* both miss: the closer */
    c[0].kg_error = 0.7;
    CHECK(mode_choose(c, 2, &t) == 1);
    /* a rate target of 2 bpvf: the 4 bpvf stream is over, even at a far lower error */
    t.kind = MODE_TARGET_RATE; t.value = 2.0;
    c[0].bytes = 50000; c[0].kg_error = 0.001;
    c[1].bytes = 25000; c[1].kg_error = 0.3;
    CHECK(mode_choose(c, 2, &t) == 1);
    /* an unusable candidate is never chosen; a tie goes to the first */
    c[1].usable = 0;
    CHECK(mode_choose(c, 2, &t) == 0);
    c[1].usable = 1;
    c[1] = c[0];
    CHECK(mode_choose(c, 2, NULL) == 0);
}

int main(void)
{
    test_mode_choice();
    strcpy(tmpdir, "/tmp/meshlift_cli_io_XXXXXX");
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    test_parsers();
    test_obj_forms();
    test_obj_numbers();
    test_obj_write_numbers();
    test_obj_errors();
    test_obj_frames();
    test_obj_write();
    test_frame_names();
    test_frame_folder();
    test_pc2_roundtrip();
    test_pc2_errors();
    test_seq_reader_folder();
    test_seq_reader_pc2();
    test_seq_reader_mlf();
    test_seq_writer();
    test_staged_output();
    test_metrics();
    remove_tree(tmpdir);
    TEST_MAIN_END("test_cli_io");
}
