/* Application chunks: ml_encoder_add_chunk writes ancillary chunks the decoder hands
 * back through on_ancillary, in order and byte for byte; the frames are unchanged by
 * them; bad types are refused; a rate target budgets around the chunks added before
 * the first frame; a callback that asks to stop fails the stream. */
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"

typedef struct seen {
    char type[8][4];
    uint32_t size[8];
    unsigned char *payload[8];
    int count;
    int stop_at;       /* return nonzero on this call (-1: never) */
} seen;

static int on_app(void *user, const char type[4], const void *payload, uint32_t size)
{
    seen *s = (seen *)user;
    if (s->count < 8) {
        memcpy(s->type[s->count], type, 4);
        s->size[s->count] = size;
        s->payload[s->count] = (unsigned char *)malloc(size + 1);
        if (size) memcpy(s->payload[s->count], payload, size);
    }
    return s->count++ == s->stop_at;
}

static void seen_free(seen *s)
{
    int i;
    for (i = 0; i < 8 && i < s->count; i++) free(s->payload[i]);
}

/* Decodes buf whole with on_ancillary; returns the final status and the frame count. */
static ml_status decode_with(const mem_out *m, seen *s, uint32_t V, uint32_t *frames)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_status st, fs;
    size_t used;
    float *xyz = (float *)malloc((size_t)V * 3 * sizeof(float));
    ml_decoder_config_default(&dc);
    dc.on_ancillary = on_app;
    dc.ancillary_user = s;
    *frames = 0;
    if (ml_decoder_create(&dc, &d) != ML_OK) { free(xyz); return ML_ERR_OUT_OF_MEMORY; }
    {
        size_t pos = 0;
        st = ML_OK;
        while (pos < m->size && st == ML_OK) {
            st = ml_decoder_push(d, m->data + pos, m->size - pos, &used);
            pos += used;
            while (ml_decoder_pull_frame(d, xyz, NULL) == ML_OK) (*frames)++;
        }
    }
    fs = ml_decoder_finish(d);
    while (ml_decoder_pull_frame(d, xyz, NULL) == ML_OK) (*frames)++;
    ml_decoder_destroy(d);
    free(xyz);
    return st != ML_OK ? st : fs;
}

static ml_status encode_with_chunks(const anim *a, ml_encoder_config cfg, mem_out *out,
                                    const unsigned char *big, size_t big_size)
{
    ml_encoder *e;
    ml_status s;
    uint32_t t;
    cfg.write = mem_write;
    cfg.write_user = out;
    if ((s = ml_encoder_create(&cfg, a->V, a->tri, a->ntri, &e)) != ML_OK) return s;
    if ((s = ml_encoder_add_chunk(e, "pRTS", "parts", 5)) != ML_OK) goto done;
    if ((s = ml_encoder_add_chunk(e, "aTTR", big, big_size)) != ML_OK) goto done;
    if ((s = ml_encoder_add_chunk(e, "z000", NULL, 0)) != ML_OK) goto done;
    for (t = 0; t < a->T && s == ML_OK; t++) {
        s = ml_encoder_push_frame(e, a->xyz + (size_t)t * a->V * 3);
        if (t == 40 && s == ML_OK) s = ml_encoder_add_chunk(e, "note", "mid-stream", 10);
    }
    if (s == ML_OK) s = ml_encoder_finish(e);
    if (s == ML_OK) CHECK(ml_encoder_add_chunk(e, "late", "x", 1) == ML_ERR_STATE);
done:
    ml_encoder_destroy(e);
    return s;
}

