/* decbench: decode speed of one meshlift stream, measured inside the process.
 *
 *   decbench IN.mlf [--repeat R] [--piece BYTES] [--grid] [--reuse] [--loop N] [--replay [--held N]]
 *            [--mesh]
 *
 * Reads IN.mlf into memory, then decodes it R times (default 15) from memory, fed in
 * pieces of BYTES (default 4096, as mlbench), pulling float frames (or grid integers
 * with --grid), and between the decodes copies the decoded size with memcpy: it
 * prints the median (and fastest) decode and memcpy throughput in vertex-frames per
 * second and their ratio, all from the same run, so the numbers hold on a loaded
 * machine. It also prints the stream's setup (the time until the connectivity is
 * decoded: the header, the triangles and their order, paid once per stream) and the
 * frames' throughput after it (what a player looping the clip or seeking in it
 * gets per frame). --reuse pulls every frame into the same buffer (a player's vertex buffer,
 * warm in the cache) instead of one buffer per frame. --loop N only decodes N times
 * (for perf record). --replay measures a player looping a basis clip: after a
 * decode to the end, the segment the decoder still holds is pulled again from its
 * first frame (ml_decoder_seek_frame), R times, each checked against the first
 * decode's frames and alternated with a whole decode by a fresh decoder; --held N
 * keeps the last N segments (ml_decoder_config.held_segments), all replayed.
 * --mesh measures another clip of a mesh already known: the connectivity decoded
 * once into an ml_mesh (ml_mesh_create, timed), then whole decodes by fresh
 * decoders given it (ml_decoder_config.mesh) alternated with whole decodes that
 * decode their own, every frame compared; both medians, their ratio and the
 * decoders' peak memory (with --loop N: N decodes given the mesh, for perf).
 *
 * Built with -DDECBENCH_AB (bench/ab_decode.sh) it also links a second copy of the
 * library whose symbols carry the prefix old_ (the library of another commit) and
 * alternates old and new decodes of the same stream: it checks the two give the
 * same bytes, frame by frame, and prints both medians and the speed-up. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "meshlift.h"

#ifdef DECBENCH_AB
ml_status old_ml_decoder_create(const ml_decoder_config *config, ml_decoder **out);
ml_status old_ml_decoder_push(ml_decoder *decoder, const void *data, size_t size, size_t *consumed);
ml_status old_ml_decoder_get_info(const ml_decoder *decoder, ml_stream_info *info);
ml_status old_ml_decoder_pull_frame(ml_decoder *decoder, float *xyz, uint32_t *frame_index);
ml_status old_ml_decoder_pull_frame_grid(ml_decoder *decoder, int32_t *xyz, uint32_t *frame_index);
ml_status old_ml_decoder_finish(ml_decoder *decoder);
ml_status old_ml_decoder_get_triangles(const ml_decoder *decoder, const uint32_t **triangles, uint32_t *count);
void old_ml_decoder_destroy(ml_decoder *decoder);
void old_ml_decoder_config_default(ml_decoder_config *config);
#endif

typedef struct api {
    ml_status (*create)(const ml_decoder_config *, ml_decoder **);
    ml_status (*push)(ml_decoder *, const void *, size_t, size_t *);
    ml_status (*info)(const ml_decoder *, ml_stream_info *);
    ml_status (*pull)(ml_decoder *, float *, uint32_t *);
    ml_status (*pull_grid)(ml_decoder *, int32_t *, uint32_t *);
    ml_status (*finish)(ml_decoder *);
    void (*destroy)(ml_decoder *);
    void (*config_default)(ml_decoder_config *);
    ml_status (*triangles)(const ml_decoder *, const uint32_t **, uint32_t *);
} api;

static const api api_new = { ml_decoder_create, ml_decoder_push, ml_decoder_get_info, ml_decoder_pull_frame,
                             ml_decoder_pull_frame_grid, ml_decoder_finish, ml_decoder_destroy,
                             ml_decoder_config_default, ml_decoder_get_triangles };
#ifdef DECBENCH_AB
static const api api_old = { old_ml_decoder_create, old_ml_decoder_push, old_ml_decoder_get_info,
                             old_ml_decoder_pull_frame, old_ml_decoder_pull_frame_grid, old_ml_decoder_finish,
                             old_ml_decoder_destroy, old_ml_decoder_config_default, old_ml_decoder_get_triangles };
#endif

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of this thread: unaffected by other processes taking the core, so the
 * steadier number on a shared machine (the wall-clock one is the headline). */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double last_cpu, last_setup;
