/* Writes the fuzz harnesses' seed corpora, fuzz/corpus/<target>/seed-*, from real
 * small encodes made with the library (several filters, level counts, segment
 * lengths, lossless and lossy, short and partial GOPs, no frames), plus the
 * conformance vectors of spec/vectors (format versions 1 to 7). Each target gets
 * the streams in the framing its harness reads (fuzz/fuzz_*.c).
 * Usage: mkfuzzcorpus [repository root] (default .). Deterministic. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include "encoder_internal.h"
#include "meshlift.h"
#include "bytes.h"
#include "../fuzz/fuzz_mesh.h"

/* an encoded stream in memory (the fuzzers' known-mesh writer serves every encode) */
typedef fuzz_mesh_out blob;

static const char *root = ".";

static void put_file(const char *target, const char *name, const unsigned char *prefix, size_t np,
                     const unsigned char *data, size_t n)
{
    char path[1024];
    FILE *f;
    snprintf(path, sizeof(path), "%s/fuzz/corpus/%s", root, target);
    mkdir(path, 0777);
    snprintf(path, sizeof(path), "%s/fuzz/corpus/%s/seed-%s", root, target, name);
    f = fopen(path, "wb");
    if (!f) { perror(path); exit(1); }
    if ((np && fwrite(prefix, 1, np, f) != np) || (n && fwrite(data, 1, n, f) != n)) { perror(path); exit(1); }
    fclose(f);
}

/* A gx*gy grid waving and drifting over `frames` frames; topology 0: a sheet,
 * 1: a cylinder (x wraps), 2: a torus (x and y wrap: the valence coder's merges),
 * 3: two sheets side by side (two components). *T receives the triangle count. */
static int encode(uint32_t gx, uint32_t gy, uint32_t frames, const ml_encoder_config *base, blob *out,
                  int topology, uint32_t *Tout)
{
    const uint32_t V = gx * gy;
    uint32_t *tri = (uint32_t *)malloc(sizeof(uint32_t) * 6 * V + 4), T = 0, x, y, t, v;
    float *xyz = (float *)malloc(sizeof(float) * 3 * V);
    ml_encoder_config c = *base;
    ml_encoder *e;
    ml_status s;
    const uint32_t xe = topology == 1 || topology == 2 ? gx : gx - 1, ye = topology == 2 ? gy : gy - 1;
    for (y = 0; y < ye; y++)
        for (x = 0; x < xe; x++) {
            uint32_t x1 = (x + 1) % gx, y1 = (y + 1) % gy;
            uint32_t a = y * gx + x, b = y * gx + x1, cc = y1 * gx + x, d = y1 * gx + x1;
            if (topology == 3 && x == gx / 2 - 1) continue;   /* a gap between two halves */
            tri[3 * T] = a; tri[3 * T + 1] = b; tri[3 * T + 2] = cc; T++;
            tri[3 * T] = b; tri[3 * T + 1] = d; tri[3 * T + 2] = cc; T++;
        }
    *Tout = T;
    c.write = fuzz_mesh_write;
    c.write_user = out;
    s = ml_encoder_create(&c, V, tri, T, &e);
    /* the mixed mode's seeds hold both segment kinds whatever their costs */
    if (s == ML_OK && c.mode == ML_MODE_MIXED) s = ml_encoder_internal_disable(e, ML_ENCODER_MIXED_ALTERNATE);
    for (t = 0; t < frames && s == ML_OK; t++) {
        for (v = 0; v < V; v++) {
            double u = (double)(v % gx) / gx, w = (double)(v / gx) / gy;
            xyz[3 * v] = (float)(u + 0.01 * t);
            xyz[3 * v + 1] = (float)w;
            xyz[3 * v + 2] = (float)(0.1 * sin(6.0 * u + 0.3 * t) * cos(4.0 * w));
        }
        s = ml_encoder_push_frame(e, xyz);
    }
    if (s == ML_OK) s = ml_encoder_finish(e);
    ml_encoder_destroy(e);
    free(tri);
    free(xyz);
    return s == ML_OK;
}