int main(void)
{
    anim a;
    ml_encoder_config cfg;
    mem_out plain = { 0 }, with = { 0 };
    unsigned char *big;
    size_t big_size = 20000, i;
    uint64_t rng = 99;
    seen s;
    uint32_t frames;
    ml_status st;

    anim_make(&a, 24, 20, 70, 0.08);
    big = (unsigned char *)malloc(big_size);
    for (i = 0; i < big_size; i++) big[i] = (unsigned char)test_rng_next(&rng);

    /* bad types and arguments */
    {
        ml_encoder *e;
        mem_out sink = { 0 };
        ml_encoder_config_default(&cfg);
        cfg.write = mem_write;
        cfg.write_user = &sink;
        CHECK(ml_encoder_create(&cfg, a.V, a.tri, a.ntri, &e) == ML_OK);
        CHECK(ml_encoder_add_chunk(e, "HEAD", "x", 1) == ML_ERR_INVALID_ARGUMENT);  /* critical */
        CHECK(ml_encoder_add_chunk(e, "Xyzw", "x", 1) == ML_ERR_INVALID_ARGUMENT);  /* critical */
        CHECK(ml_encoder_add_chunk(e, "fill", "x", 1) == ML_ERR_INVALID_ARGUMENT);  /* reserved */
        CHECK(ml_encoder_add_chunk(e, "a b!", "x", 1) == ML_ERR_INVALID_ARGUMENT);  /* bytes */
        CHECK(ml_encoder_add_chunk(e, "abcd", NULL, 3) == ML_ERR_INVALID_ARGUMENT);
        CHECK(ml_encoder_add_chunk(NULL, "abcd", "x", 1) == ML_ERR_INVALID_ARGUMENT);
        CHECK(sink.size == 0);  /* nothing written before the first frame */
        ml_encoder_destroy(e);
        free(sink.data);
    }

    /* the chunks come back in order, byte for byte; the frames are those of a plain stream */
    ml_encoder_config_default(&cfg);
    cfg.quality = 60.0f;
    CHECK(encode_anim(&a, cfg, &plain) == ML_OK);
    CHECK(encode_with_chunks(&a, cfg, &with, big, big_size) == ML_OK);
    memset(&s, 0, sizeof(s));
    s.stop_at = -1;
    st = decode_with(&with, &s, a.V, &frames);
    CHECK_MSG(st == ML_OK, "status %d", (int)st);
    CHECK(frames == a.T);
    CHECK(s.count == 4);
    if (s.count == 4) {
        CHECK(memcmp(s.type[0], "pRTS", 4) == 0 && s.size[0] == 5 && memcmp(s.payload[0], "parts", 5) == 0);
        CHECK(memcmp(s.type[1], "aTTR", 4) == 0 && s.size[1] == big_size &&
              memcmp(s.payload[1], big, big_size) == 0);
        CHECK(memcmp(s.type[2], "z000", 4) == 0 && s.size[2] == 0);
        CHECK(memcmp(s.type[3], "note", 4) == 0 && s.size[3] == 10 && memcmp(s.payload[3], "mid-stream", 10) == 0);
    }
    seen_free(&s);
    /* same GOP bytes: the stream with chunks is the plain one plus 4 chunks */
    CHECK(with.size == plain.size + 4 * 12 + 5 + big_size + 0 + 10);
    {
        int32_t *g1 = (int32_t *)malloc((size_t)a.T * a.V * 3 * sizeof(int32_t));
        int32_t *g2 = (int32_t *)malloc((size_t)a.T * a.V * 3 * sizeof(int32_t));
        uint32_t n1 = 0, n2 = 0;
        CHECK(decode_buf(plain.data, plain.size, 0, 0, NULL, g1, a.T, &n1, a.V) == ML_OK);
        CHECK(decode_buf(with.data, with.size, 7, 3, NULL, g2, a.T, &n2, a.V) == ML_OK);
        CHECK(n1 == a.T && n2 == a.T && memcmp(g1, g2, (size_t)a.T * a.V * 3 * sizeof(int32_t)) == 0);
        free(g1);
        free(g2);
    }

    /* a callback that stops the stream */
    memset(&s, 0, sizeof(s));
    s.stop_at = 1;
    st = decode_with(&with, &s, a.V, &frames);
    CHECK_MSG(st == ML_ERR_ABORTED, "status %d", (int)st);
    CHECK(frames == 0);  /* the chunks come before the first GOP */
    seen_free(&s);

    /* a rate target counts the chunks added before the first frame: the whole file
     * stays near the target although 20 kB of it are the application chunk */
    {
        mem_out r = { 0 };
        double bpvf, target = 6.0;
        ml_encoder_config_default(&cfg);
        cfg.target = ML_TARGET_RATE;
        cfg.target_value = target;
        cfg.frame_count = a.T;
        CHECK(encode_with_chunks(&a, cfg, &r, big, big_size) == ML_OK);
        bpvf = 8.0 * (double)r.size / ((double)a.V * a.T);
        /* the mid-stream chunk (22 bytes) is not budgeted */
        CHECK_MSG(fabs(bpvf - target) < 0.05 * target, "bpvf %.3f for target %.3f", bpvf, target);
        free(r.data);
    }

    free(plain.data);
    free(with.data);
    free(big);
    anim_free(&a);
    TEST_MAIN_END("test_app_chunks");
}