static uint64_t last_peak;
static int reuse;
static const ml_mesh *bench_mesh;   /* --mesh: given to the new library's decoders */

/* Decodes the whole stream into out (frames * V * 3 values); returns the seconds
 * taken, or a negative value on error. */
static double decode(const api *a, const unsigned char *data, size_t size, size_t piece, int grid,
                     void *out, uint32_t V, uint32_t max_frames, uint32_t *frames)
{
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0, used;
    uint32_t n = 0, count;
    const uint32_t *tri;
    double t0 = now(), c0 = cpu_now();
    last_setup = -1.0;
    a->config_default(&dc);
    if (a == &api_new) dc.mesh = bench_mesh;   /* (the old library's config has no such field) */
    if (a->create(&dc, &d) != ML_OK) return -1.0;
    while (pos < size) {
        size_t want = size - pos < piece ? size - pos : piece;
        if (a->push(d, data + pos, want, &used) != ML_OK) { a->destroy(d); return -1.0; }
        pos += used;
        /* (the connectivity is decoded in the push that completes its chunk) */
        if (last_setup < 0 && a->triangles(d, &tri, &count) == ML_OK) last_setup = now() - t0;
        for (;;) {
            ml_status s;
            if (n >= max_frames) break;
            s = grid ? a->pull_grid(d, (int32_t *)out + (reuse ? 0 : (size_t)n * V * 3), NULL)
                     : a->pull(d, (float *)out + (reuse ? 0 : (size_t)n * V * 3), NULL);
            if (s != ML_OK) break;
            n++;
        }
    }
    if (a->finish(d) != ML_OK) { a->destroy(d); return -1.0; }
    while (n < max_frames && (grid ? a->pull_grid(d, (int32_t *)out + (reuse ? 0 : (size_t)n * V * 3), NULL)
                                   : a->pull(d, (float *)out + (reuse ? 0 : (size_t)n * V * 3), NULL)) == ML_OK) n++;
    if (a == &api_new) last_peak = ml_decoder_peak_memory(d);
    a->destroy(d);
    *frames = n;
    last_cpu = cpu_now() - c0;
    return now() - t0;
}

static uint32_t gcd_u32(uint32_t a, uint32_t b)
{
    while (b) { const uint32_t t = a % b; a = b; b = t; }
    return a;
}

/* --replay: whole decodes by fresh decoders alternated with replays of the segment
 * a decoder holds after the end (frames from `first` on, pulled again); prints both
 * medians (thread CPU time) and their ratio. Returns 0, or 1 on a failure. */