/* The CONN payload of a stream, for the connectivity harness. */
static int find_chunk(const blob *b, const char *type, size_t *at, uint32_t *len)
{
    size_t pos = 8;
    while (pos + 12 <= b->size) {
        uint32_t n = ml_get_u32(b->data + pos);
        if (memcmp(b->data + pos + 4, type, 4) == 0) { *at = pos + 8; *len = n; return 1; }
        pos += 12 + (size_t)n;
    }
    return 0;
}

/* One stream as seeds of every target that reads streams. */
static void seed_stream(const char *name, const blob *b, uint32_t V, uint32_t T, int n)
{
    static const unsigned char pieces[][4] = { { 3, 0, 6, 200 }, { 1, 12, 0, 0 }, { 0, 0, 0, 0 } };
    unsigned char pre[8];
    size_t at;
    uint32_t len;
    put_file("decode", name, NULL, 0, b->data, b->size);
    put_file("pieces", name, pieces[n % 3], (size_t)pieces[n % 3][0] + 1, b->data, b->size);
    pre[0] = (unsigned char)(n * 37 % 256);
    put_file("header", name, pre, 1, b->data, b->size);
    /* allocation failure at a few calls of the decode (early, middle, none) */
    pre[0] = (unsigned char)(1 + n * 3); pre[1] = 0; pre[2] = (unsigned char)(n & 3);
    put_file("alloc", name, pre, 3, b->data, b->size);
    if (find_chunk(b, "CONN", &at, &len)) {
        size_t hat;
        uint32_t hlen;
        pre[0] = (unsigned char)((V - 1) & 0xFF); pre[1] = (unsigned char)((V - 1) >> 8);
        pre[2] = (unsigned char)(T & 0xFF); pre[3] = (unsigned char)(T >> 8);
        pre[4] = find_chunk(b, "HEAD", &hat, &hlen) ? (unsigned char)(b->data[hat + 2] & 3) : 0;   /* HEAD flags */
        put_file("conn", name, pre, 5, b->data + at, len);
    }
}

/* An encoded sheet: conn 0 the encoder's choice (the valence coder for these
 * sheets), 1 the traversal order (no permutation), 2 the triangle list, 3 the
 * vertices as given and the triangles in the coded order (the permutation's vertex
 * part only); topo as encode() takes it. */
typedef struct enc_case {
    uint32_t gx, gy, frames;
    ml_filter filter;
    uint32_t levels, K;
    int lossless;
    float q;
    int conn, topo;
} enc_case;

/* Encodes case i of a table (in the mixed mode when mixed is set; the odd cases
 * with the frame count given ahead) and seeds it as prefix%02u. 0: it failed. */
static int seed_case(const enc_case *k, unsigned i, int mixed, const char *prefix, int *n)
{
    ml_encoder_config c;
    blob b = { NULL, 0, 0 };
    char name[64];
    uint32_t T = 0;
    ml_encoder_config_default(&c);
    if (mixed) c.mode = ML_MODE_MIXED;
    c.filter = k->filter; c.levels = k->levels; c.segment_gops = k->K;
    c.lossless = k->lossless; c.quality = k->q;
    c.reorder = k->conn == 1 ? ML_REORDER_ALL : k->conn == 3 ? ML_REORDER_TRIANGLES : ML_REORDER_NONE;
    c.triangle_list = k->conn == 2;
    if (i % 2) c.frame_count = k->frames;
    if (!encode(k->gx, k->gy, k->frames, &c, &b, k->topo, &T)) {
        fprintf(stderr, "%s encode %u failed\n", prefix, i);
        return 0;
    }
    snprintf(name, sizeof(name), "%s%02u", prefix, i);
    seed_stream(name, &b, k->gx * k->gy, T, (*n)++);
    free(b.data);
    return 1;
}

/* The OBJ reader's seeds (fuzz/fuzz_obj.c): two little-endian bytes of the mesh
 * file's length, the mesh, then a frame read against it. Each exercises a form the
 * reader takes (polygons, the v/vt/vn index forms, negative indices, comments,
 * CRLF, extra numbers) or an error it reports (a frame of other faces, too few
 * vertices, a bad number, an index out of range). */
