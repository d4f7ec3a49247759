/* One ml_mesh shared by decoders on several threads at once (what
 * ml_decoder_config.mesh promises: the mesh is only read). Four threads decode
 * two clips of one mesh (lifting and basis, in the input's order), each with its
 * own decoder given the mesh, several times over; every frame must equal the
 * frame a decoder of its own gave on the main thread. `make check` runs it under
 * AddressSanitizer and again under ThreadSanitizer, which reports any write to
 * memory another thread reads without synchronisation. */
#include <pthread.h>
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"

enum { THREADS = 4, ROUNDS = 3 };

typedef struct clip {
    mem_out stream;
    uint32_t V, T;
    int32_t *grid;           /* the reference frames */
} clip;

typedef struct job {
    const clip *c;
    const ml_mesh *mesh;
    int frames_ok, used_mesh;
} job;

/* Decodes c's stream (pieces of 1000 bytes) with the mesh; counts the frames that
 * equal the reference. */
static void *run(void *arg)
{
    job *jb = (job *)arg;
    const clip *c = jb->c;
    int32_t *g = (int32_t *)malloc((size_t)c->V * 12);
    int r;
    jb->frames_ok = 0;
    jb->used_mesh = 1;
    for (r = 0; r < ROUNDS; r++) {
        ml_decoder_config dc;
        ml_decoder *d;
        size_t pos = 0;
        uint32_t idx, n = 0;
        ml_status s = ML_OK;
        ml_decoder_config_default(&dc);
        dc.mesh = jb->mesh;
        if (ml_decoder_create(&dc, &d) != ML_OK) break;
        while (s == ML_OK && pos < c->stream.size) {
            size_t want = c->stream.size - pos > 1000 ? 1000 : c->stream.size - pos, used = 0;
            s = ml_decoder_push(d, c->stream.data + pos, want, &used);
            pos += used;
            while (ml_decoder_pull_frame_grid(d, g, &idx) == ML_OK) {
                if (idx == n && idx < c->T && memcmp(g, c->grid + (size_t)idx * c->V * 3, (size_t)c->V * 12) == 0)
                    jb->frames_ok++;
                n++;
            }
        }
        if (s == ML_OK && ml_decoder_finish(d) == ML_OK)
            while (ml_decoder_pull_frame_grid(d, g, &idx) == ML_OK) {
                if (idx == n && idx < c->T && memcmp(g, c->grid + (size_t)idx * c->V * 3, (size_t)c->V * 12) == 0)
                    jb->frames_ok++;
                n++;
            }
        if (!ml_decoder_uses_mesh(d)) jb->used_mesh = 0;
        ml_decoder_destroy(d);
    }
    free(g);
    return NULL;
}

static void make_clip(clip *c, ml_mode mode, uint32_t T, double speed)
{
    anim a;
    ml_encoder_config cfg;
    uint32_t n = 0;
    anim_make(&a, 14, 12, T, speed);
    memset(c, 0, sizeof(*c));
    ml_encoder_config_default(&cfg);
    cfg.mode = mode;
    cfg.levels = 3;
    cfg.segment_gops = 2;
    cfg.quality = 55;
    cfg.frame_count = T;
    CHECK(encode_anim(&a, cfg, &c->stream) == ML_OK);
    c->V = a.V;
    c->T = T;
    c->grid = (int32_t *)malloc((size_t)T * a.V * 12);
    CHECK(decode_buf(c->stream.data, c->stream.size, 0, 0, NULL, c->grid, T, &n, a.V) == ML_OK && n == T);
    anim_free(&a);
}

int main(void)
{
    clip clips[2];
    ml_mesh *mesh = NULL;
    pthread_t th[THREADS];
    job jobs[THREADS];
    int i;
    make_clip(&clips[0], ML_MODE_LIFTING, 72, 0.25);
    make_clip(&clips[1], ML_MODE_BASIS, 60, 0.6);
    /* both in the input's order: version 7, the same CONN */
    CHECK(ml_mesh_create(clips[1].stream.data, clips[1].stream.size, NULL, &mesh) == ML_OK);
    for (i = 0; i < THREADS; i++) {
        jobs[i].c = &clips[i % 2];
        jobs[i].mesh = mesh;
        CHECK(pthread_create(&th[i], NULL, run, &jobs[i]) == 0);
    }
    for (i = 0; i < THREADS; i++) {
        CHECK(pthread_join(th[i], NULL) == 0);
        CHECK_MSG(jobs[i].frames_ok == ROUNDS * (int)jobs[i].c->T && jobs[i].used_mesh,
                  "thread %d: %d of %d frames equal, mesh %s", i, jobs[i].frames_ok, ROUNDS * (int)jobs[i].c->T,
                  jobs[i].used_mesh ? "used" : "not used");
    }
    ml_mesh_destroy(mesh);
    for (i = 0; i < 2; i++) { free(clips[i].stream.data); free(clips[i].grid); }
    TEST_MAIN_END("test_mesh_threads");
}