static double median(double *v, int n);
static int replay_bench(const unsigned char *data, size_t size, size_t piece, void *out, uint32_t V, uint32_t F,
                        int repeat, uint32_t held)
{
    const size_t frame_bytes = (size_t)V * 12;
    ml_decoder_config dc;
    ml_decoder *d;
    size_t pos = 0, used;
    uint32_t first = 0, n = 0, t;
    float *ref = (float *)malloc(frame_bytes * F), *buf = (float *)malloc(frame_bytes);
    double *c_rep = (double *)malloc(sizeof(double) * (size_t)repeat);
    double *c_dec = (double *)malloc(sizeof(double) * (size_t)repeat);
    int i, ok = ref && buf && c_rep && c_dec;
    ml_decoder_config_default(&dc);
    dc.held_segments = held;
    if (!ok || ml_decoder_create(&dc, &d) != ML_OK) return 1;
    /* the reference decode, kept open */
    while (ok && pos < size) {
        const size_t want = size - pos < piece ? size - pos : piece;
        if (ml_decoder_push(d, data + pos, want, &used) != ML_OK) ok = 0;
        pos += used;
        while (ok && n < F && ml_decoder_pull_frame(d, ref + (size_t)n * V * 3, NULL) == ML_OK) n++;
    }
    if (ok && ml_decoder_finish(d) != ML_OK) ok = 0;
    while (ok && n < F && ml_decoder_pull_frame(d, ref + (size_t)n * V * 3, NULL) == ML_OK) n++;
    {
        uint64_t hf;
        uint32_t hn;
        if (ok && ml_decoder_held_frames(d, &hf, &hn) == ML_OK && hf + hn == F) first = (uint32_t)hf;
        else first = F;
    }
    if (!ok || n != F || first == F) {
        fprintf(stderr, "decbench: no basis segment held after the decode (a lifting stream?)\n");
        return 1;
    }
    for (i = 0; i < repeat && ok; i++) {
        double c0;
        uint32_t got;
        c_dec[i] = decode(&api_new, data, size, piece, 0, out, V, F, &got) < 0 || got != F ? (ok = 0, 0.0) : last_cpu;
        c0 = cpu_now();
        if (ml_decoder_seek_frame(d, first) != ML_OK) ok = 0;
        for (t = first; ok && t < F; t++) {
            if (ml_decoder_pull_frame(d, buf, NULL) != ML_OK) ok = 0;
            else if (!reuse || t + 1 == F) {
                /* (checked outside the timing would need a buffer per frame: the
                 * comparison is timed, as a player's use of its frame would be) */
                if (memcmp(buf, ref + (size_t)t * V * 3, frame_bytes) != 0) ok = 0;
            }
        }
        c_rep[i] = cpu_now() - c0;
    }
    if (!ok) { fprintf(stderr, "decbench: replay failed or differs from the first decode\n"); return 1; }
    printf("replay of the held frames (%u..%u, %d runs): median %.2f M vertex-frames/s (thread CPU);\n"
           "whole decode by a fresh decoder: median %.2f M; replay / decode %.2fx\n",
           first, F - 1, repeat, (double)V * (F - first) / median(c_rep, repeat) / 1e6,
           (double)V * F / median(c_dec, repeat) / 1e6,
           ((double)(F - first) / median(c_rep, repeat)) / ((double)F / median(c_dec, repeat)));
    {
        /* the held segment's frames in a scrambled order, one seek a frame (a player
         * serving several instances of the clip at their own phases) */
        const uint32_t S = F - first, step = S > 1 ? 7919u % S : 1u;
        double *c_rnd = c_rep;   /* (reused) */
        uint32_t j, u = 0, stride = step;
        while (S > 1 && gcd_u32(stride, S) != 1) stride++;
        for (i = 0; i < repeat && ok; i++) {
            const double c0 = cpu_now();
            for (j = 0, u = 0; ok && j < S; j++, u = (u + stride) % S) {
                if (ml_decoder_seek_frame(d, first + u) != ML_OK || ml_decoder_pull_frame(d, buf, NULL) != ML_OK) ok = 0;
                else if (j + 1 == S && memcmp(buf, ref + (size_t)(first + u) * V * 3, frame_bytes) != 0) ok = 0;
            }
            c_rnd[i] = cpu_now() - c0;
        }
        if (!ok) { fprintf(stderr, "decbench: random access failed or differs from the first decode\n"); return 1; }
        printf("the held segment's frames in a scrambled order, a seek each (stride %u): median %.2f M vertex-frames/s\n",
               stride, (double)V * S / median(c_rnd, repeat) / 1e6);
    }

    ml_decoder_destroy(d);
    free(ref); free(buf); free(c_rep); free(c_dec);
    return 0;
}