static void seed_obj(void)
{
    static const char *const cases[][3] = {
        { "triangle", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n" },
        { "quad-forms", "# a quad and a triangle\r\nv 0 0 0 1\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0 0.5 0.5 0.5\r\n"
                        "vt 0 0\r\nvn 0 0 1\r\nf 1/1/1 2/1/1 3/1/1 4/1/1\r\nf 1//1 3//1 4//1\r\n",
          "v 0 0 2\nv 1 0 2\nv 1 1 2\nv 0 1 2\nf 1 2 3 4\nf 1 3 4\n" },
        { "negative", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf -4 -3 -2\nf -3 -1 -2\ng part\ns off\n",
          "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n" },
        { "other-faces", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n",
          "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n" },
        { "short-frame", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "v 0 0 0\nv 1 0 0\nf 1 2 3\n" },
        { "bad-number", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "v 0 0 0\nv 1e999 0 0\nv 0 1 0\nf 1 2 3\n" },
        { "bad-index", "v 0 0 0\nv 1 0 0\nf 1 2 3\n", "" },
    };
    unsigned i;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        const size_t n = strlen(cases[i][1]);
        const unsigned char len[2] = { (unsigned char)(n & 255), (unsigned char)(n >> 8) };
        unsigned char *buf = (unsigned char *)malloc(n + strlen(cases[i][2]) + 1);
        if (!buf) exit(1);
        memcpy(buf, cases[i][1], n);
        memcpy(buf + n, cases[i][2], strlen(cases[i][2]));
        put_file("obj", cases[i][0], len, 2, buf, n + strlen(cases[i][2]));
        free(buf);
    }
}

/* A PC2 file of V points and T samples (header as cli/pc2.h lays it out), the
 * coordinates small exact steps; `bad` puts a NaN in the last sample. */
static size_t pc2_file(unsigned char *out, int32_t version, int32_t V, int32_t T, uint32_t samples_written, int bad)
{
    static const unsigned char magic[12] = { 'P', 'O', 'I', 'N', 'T', 'C', 'A', 'C', 'H', 'E', '2', 0 };
    const float start = 1.0f, rate = 1.0f;
    size_t n = 0;
    uint32_t i;
    memcpy(out, magic, 12);
    n = 12;
    ml_put_u32(out + n, (uint32_t)version); n += 4;
    ml_put_u32(out + n, (uint32_t)V); n += 4;
    memcpy(out + n, &start, 4); n += 4;   /* (little-endian hosts: the seeds are fixed bytes) */
    memcpy(out + n, &rate, 4); n += 4;
    ml_put_u32(out + n, (uint32_t)T); n += 4;
    for (i = 0; i < samples_written * 3u * (uint32_t)V; i++) {
        float f = (float)((int)(i % 7u) - 3) * 0.25f;
        if (bad && i == samples_written * 3u * (uint32_t)V - 1) f = (float)NAN;
        memcpy(out + n, &f, 4);
        n += 4;
    }
    return n;
}

/* The PC2 reader's seeds (fuzz/fuzz_pc2.c): good files, no samples, a header of 2^24
 * points and none, a truncated file, a NaN, another version. */
static void seed_pc2(void)
{
    static unsigned char buf[32 + 12 * 4 * 3];
    put_file("pc2", "good", NULL, 0, buf, pc2_file(buf, 1, 4, 3, 3, 0));
    put_file("pc2", "one-point", NULL, 0, buf, pc2_file(buf, 1, 1, 2, 2, 0));
    put_file("pc2", "no-samples", NULL, 0, buf, pc2_file(buf, 1, 4, 0, 0, 0));
    put_file("pc2", "huge-empty", NULL, 0, buf, pc2_file(buf, 1, 1 << 24, 0, 0, 0));
    put_file("pc2", "truncated", NULL, 0, buf, pc2_file(buf, 1, 4, 3, 2, 0));
    put_file("pc2", "nan", NULL, 0, buf, pc2_file(buf, 1, 4, 3, 3, 1));
    put_file("pc2", "version2", NULL, 0, buf, pc2_file(buf, 2, 4, 3, 3, 0));
}

