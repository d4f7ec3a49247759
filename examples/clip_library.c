/* A game character's clip library: walk, run and idle, each a stream of its own
 * over the same mesh. The engine decodes the mesh's connectivity once
 * (ml_mesh_create, from any clip's first bytes) and gives it to the decoder of
 * every clip (ml_decoder_config.mesh): no clip pays the connectivity's decoding
 * (the stream setup) or holds its memory again. Each clip is checked against a
 * decoder that decodes its own. Built and run by `make check`. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include "meshlift.h"

typedef struct { unsigned char *data; size_t size; } bytes;

static int on_bytes(void *user, const void *data, size_t size)
{
    bytes *b = user;
    unsigned char *p = realloc(b->data, b->size + size);
    if (!p) return 1;
    memcpy(p + b->size, data, size);
    b->data = p;
    b->size += size;
    return 0;
}

enum { GX = 16, GY = 12, V = GX * GY, CLIPS = 3, MAX_FRAMES = 64 };

/* One clip: a wave of its own speed and amplitude over the sheet. */
static int encode_clip(const uint32_t *tris, uint32_t nt, uint32_t frames, double speed, double amp, bytes *out)
{
    static float xyz[V * 3];
    ml_encoder_config ec;
    ml_encoder *enc;
    uint32_t t, v;
    ml_encoder_config_default(&ec);
    ec.frame_count = frames;
    ec.quality = 60;
    ec.write = on_bytes;
    ec.write_user = out;
    if (ml_encoder_create(&ec, V, tris, nt, &enc) != ML_OK) return 0;
    for (t = 0; t < frames; t++) {
        for (v = 0; v < V; v++) {
            xyz[3 * v + 0] = (float)(v % GX) / GX;
            xyz[3 * v + 1] = (float)(v / GX) / GY;
            xyz[3 * v + 2] = (float)(amp * sin(speed * t + 0.4 * (v % GX)) * cos(0.3 * (v / GX)));
        }
        if (ml_encoder_push_frame(enc, xyz) != ML_OK) return 0;
    }
    if (ml_encoder_finish(enc) != ML_OK) return 0;
    ml_encoder_destroy(enc);
    return 1;
}

/* Decodes a whole clip into frames (frames * V * 3 floats); returns the frame
 * count, or 0 on error; *peak the decoder's peak memory, *used whether it took
 * the mesh. */
static uint32_t decode_clip(const bytes *clip, const ml_mesh *mesh, float *frames, uint64_t *peak, int *used_mesh)
{
    ml_decoder_config dc;
    ml_decoder *dec;
    size_t pos = 0;
    uint32_t n = 0, index;
    ml_decoder_config_default(&dc);
    dc.mesh = mesh;
    if (ml_decoder_create(&dc, &dec) != ML_OK) return 0;
    while (pos < clip->size) {
        size_t used;
        if (ml_decoder_push(dec, clip->data + pos, clip->size - pos, &used) != ML_OK) { n = 0; break; }
        pos += used;
        while (n < MAX_FRAMES && ml_decoder_pull_frame(dec, frames + (size_t)n * V * 3, &index) == ML_OK) n++;
    }
    if (ml_decoder_finish(dec) != ML_OK) n = 0;
    *peak = ml_decoder_peak_memory(dec);
    *used_mesh = ml_decoder_uses_mesh(dec);
    ml_decoder_destroy(dec);
    return n;
}

int main(void)
{
    static const char *names[CLIPS] = { "walk", "run", "idle" };
    static const uint32_t length[CLIPS] = { 48, 32, 64 };
    static const double speed[CLIPS] = { 0.13, 0.26, 0.05 }, amp[CLIPS] = { 0.08, 0.12, 0.02 };
    static float shared[MAX_FRAMES * V * 3], own[MAX_FRAMES * V * 3];
    uint32_t tris[2 * (GX - 1) * (GY - 1) * 3];
    bytes clip[CLIPS];
    ml_mesh *mesh = NULL;
    size_t nt = 0;
    uint32_t x, y, c;
    int ok = 1;

    for (y = 0; y + 1 < GY; y++)
        for (x = 0; x + 1 < GX; x++) {
            const uint32_t a = y * GX + x;
            tris[nt++] = a; tris[nt++] = a + 1; tris[nt++] = a + GX;
            tris[nt++] = a + 1; tris[nt++] = a + GX + 1; tris[nt++] = a + GX;
        }
    for (c = 0; c < CLIPS; c++) {
        clip[c].data = NULL;
        clip[c].size = 0;
        if (!encode_clip(tris, (uint32_t)(nt / 3), length[c], speed[c], amp[c], &clip[c])) return 1;
    }

    /* load time: the character's connectivity, once */
    if (ml_mesh_create(clip[0].data, clip[0].size, NULL, &mesh) != ML_OK) return 1;
    printf("mesh: %llu bytes, shared by %d clips\n", (unsigned long long)ml_mesh_memory(mesh), CLIPS);
    for (c = 0; c < CLIPS; c++) {
        uint64_t peak_shared, peak_own;
        int took, took_own;
        const uint32_t n = decode_clip(&clip[c], mesh, shared, &peak_shared, &took);
        const uint32_t n_own = decode_clip(&clip[c], NULL, own, &peak_own, &took_own);
        const int same = n == length[c] && n_own == n && memcmp(shared, own, (size_t)n * V * 3 * sizeof(float)) == 0;
        printf("%s: %u frames, %zu bytes; decoder peak %llu bytes with the mesh, %llu decoding its own; %s\n",
               names[c], n, clip[c].size, (unsigned long long)peak_shared, (unsigned long long)peak_own,
               same && took && !took_own ? "same frames" : "MISMATCH");
        if (!same || !took || took_own) ok = 0;
    }
    ml_mesh_destroy(mesh);
    for (c = 0; c < CLIPS; c++) free(clip[c].data);
    return ok ? 0 : 1;
}
