/* The encode's frame cache (cli/frame_cache.c) on its own, and an OBJ folder read
 * through it by seq_reader: a second read takes the frames the first one kept. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "testutil.h"
#include "frame_cache.h"
#include "seq_reader.h"

static void fill(float *xyz, uint32_t V, float base)
{
    uint32_t i;
    for (i = 0; i < 3 * V; i++) xyz[i] = base + (float)i;
}

static void test_cache_rules(void)
{
    enum { V = 4 };
    float f[3 * V], g[3 * V];
    uint32_t i;
    /* room for exactly three frames */
    frame_cache *c = frame_cache_create(3 * 3 * V * sizeof(float));
    CHECK(c != NULL);
    if (!c) return;
    fill(f, V, 10.0f);
    CHECK(!frame_cache_get(c, "in", V, 1, g));        /* empty */
    frame_cache_put(c, "in", V, 2, f);                /* not the next frame: ignored */
    CHECK(!frame_cache_get(c, "in", V, 2, g));
    for (i = 1; i <= 5; i++) {
        fill(f, V, 100.0f * (float)i);
        frame_cache_put(c, "in", V, i, f);
    }
    for (i = 1; i <= 3; i++) {
        fill(f, V, 100.0f * (float)i);
        CHECK(frame_cache_get(c, "in", V, i, g) && memcmp(f, g, sizeof f) == 0);
    }
    CHECK(!frame_cache_get(c, "in", V, 4, g));        /* over the budget */
    CHECK(!frame_cache_get(c, "in", V, 0, g));        /* frame 0 is never held */
    CHECK(!frame_cache_get(c, "other", V, 1, g));     /* another input */
    CHECK(!frame_cache_get(c, "in", V + 1, 1, g));    /* another vertex count */
    frame_cache_put(c, "other", V, 1, f);             /* ignored: the cache serves "in" */
    CHECK(!frame_cache_get(c, "other", V, 1, g));
    frame_cache_free(c);
    frame_cache_free(NULL);
    CHECK(!frame_cache_get(NULL, "in", V, 1, g));
    frame_cache_put(NULL, "in", V, 1, f);
}

static int write_frame(const char *dir, int i, float dx)
{
    char path[256];
    FILE *f;
    snprintf(path, sizeof path, "%s/%04d.obj", dir, i);
    if (!(f = fopen(path, "w"))) return -1;
    fprintf(f, "v %g 0 0\nv 1 %g 0\nv 0 1 %g\nf 1 2 3\n", dx, dx, dx);
    return fclose(f);
}

/* Reads the folder's three frames into xyz; 0, or -1 when the read fails or the
 * folder does not hold exactly three frames. */
static int read_all(const char *dir, frame_cache *c, float xyz[3][9])
{
    seq_reader_options o;
    seq_reader *r;
    char err[512];
    float extra[9];
    int i, got = 0;
    memset(&o, 0, sizeof o);
    o.cache = c;
    if (seq_reader_open_ex(dir, NULL, 0, &o, &r, err, sizeof err) != 0) return -1;
    for (i = 0; i < 3 && (got = seq_reader_next(r, xyz[i], err, sizeof err)) == 1; i++) {}
    if (i == 3) got = seq_reader_next(r, extra, err, sizeof err);
    seq_reader_close(r);
    return i == 3 && got == 0 ? 0 : -1;
}

static void test_folder_reads(void)
{
    char dir[] = "/tmp/ml_frame_cache_XXXXXX", path[256];
    float r1[3][9], r2[3][9], r3[3][9];
    frame_cache *c = frame_cache_create(1 << 20);
    int i;
    CHECK(c != NULL);
    if (!c || !mkdtemp(dir)) { CHECK(!"mkdtemp"); frame_cache_free(c); return; }
    for (i = 1; i <= 3; i++) CHECK(write_frame(dir, i, 0.5f * (float)i) == 0);
    CHECK(read_all(dir, c, r1) == 0);
    CHECK(r1[1][0] == 1.0f);
    /* frame 2's file changes: a read through the cache still gives the frame the
     * first read kept; a read without the cache gives the new one */
    CHECK(write_frame(dir, 2, 7.0f) == 0);
    CHECK(read_all(dir, c, r2) == 0);
    CHECK(memcmp(r1, r2, sizeof r1) == 0);
    CHECK(read_all(dir, NULL, r3) == 0);
    CHECK(r3[1][0] == 7.0f);
    CHECK(memcmp(r1[0], r3[0], sizeof r1[0]) == 0 && memcmp(r1[2], r3[2], sizeof r1[2]) == 0);
    for (i = 1; i <= 3; i++) {
        snprintf(path, sizeof path, "%s/%04d.obj", dir, i);
        remove(path);
    }
    rmdir(dir);
    frame_cache_free(c);
}

int main(void)
{
    test_cache_rules();
    test_folder_reads();
    TEST_MAIN_END("test_frame_cache");
}