int main(int argc, char **argv)
{
    static const enc_case cfg[] = {
        { 6, 5, 8, ML_FILTER_4_2, 2, 2, 0, 50, 0, 2 },    /* torus */
        { 7, 4, 6, ML_FILTER_4_2, 1, 0, 1, 0, 0, 1 },     /* cylinder */
        { 8, 3, 5, ML_FILTER_2_2, 2, 1, 0, 40, 1, 2 },    /* torus, traversal order */
        { 8, 4, 5, ML_FILTER_4_2, 2, 0, 0, 50, 0, 3 },    /* two components */
        { 9, 9, 4, ML_FILTER_4_2, 2, 0, 0, 50, 0, 0 },    /* a larger sheet */
        { 4, 3, 20, ML_FILTER_4_2, 4, 8, 0, 50, 0, 0 },
        { 3, 3, 17, ML_FILTER_2_2, 2, 2, 1, 0, 1, 0 },
        { 5, 4, 9, ML_FILTER_6_2, 5, 0, 0, 30, 2, 0 },
        { 4, 4, 6, ML_FILTER_2_0, 1, 1, 0, 80, 0, 0 },
        { 2, 2, 40, ML_FILTER_4_2, 3, 3, 1, 0, 0, 0 },
        { 3, 2, 1, ML_FILTER_4_2, 4, 8, 0, 50, 2, 0 },
        { 3, 3, 0, ML_FILTER_4_2, 4, 8, 0, 50, 0, 0 },
        { 6, 5, 12, ML_FILTER_4_2, 0, 4, 1, 0, 1, 0 },
        { 4, 3, 33, ML_FILTER_6_2, 8, 0, 0, 10, 0, 0 },
        { 7, 6, 10, ML_FILTER_4_2, 2, 2, 0, 60, 2, 0 },
        { 7, 6, 10, ML_FILTER_4_2, 2, 2, 0, 60, 0, 0 },
    };
    /* format version 8: the vertices as given, the triangles in the coded order
     * (seeded last, so that the older seeds keep their bytes) */
    static const enc_case vertex_order[] = {
        { 8, 4, 5, ML_FILTER_4_2, 2, 0, 0, 50, 3, 3 },    /* two components */
        { 6, 5, 8, ML_FILTER_4_2, 2, 2, 0, 50, 3, 2 },    /* torus */
    };
    /* the mixed mode (format version 5): lifting, basis, ... segments (after the
     * vectors, so that the older seeds keep their bytes) */
    static const enc_case mixed[] = {
        { 6, 5, 28, ML_FILTER_4_2, 2, 1, 0, 50, 0, 2 },
        { 5, 4, 21, ML_FILTER_2_2, 1, 3, 0, 60, 2, 0 },
    };
    unsigned i;
    int n = 0;
    char path[1024];
    DIR *dir;
    struct dirent *de;
    if (argc > 1) root = argv[1];
    snprintf(path, sizeof(path), "%s/fuzz/corpus", root);
    mkdir(path, 0777);
    for (i = 0; i < sizeof(cfg) / sizeof(cfg[0]); i++)
        if (!seed_case(&cfg[i], i, 0, "enc", &n)) return 1;
    /* the conformance vectors: version 1 streams exercise the older prediction */
    snprintf(path, sizeof(path), "%s/spec/vectors", root);
    dir = opendir(path);
    if (dir) {
        char *names[64];
        int count = 0, k;
        while ((de = readdir(dir)) != NULL && count < 64) {
            size_t L = strlen(de->d_name);
            if (L > 4 && strcmp(de->d_name + L - 4, ".mlf") == 0) names[count++] = strdup(de->d_name);
        }
        closedir(dir);
        for (k = 0; k < count; k++) {   /* sorted: deterministic output */
            int m;
            for (m = k + 1; m < count; m++)
                if (strcmp(names[m], names[k]) < 0) { char *t = names[k]; names[k] = names[m]; names[m] = t; }
        }
        for (k = 0; k < count; k++) {
            FILE *f;
            blob b = { NULL, 0, 0 };
            long sz;
            snprintf(path, sizeof(path), "%s/spec/vectors/%s", root, names[k]);
            f = fopen(path, "rb");
            if (f && fseek(f, 0, SEEK_END) == 0 && (sz = ftell(f)) > 0 && sz < 20000 && fseek(f, 0, SEEK_SET) == 0) {
                b.size = b.cap = (size_t)sz;
                b.data = (unsigned char *)malloc(b.size);
                if (b.data && fread(b.data, 1, b.size, f) == b.size) {
                    uint32_t V = ml_get_u32(b.data + 8 + 8 + 4), T = ml_get_u32(b.data + 8 + 8 + 8);
                    names[k][strlen(names[k]) - 4] = 0;
                    seed_stream(names[k], &b, V, T, n++);
                }
                free(b.data);
            }
            if (f) fclose(f);
            free(names[k]);
        }
    }
    for (i = 0; i < sizeof(mixed) / sizeof(mixed[0]); i++)
        if (!seed_case(&mixed[i], i, 1, "mix", &n)) return 1;
    for (i = 0; i < sizeof(vertex_order) / sizeof(vertex_order[0]); i++)
        if (!seed_case(&vertex_order[i], i, 0, "vo", &n)) return 1;
    /* format version 9: clips naming the connectivity of the fuzzers' known mesh
     * (fuzz/fuzz_mesh.h), which the decode harnesses give a decoder */
    {
        static const struct { uint32_t frames, phase; ml_mode mode; float q; } named[] = {
            { 12, 5, ML_MODE_LIFTING, 50 }, { 20, 2, ML_MODE_BASIS, 60 }, { 9, 7, ML_MODE_LIFTING, 80 },
        };
        const ml_mesh *known = fuzz_known_mesh();
        for (i = 0; i < sizeof(named) / sizeof(named[0]); i++) {
            ml_encoder_config c;
            blob o = { NULL, 0, 0 };
            char name[32];
            ml_encoder_config_default(&c);
            c.levels = 2; c.segment_gops = 2; c.mode = named[i].mode; c.quality = named[i].q;
            c.mesh = known;
            if (!known || fuzz_mesh_clip(named[i].frames, named[i].phase, c, &o) != ML_OK) {
                fprintf(stderr, "named clip %u failed\n", i);
                return 1;
            }
            snprintf(name, sizeof(name), "named%02u", i);
            seed_stream(name, &o, FUZZ_MESH_V, FUZZ_MESH_T, n++);
            free(o.data);
        }
    }
    /* round trip: parameter bytes then frame data (see fuzz/fuzz_roundtrip.c) */
    {
        static const unsigned char rt[][16] = {
            { 3, 2, 9, 0x12, 0x01, 50, 12, 3, 1, 1, 0, 2, 0, 3, 0, 9 },   /* [4,2] 4 levels, quality */
            { 7, 7, 33, 0x1B, 0x0A, 0, 12, 2, 1, 0, 0, 0, 0, 0, 0, 0 },   /* lossless, 6 levels */
            { 2, 3, 17, 0x09, 0x23, 70, 6, 5, 0, 40, 0, 7, 1, 3, 0, 90 }, /* fixed steps */
            { 4, 4, 12, 0x10, 0x51, 40, 10, 1, 1, 5, 1, 5, 0, 5, 0, 5 },  /* own triangles, rule */
            { 1, 1, 5, 0x00, 0x08, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0 },     /* one vertex, lossless */
        };
        for (i = 0; i < sizeof(rt) / sizeof(rt[0]); i++) {
            unsigned char buf[16 + 2048];
            unsigned k;
            char name[32];
            uint64_t x = 0x9E3779B97F4A7C15ull * (i + 1);
            memcpy(buf, rt[i], 16);
            for (k = 16; k < sizeof(buf); k++) {
                x ^= x >> 12; x ^= x << 25; x ^= x >> 27;
                buf[k] = (unsigned char)((x * 2685821657736338717ull) >> 60) - 8;   /* small signed steps */
            }
            snprintf(name, sizeof(name), "rt%u", i);
            put_file("roundtrip", name, NULL, 0, buf, sizeof(buf));
        }
    }
    seed_obj();
    seed_pc2();
    return 0;
}
