/* A game engine's looping animation: a cyclic clip coded in the basis mode is
 * decoded once, then played over and over from the decoder's held segment
 * (ml_decoder_seek_frame), each instance of the character at its own phase, with
 * the engine's own allocator and a memory budget. Built and run by `make check`. */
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

/* The engine's allocator: here malloc with a count of the live blocks. */
static void *engine_alloc(void *user, size_t size) { ++*(long *)user; return malloc(size); }
static void engine_free(void *user, void *p) { if (p) --*(long *)user; free(p); }

enum { GX = 12, GY = 12, V = GX * GY, FRAMES = 48, INSTANCES = 3, LOOPS = 4 };

int main(void)
{
    uint32_t tris[2 * (GX - 1) * (GY - 1) * 3];
    static float xyz[V * 3], first_pass[FRAMES][V * 3];
    bytes out = { NULL, 0 };
    ml_encoder_config ec;
    ml_encoder *enc;
    ml_decoder_config dc;
    ml_decoder *dec;
    long live = 0;
    size_t pos = 0, nt = 0;
    uint32_t t, x, y, index, n = 0, shown = 0, wrong = 0;

    for (y = 0; y + 1 < GY; y++)
        for (x = 0; x + 1 < GX; x++) {
            const uint32_t a = y * GX + x;
            tris[nt++] = a; tris[nt++] = a + 1; tris[nt++] = a + GX;
            tris[nt++] = a + 1; tris[nt++] = a + GX + 1; tris[nt++] = a + GX;
        }
    ml_encoder_config_default(&ec);
    ec.mode = ML_MODE_BASIS;                /* a gallop, a walk, an idle: one cycle */
    ec.frame_count = FRAMES;
    ec.quality = 60;
    ec.write = on_bytes;
    ec.write_user = &out;
    if (ml_encoder_create(&ec, V, tris, (uint32_t)(nt / 3), &enc) != ML_OK) return 1;
    for (t = 0; t < FRAMES; t++) {
        const double phase = 2.0 * 3.14159265358979 * t / FRAMES;
        for (x = 0; x < V; x++) {
            xyz[3 * x + 0] = (float)(x % GX) / GX;
            xyz[3 * x + 1] = (float)(x / GX) / GY;
            xyz[3 * x + 2] = 0.1f * (float)sin(phase + 0.5 * (x % GX));
        }
        if (ml_encoder_push_frame(enc, xyz) != ML_OK) return 1;
    }
    if (ml_encoder_finish(enc) != ML_OK) return 1;
    ml_encoder_destroy(enc);

    /* load time: the whole clip decoded once, within a budget */
    ml_decoder_config_default(&dc);
    dc.allocator.alloc = engine_alloc;
    dc.allocator.free = engine_free;
    dc.allocator.user = &live;
    dc.max_memory_bytes = 4u << 20;
    if (ml_decoder_create(&dc, &dec) != ML_OK) return 1;
    while (pos < out.size) {
        size_t used;
        ml_status s = ml_decoder_push(dec, out.data + pos, out.size - pos, &used);
        if (s != ML_OK) { fprintf(stderr, "decode: %s\n", ml_status_string(s)); return 1; }
        pos += used;
        while (n < FRAMES && ml_decoder_pull_frame(dec, first_pass[n], &index) == ML_OK) n++;
    }
    if (ml_decoder_finish(dec) != ML_OK || n != FRAMES) return 1;
    {
        uint64_t first;
        uint32_t count;
        /* the clip is one segment: all of it is held */
        if (ml_decoder_held_frames(dec, &first, &count) != ML_OK || first != 0 || count != FRAMES) return 1;
    }

    /* every game frame: each instance at its own phase, from the held segment (no
     * input, no entropy decoding: the reconstruction alone) */
    for (t = 0; t < LOOPS * FRAMES; t++) {
        uint32_t i;
        for (i = 0; i < INSTANCES; i++) {
            const uint32_t f = (t + i * FRAMES / INSTANCES) % FRAMES;
            if (ml_decoder_seek_frame(dec, f) != ML_OK || ml_decoder_pull_frame(dec, xyz, &index) != ML_OK ||
                index != f)
                return 1;
            if (memcmp(xyz, first_pass[f], sizeof xyz) != 0) wrong++;
            shown++;   /* draw instance i with xyz */
        }
    }
    printf("%u frames decoded once (%zu bytes, peak %llu bytes of the decoder), %u shown from its held segment,"
           " %u differing\n", n, out.size, (unsigned long long)ml_decoder_peak_memory(dec), shown, wrong);
    ml_decoder_destroy(dec);
    free(out.data);
    return wrong == 0 && live == 0 ? 0 : 1;
}
