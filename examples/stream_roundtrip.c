/* The README's example: encode frames as they arrive, then decode the stream fed in
 * small pieces, as a network player would. Built and run by `make check`. */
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
    if (!p) return 1;                       /* nonzero aborts the encoder call */
    memcpy(p + b->size, data, size);
    b->data = p;
    b->size += size;
    return 0;
}

int main(void)
{
    enum { V = 4, FRAMES = 50 };
    const uint32_t tris[] = { 0, 1, 2, 0, 2, 3 };
    float xyz[V * 3];
    bytes out = { NULL, 0 };
    ml_encoder_config ec;
    ml_encoder *enc;
    ml_decoder_config dc;
    ml_decoder *dec;
    size_t pos = 0;
    int t, frames = 0;

    ml_encoder_config_default(&ec);
    ec.write = on_bytes;
    ec.write_user = &out;
    ec.quality = 60;
    if (ml_encoder_create(&ec, V, tris, 2, &enc) != ML_OK) return 1;
    for (t = 0; t < FRAMES; t++) {          /* frames as the animation produces them */
        int v;
        for (v = 0; v < V; v++) {
            xyz[3 * v + 0] = (float)(v & 1);
            xyz[3 * v + 1] = (float)(v >> 1);
            xyz[3 * v + 2] = 0.2f * (float)sin(0.1 * t + v);
        }
        if (ml_encoder_push_frame(enc, xyz) != ML_OK) return 1;
    }
    if (ml_encoder_finish(enc) != ML_OK) return 1;
    ml_encoder_destroy(enc);

    ml_decoder_config_default(&dc);
    if (ml_decoder_create(&dc, &dec) != ML_OK) return 1;
    while (pos < out.size) {                /* push bytes as they arrive, 100 at a time */
        size_t n = out.size - pos < 100 ? out.size - pos : 100, used;
        ml_status s = ml_decoder_push(dec, out.data + pos, n, &used);
        uint32_t index;
        if (s != ML_OK) { fprintf(stderr, "decode: %s\n", ml_status_string(s)); return 1; }
        pos += used;
        while (ml_decoder_pull_frame(dec, xyz, &index) == ML_OK) frames++;   /* draw it */
    }
    if (ml_decoder_finish(dec) != ML_OK) return 1;   /* ML_ERR_TRUNCATED if cut short */
    ml_decoder_destroy(dec);
    printf("%d frames, %zu bytes\n", frames, out.size);
    free(out.data);
    return frames == FRAMES ? 0 : 1;
}