/* --mesh: whole decodes with the stream's connectivity from an ml_mesh made once,
 * alternated with decodes of their own; prints both medians (thread CPU time), the
 * ratio and the peak memory of each. Returns 0, or 1 on a failure. */
static int mesh_bench(const unsigned char *data, size_t size, size_t piece, void *out, uint32_t V, uint32_t F,
                      int repeat)
{
    const size_t frame_bytes = (size_t)V * 12, span = reuse ? frame_bytes : frame_bytes * F;
    double *c_own = (double *)malloc(sizeof(double) * (size_t)repeat);
    double *c_shared = (double *)malloc(sizeof(double) * (size_t)repeat);
    void *out_own = malloc(span);
    ml_mesh *mesh = NULL;
    uint64_t peak_own = 0, peak_shared = 0;
    double c0, made;
    uint32_t n;
    int i, ok = c_own && c_shared && out_own;
    c0 = cpu_now();
    if (ok && ml_mesh_create(data, size, NULL, &mesh) != ML_OK) ok = 0;
    made = cpu_now() - c0;
    for (i = 0; ok && i < repeat; i++) {
        bench_mesh = NULL;
        if (decode(&api_new, data, size, piece, 0, out_own, V, F, &n) < 0 || n != F) { ok = 0; break; }
        c_own[i] = last_cpu;
        peak_own = last_peak;
        bench_mesh = mesh;
        if (decode(&api_new, data, size, piece, 0, out, V, F, &n) < 0 || n != F) { ok = 0; break; }
        c_shared[i] = last_cpu;
        peak_shared = last_peak;
        if (memcmp(out, out_own, span) != 0) ok = 0;
    }
    bench_mesh = NULL;
    if (ok) {
        const double vf = (double)V * F, own = median(c_own, repeat), shared = median(c_shared, repeat);
        printf("mesh (ml_mesh_create, once): %.3f ms, %llu bytes\n", 1e3 * made,
               (unsigned long long)ml_mesh_memory(mesh));
        printf("whole decode given the mesh: median %.2f M vertex-frames/s (thread CPU), peak %llu bytes;\n"
               "decoding its own connectivity: median %.2f M, peak %llu bytes; with / without %.2fx (%d runs each, "
               "frames identical)\n", vf / shared / 1e6, (unsigned long long)peak_shared, vf / own / 1e6,
               (unsigned long long)peak_own, own / shared, repeat);
    } else {
        fprintf(stderr, "decbench: --mesh: a decode failed or the frames differ\n");
    }
    ml_mesh_destroy(mesh);
    free(c_own); free(c_shared); free(out_own);
    return ok ? 0 : 1;
}

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int main(int argc, char **argv)
{
    const char *in = NULL;
    int repeat = 15, grid = 0, loop = 0, replay = 0, with_mesh = 0, i;
    uint32_t held = 0;
    size_t piece = 4096, size = 0, cap = 1 << 20, frame_bytes;
    unsigned char *data;
    FILE *f;
    ml_stream_info info;
    uint32_t V, F, n;
    void *out, *src;
    double *t_new, *t_copy, *c_new, *c_copy, *s_new, *f_new, vf;
#ifdef DECBENCH_AB
    double *t_old, *c_old;
    void *out_old;
    uint32_t n_old;
#endif

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--repeat") && v) { repeat = atoi(v); i++; }
        else if (!strcmp(a, "--piece") && v) { piece = (size_t)atol(v); i++; }
        else if (!strcmp(a, "--loop") && v) { loop = atoi(v); i++; }
        else if (!strcmp(a, "--grid")) grid = 1;
        else if (!strcmp(a, "--reuse")) reuse = 1;
        else if (!strcmp(a, "--replay")) replay = 1;
        else if (!strcmp(a, "--held") && v) { held = (uint32_t)atoi(v); i++; }
        else if (!strcmp(a, "--mesh")) with_mesh = 1;
        else if (a[0] != '-' && !in) in = a;
        else {
            fprintf(stderr, "usage: decbench IN.mlf [--repeat R] [--piece BYTES] [--grid] [--reuse] [--loop N] [--replay [--held N]] [--mesh]\n");
            return 2;
        }
    }
    if (!in) { fprintf(stderr, "decbench: no input\n"); return 2; }
    if (repeat < 1) repeat = 1;
    if (piece < 1) piece = 1;
    if (!(f = fopen(in, "rb"))) { fprintf(stderr, "decbench: cannot open %s\n", in); return 1; }
    data = (unsigned char *)malloc(cap);
    for (;;) {
        size_t k;
        if (size == cap) data = (unsigned char *)realloc(data, cap *= 2);
        if (!data) { fprintf(stderr, "decbench: out of memory\n"); return 1; }
        k = fread(data + size, 1, cap - size, f);
        if (k == 0) break;
        size += k;
    }
    fclose(f);

    /* frame count and vertex count: from the header, else by decoding once */
    {
        ml_decoder_config dc;
        ml_decoder *d;
        size_t used;
        ml_decoder_config_default(&dc);
        if (ml_decoder_create(&dc, &d) != ML_OK) return 1;
        ml_decoder_push(d, data, size < 4096 ? size : 4096, &used);
        if (ml_decoder_get_info(d, &info) != ML_OK) { fprintf(stderr, "decbench: no header\n"); return 1; }
        ml_decoder_destroy(d);
    }
    V = info.vertex_count;
    F = info.frame_count;
    if (F == 0) { fprintf(stderr, "decbench: the stream does not give its frame count\n"); return 1; }
    frame_bytes = (size_t)V * 3 * 4;
    out = malloc(frame_bytes * F);
    src = malloc(frame_bytes * F);
    if (!out || !src) { fprintf(stderr, "decbench: out of memory\n"); return 1; }
    memset(src, 1, frame_bytes * F);
    vf = (double)V * F;

    if (replay) {
        const int r = replay_bench(data, size, piece, out, V, F, repeat, held);
        free(data); free(out); free(src);
        return r;
    }
    if (with_mesh && loop > 0) {
        /* decodes given the mesh only, for perf record */
        ml_mesh *mesh = NULL;
        if (ml_mesh_create(data, size, NULL, &mesh) != ML_OK) { fprintf(stderr, "decbench: no mesh\n"); return 1; }
        bench_mesh = mesh;
        for (i = 0; i < loop; i++)
            if (decode(&api_new, data, size, piece, grid, out, V, F, &n) < 0 || n != F) {
                fprintf(stderr, "decbench: decode failed\n");
                return 1;
            }
        bench_mesh = NULL;
        ml_mesh_destroy(mesh);
        free(data); free(out); free(src);
        return 0;
    }
    if (with_mesh) {
        const int r = mesh_bench(data, size, piece, out, V, F, repeat);
        free(data); free(out); free(src);
        return r;
    }
    if (loop > 0) {
        for (i = 0; i < loop; i++)
            if (decode(&api_new, data, size, piece, grid, out, V, F, &n) < 0 || n != F) {
                fprintf(stderr, "decbench: decode failed\n");
                return 1;
            }
        return 0;
    }

    t_new = (double *)malloc(sizeof(double) * (size_t)repeat);
    t_copy = (double *)malloc(sizeof(double) * (size_t)repeat);
    c_new = (double *)malloc(sizeof(double) * (size_t)repeat);
    c_copy = (double *)malloc(sizeof(double) * (size_t)repeat);
    s_new = (double *)malloc(sizeof(double) * (size_t)repeat);
    f_new = (double *)malloc(sizeof(double) * (size_t)repeat);
#ifdef DECBENCH_AB
    t_old = (double *)malloc(sizeof(double) * (size_t)repeat);
    c_old = (double *)malloc(sizeof(double) * (size_t)repeat);
    out_old = malloc(frame_bytes * F);
    if (!out_old) return 1;
#endif
    for (i = 0; i < repeat; i++) {
        double t0;
        uint32_t t;
#ifdef DECBENCH_AB
        t_old[i] = decode(&api_old, data, size, piece, grid, out_old, V, F, &n_old);
        if (t_old[i] < 0 || n_old != F) { fprintf(stderr, "decbench: old decode failed\n"); return 1; }
        c_old[i] = last_cpu;
#endif
        t_new[i] = decode(&api_new, data, size, piece, grid, out, V, F, &n);
        if (t_new[i] < 0 || n != F) { fprintf(stderr, "decbench: decode failed (%u of %u frames)\n", n, F); return 1; }
        c_new[i] = last_cpu;
        s_new[i] = last_setup > 0 ? last_setup : 0.0;
        f_new[i] = t_new[i] - s_new[i];
#ifdef DECBENCH_AB
        if (memcmp(out, out_old, reuse ? frame_bytes : frame_bytes * F) != 0) {
            for (t = 0; t < (reuse ? 1u : F); t++)
                if (memcmp((char *)out + t * frame_bytes, (char *)out_old + t * frame_bytes, frame_bytes)) break;
            fprintf(stderr, "decbench: MISMATCH between old and new decode at frame %u\n", t);
            return 1;
        }
#endif
        {
            double c0 = cpu_now();
            t0 = now();
            for (t = 0; t < F; t++)
                memcpy((char *)out + (reuse ? 0 : t * frame_bytes), (char *)src + t * frame_bytes, frame_bytes);
            t_copy[i] = now() - t0;
            c_copy[i] = cpu_now() - c0;
        }
    }
    {
        double mn = t_new[0], mc = t_copy[0];
        for (i = 1; i < repeat; i++) { if (t_new[i] < mn) mn = t_new[i]; if (t_copy[i] < mc) mc = t_copy[i]; }
        printf("input %s: %u vertices, %u frames, %zu bytes, %.4f bpvf, %s frames%s, pieces of %zu bytes, %d runs\n",
               in, V, F, size, 8.0 * (double)size / vf, grid ? "grid" : "float", reuse ? " into one buffer" : "",
               piece, repeat);
        {
            double med_new = median(t_new, repeat), med_copy = median(t_copy, repeat);
            printf("decode: median %.2f M vertex-frames/s (fastest %.2f)\n", vf / med_new / 1e6, vf / mn / 1e6);
            printf("memcpy: median %.2f M vertex-frames/s (fastest %.2f)\n", vf / med_copy / 1e6, vf / mc / 1e6);
            printf("decode / memcpy: %.4f (medians)\n", med_copy / med_new);
            printf("stream setup (header and connectivity): median %.3f ms; frames after it: median %.2f M "
                   "vertex-frames/s\n", 1e3 * median(s_new, repeat), vf / median(f_new, repeat) / 1e6);
            printf("thread CPU time: decode median %.2f M vertex-frames/s, memcpy %.2f, ratio %.4f\n",
                   vf / median(c_new, repeat) / 1e6, vf / median(c_copy, repeat) / 1e6,
                   median(c_copy, repeat) / median(c_new, repeat));
#ifdef DECBENCH_AB
            {
                double med_old = median(t_old, repeat);
                printf("old decode: median %.2f M vertex-frames/s; new / old speed: %.3fx (medians); outputs identical\n",
                       vf / med_old / 1e6, med_old / med_new);
                printf("thread CPU time: old decode median %.2f M vertex-frames/s; new / old %.3fx\n",
                       vf / median(c_old, repeat) / 1e6, median(c_old, repeat) / median(c_new, repeat));
            }
#endif
        }
    }
    free(data); free(out); free(src); free(t_new); free(t_copy); free(c_new); free(c_copy); free(s_new); free(f_new);
#ifdef DECBENCH_AB
    free(t_old); free(c_old); free(out_old);
#endif
    return 0;
}
