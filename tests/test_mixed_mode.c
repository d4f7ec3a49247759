/* The mixed mode end to end (format version 5, spec/format.md section 14.6): the
 * layout the encoder writes (shared GOP index, GOPD first_frame and segment-start
 * flag), round trips in pieces of any size, seeking to every segment start and
 * into the middle of one, resilient decoding past a damaged segment of either
 * kind, the encoder's configuration rules, and its choice: at one lambda the
 * stream it writes costs no more D + lambda R than the lifting mode's or the
 * alternating one, and a clip of two characters gets both segment kinds. */
#include <math.h>
#include <stdio.h>
#include "testutil.h"
#include "codec_util.h"
#include "stream_craft.h"
#include "bytes.h"
#include "encoder_internal.h"
#include "gop_codec.h"
#include "grid.h"
#include "header.h"

#define MAX_FRAMES 128

static ml_encoder_config mixed_config(uint32_t frames, uint32_t levels, uint32_t K)
{
    ml_encoder_config c;
    ml_encoder_config_default(&c);
    c.mode = ML_MODE_MIXED;
    c.levels = levels;
    c.segment_gops = K;
    c.quality = 60;
    c.frame_count = frames;
    return c;
}

/* Decodes from byte `from` (0: the start; else after HEAD and CONN, a seek there),
 * resilient or not. Frames go to grid by their stream index; *first the first
 * index delivered, *n how many, *lost the frames the decoder reports lost. */
static ml_status decode_from(const mem_out *m, uint64_t from, int resilient, int32_t *grid, uint32_t V,
                             uint32_t *first, uint32_t *n, uint32_t *lost, uint32_t *damages)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_conn_info ci;
    ml_status s = ML_OK, ps;
    int32_t *tmp = (int32_t *)malloc((size_t)V * 12);
    size_t pos = 0, used;
    uint32_t idx;
    ml_decoder_config_default(&dc);
    dc.resilient = resilient;
    ml_decoder_create(&dc, &d);
    *first = 0xFFFFFFFFu;
    *n = 0;
    if (from) {
        while (pos < m->size && ml_decoder_get_connectivity(d, &ci) != ML_OK && s == ML_OK) {
            s = ml_decoder_push(d, m->data + pos, 1, &used);
            pos += used;
        }
        ml_decoder_seek(d, from);
        pos = (size_t)from;
    }
    while (s == ML_OK) {
        s = ml_decoder_push(d, m->data + pos, m->size - pos, &used);
        pos += used;
        while ((ps = ml_decoder_pull_frame_grid(d, tmp, &idx)) == ML_OK) {
            if (*first == 0xFFFFFFFFu) *first = idx;
            if (idx < MAX_FRAMES) memcpy(grid + (size_t)idx * V * 3, tmp, (size_t)V * 12);
            (*n)++;
        }
        if (pos == m->size) break;
    }
    if (s == ML_OK) s = ml_decoder_finish(d);
    while ((ps = ml_decoder_pull_frame_grid(d, tmp, &idx)) == ML_OK) {
        if (idx < MAX_FRAMES) memcpy(grid + (size_t)idx * V * 3, tmp, (size_t)V * 12);
        (*n)++;
    }
    if (s == ML_OK && ps != ML_END) s = ps;
    *lost = ml_decoder_frames_lost(d);
    *damages = ml_decoder_damage_count(d);
    ml_decoder_destroy(d);
    free(tmp);
    return s;
}

/* The chunks of a mixed stream as the encoder laid them out: every GOPD and BSEG
 * numbered in turn, first_frame the frames before it, the start flag on the first
 * GOPD of each lifting segment. Returns the segment kinds ('L' or 'B') in kinds
 * and the segment starts' chunk offsets in starts (both up to 32). */
static int check_layout(const mem_out *m, uint32_t K, uint32_t G, char *kinds, uint64_t *starts, uint32_t *frames)
{
    static sc_chunks ch;
    uint32_t index = 0, frame = 0, local = 0, segs = 0;
    size_t i;
    int ok = sc_split(m->data, m->size, &ch);
    CHECK(ok);
    if (!ok) return 0;
    /* version 6, or 7 with a permutation part (CONN method 1, HEAD flag bit 0 clear) */
    CHECK(ml_get_u16(m->data + ch.at[0] + 8) ==
              (m->data[ch.at[1] + 8] == 1 && !(m->data[ch.at[0] + 8 + 2] & 1) ? ML_FORMAT_VERSION_PERMUTATION
                                                                              : ML_FORMAT_VERSION_BSEG16) &&
          m->data[ch.at[0] + 8 + 27] == ML_MODE_MIXED);
    for (i = 0; i < ch.count; i++) {
        const unsigned char *p = m->data + ch.at[i] + 8;
        if (strcmp(ch.type[i], "GOPD") == 0) {
            const int start = (p[4] & ML_GOP_SEGMENT_START) != 0, last = (p[4] & ML_GOP_LAST_OF_SEGMENT) != 0;
            CHECK(ml_get_u32(p) == index && ml_get_u32(p + 8) == frame);
            CHECK(start == (local == 0));
            if (start && segs < 32) { kinds[segs] = 'L'; starts[segs] = ch.at[i]; segs++; }
            CHECK(!last || local + 1 == K || i + 2 == ch.count);   /* K GOPs, or the stream's end */
            frame += ml_get_u16(p + 6);
            local = last ? 0 : local + 1;
            CHECK(ml_get_u16(p + 6) == G || last);
            index++;
        } else if (strcmp(ch.type[i], "BSEG") == 0) {
            CHECK(local == 0);
            CHECK(ml_get_u32(p) == index && ml_get_u32(p + 4) == frame);
            if (segs < 32) { kinds[segs] = 'B'; starts[segs] = ch.at[i]; segs++; }
            frame += ml_get_u16(p + 8);
            index++;
        } else if (strcmp(ch.type[i], "TAIL") == 0) {
            CHECK(ml_get_u32(p) == frame && ml_get_u32(p + 4) == index && local == 0);
        }
    }
    kinds[segs < 32 ? segs : 31] = 0;
    *frames = frame;
    return (int)segs;
}

/* Alternating segments: layout, round trips in pieces, seeking, resilience. */
static void test_alternating(void)
{
    const uint32_t T = 44, L = 2, K = 2;   /* segments of 8 frames: L B L B L B(4) */
    anim a;
    mem_out m = { 0, 0, 0 };
    char kinds[33];
    uint64_t starts[32];
    uint32_t frames = 0, n = 0, first, lost, damages, i;
    int32_t *ref, *got;
    int segs;
    anim_make(&a, 8, 6, T, 0.3);
    CHECK(encode_anim_tools(&a, mixed_config(T, L, K), ML_ENCODER_MIXED_ALTERNATE, &m) == ML_OK);
    segs = check_layout(&m, K, 1u << L, kinds, starts, &frames);
    CHECK(segs == 6 && strcmp(kinds, "LBLBLB") == 0 && frames == T);
    ref = (int32_t *)calloc((size_t)MAX_FRAMES * a.V * 3, sizeof(int32_t));
    got = (int32_t *)calloc((size_t)MAX_FRAMES * a.V * 3, sizeof(int32_t));
    CHECK(decode_buf(m.data, m.size, 0, 0, NULL, ref, T, &n, a.V) == ML_OK && n == T);
    {
        /* pieces of one byte and of random sizes give the same frames */
        size_t pieces[2] = { 1, 97 };
        int k;
        for (k = 0; k < 2; k++) {
            memset(got, 0, (size_t)T * a.V * 12);
            CHECK(decode_buf(m.data, m.size, pieces[k], 7, NULL, got, T, &n, a.V) == ML_OK && n == T);
            CHECK(memcmp(ref, got, (size_t)T * a.V * 12) == 0);
        }
    }
    {
        /* the error stays that of lossy coding (both kinds reconstruct the motion) */
        float *dec = (float *)malloc((size_t)T * a.V * 12);
        double err = 0.0, dev = 0.0;
        size_t k;
        CHECK(decode_buf(m.data, m.size, 0, 0, dec, NULL, T, &n, a.V) == ML_OK);
        for (k = 0; k < (size_t)T * a.V * 3; k++) {
            const double e = (double)a.xyz[k] - dec[k], c = a.xyz[k] - 0.5;
            err += e * e;
            dev += c * c;
        }
        CHECK_MSG(sqrt(err / dev) < 0.01, "relative error %g", sqrt(err / dev));
        free(dec);
    }
    /* seeking to every segment start gives the frames of a decode from the start */
    for (i = 0; i < (uint32_t)segs; i++) {
        const uint32_t seg_first = i * 8;
        memset(got, 0, (size_t)T * a.V * 12);
        CHECK(decode_from(&m, starts[i], 0, got, a.V, &first, &n, &lost, &damages) == ML_OK);
        CHECK_MSG(first == seg_first && n == T - seg_first, "seek to segment %u: first %u, %u frames", i, first, n);
        CHECK(memcmp(ref + (size_t)seg_first * a.V * 3, got + (size_t)seg_first * a.V * 3,
                     (size_t)(T - seg_first) * a.V * 12) == 0);
    }
    /* ... and into the middle of a segment's first chunk: the next segment start */
    CHECK(decode_from(&m, starts[1] + 20, 0, got, a.V, &first, &n, &lost, &damages) == ML_OK);
    CHECK(first == 16 && n == T - 16);
    CHECK(decode_from(&m, starts[2] + 20, 0, got, a.V, &first, &n, &lost, &damages) == ML_OK);
    CHECK(first == 24 && n == T - 24);
    /* resilient: a damaged BSEG loses its 8 frames, the rest is decoded as clean */
    {
        mem_out bad = { 0, 0, 0 };
        mem_write(&bad, m.data, m.size);
        bad.data[starts[1] + 30] ^= 0x10;
        memset(got, 0, (size_t)T * a.V * 12);
        CHECK(decode_from(&bad, 0, 1, got, a.V, &first, &n, &lost, &damages) == ML_OK);
        CHECK_MSG(n == T - 8 && lost == 8 && damages == 1, "%u frames, %u lost", n, lost);
        CHECK(memcmp(ref, got, (size_t)8 * a.V * 12) == 0);
        CHECK(memcmp(ref + (size_t)16 * a.V * 3, got + (size_t)16 * a.V * 3, (size_t)(T - 16) * a.V * 12) == 0);
        /* not resilient: the CRC stops the stream after the first segment */
        CHECK(decode_from(&bad, 0, 0, got, a.V, &first, &n, &lost, &damages) == ML_ERR_BAD_CRC && n == 8);
        /* a damaged lifting GOPD (the second of segment 2): decoding resumes at the
         * basis segment after it; the frames delivered are those of a clean decode */
        memcpy(bad.data, m.data, m.size);
        {
            const size_t second = starts[2] + 12 + ml_get_u32(m.data + starts[2]);
            bad.data[second + 40] ^= 0x01;
        }
        memset(got, 0, (size_t)T * a.V * 12);
        CHECK(decode_from(&bad, 0, 1, got, a.V, &first, &n, &lost, &damages) == ML_OK);
        CHECK_MSG(n + lost == T && lost > 0 && lost <= 8 && damages == 1, "%u frames, %u lost", n, lost);
        CHECK(memcmp(ref, got, (size_t)16 * a.V * 12) == 0);
        CHECK(memcmp(ref + (size_t)24 * a.V * 3, got + (size_t)24 * a.V * 3, (size_t)(T - 24) * a.V * 12) == 0);
        /* a damaged ancillary chunk inside a lifting segment: nothing is lost */
        {
            const size_t second = starts[0] + 12 + ml_get_u32(m.data + starts[0]);
            sc_buf s2 = { NULL, 0, 0 };
            sc_put(&s2, m.data, second);
            sc_chunk_x(&s2, "note", "abc", 3, 1);
            sc_put(&s2, m.data + second, m.size - second);
            free(bad.data);
            bad.data = s2.data; bad.size = s2.size; bad.cap = s2.cap;
        }
        memset(got, 0, (size_t)T * a.V * 12);
        CHECK(decode_from(&bad, 0, 1, got, a.V, &first, &n, &lost, &damages) == ML_OK);
        CHECK_MSG(n == T && lost == 0 && damages == 1, "%u frames, %u lost, %u damages", n, lost, damages);
        CHECK(memcmp(ref, got, (size_t)T * a.V * 12) == 0);
        free(bad.data);
    }
    free(ref); free(got); free(m.data);
    anim_free(&a);
}

/* The configurations the mixed mode takes. */
static void test_config(void)
{
    anim a;
    ml_encoder_config c;
    ml_encoder *e;
    mem_out m = { 0, 0, 0 };
    anim_make(&a, 4, 4, 4, 0.3);
    c = mixed_config(4, 4, 8);
    c.write = mem_write; c.write_user = &m;
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_OK);
    ml_encoder_destroy(e);
    c.segment_gops = 0;                     /* K >= 1 */
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
    c.segment_gops = 65;                    /* 65 x 16 frames > 1024, the longest BSEG */
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
    c.segment_gops = 64;
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_OK);
    ml_encoder_destroy(e);
    c.lossless = 1;
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
    c.lossless = 0; c.target = ML_TARGET_KG_ERROR; c.target_value = 0.3;   /* each segment its share */
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_OK);
    ml_encoder_destroy(e);
    c.target = ML_TARGET_PLAN;              /* no analysis, no plan */
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
    c.target = ML_TARGET_LAMBDA; c.target_value = 100.0;
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_OK);
    ml_encoder_destroy(e);
    c.analysis_only = 1;
    CHECK(ml_encoder_create(&c, a.V, a.tri, a.ntri, &e) == ML_ERR_INVALID_ARGUMENT);
    /* ml_encoder_quality_lambda: the slope quality stands for (a basis-mode stream at
     * quality 50 equals one at that lambda), a factor 4 every 9 points, any quality */
    {
        ml_encoder_config b = mixed_config(4, 4, 8);
        mem_out q = { 0, 0, 0 }, l = { 0, 0, 0 };
        double l50, l59, l150;
        CHECK(ml_encoder_quality_lambda(&b, 50.0, &l50) == ML_OK && l50 > 0.0);
        CHECK(ml_encoder_quality_lambda(&b, 59.0, &l59) == ML_OK && fabs(l59 * 4.0 / l50 - 1.0) < 1e-12);
        CHECK(ml_encoder_quality_lambda(&b, 150.0, &l150) == ML_OK && l150 > 0.0 && l150 < l50 * 1e-4);
        CHECK(ml_encoder_quality_lambda(&b, NAN, &l150) == ML_ERR_INVALID_ARGUMENT);
        CHECK(ml_encoder_quality_lambda(NULL, 50.0, &l150) == ML_ERR_INVALID_ARGUMENT);
        b.mode = ML_MODE_BASIS;
        b.quality = 50;
        CHECK(encode_anim_tools(&a, b, 0, &q) == ML_OK);
        b.target = ML_TARGET_LAMBDA;
        b.target_value = l50;
        CHECK(encode_anim_tools(&a, b, 0, &l) == ML_OK);
        CHECK(q.size == l.size && memcmp(q.data, l.data, q.size) == 0);
        free(q.data); free(l.data);
    }
    /* no frames: HEAD, CONN, TAIL (0 frames, 0 chunks) */
    {
        anim none = a;
        uint32_t n = 1;
        none.T = 0;
        m.size = 0;
        CHECK(encode_anim_tools(&none, mixed_config(0, 2, 2), 0, &m) == ML_OK);
        CHECK(decode_buf(m.data, m.size, 1, 0, NULL, NULL, 0, &n, a.V) == ML_OK && n == 0);
    }
    free(m.data);
    anim_free(&a);
}

/* Squared grid error of a stream's decode against the input on the stream's grid. */
static double grid_sse(const mem_out *m, const anim *a)
{
    ml_decoder_config dc;
    ml_decoder *d;
    ml_stream_info info;
    ml_grid g;
    int32_t *in = (int32_t *)malloc((size_t)a->V * 12), *out = (int32_t *)malloc((size_t)a->V * 12);
    size_t used, k;
    uint32_t idx, n = 0;
    double sse = 0.0;
    ml_decoder_config_default(&dc);
    ml_decoder_create(&dc, &d);
    CHECK(ml_decoder_push(d, m->data, m->size, &used) == ML_OK);
    CHECK(ml_decoder_get_info(d, &info) == ML_OK);
    g.bits = info.grid_bits;
    memcpy(g.origin, info.grid_origin, sizeof(g.origin));
    g.step = info.grid_step;
    for (;;) {
        size_t more = 0;
        while (ml_decoder_pull_frame_grid(d, out, &idx) == ML_OK) {
            CHECK(ml_grid_quantize(&g, a->xyz + (size_t)idx * a->V * 3, a->V, in));
            for (k = 0; k < (size_t)a->V * 3; k++) sse += ((double)in[k] - out[k]) * ((double)in[k] - out[k]);
            n++;
        }
        if (used == m->size) break;
        CHECK(ml_decoder_push(d, m->data + used, m->size - used, &more) == ML_OK);
        used += more;
        if (!more) break;
    }
    CHECK(ml_decoder_finish(d) == ML_OK);
    while (ml_decoder_pull_frame_grid(d, out, &idx) == ML_OK) n++;
    CHECK(n == a->T);
    ml_decoder_destroy(d);
    free(in); free(out);
    return sse;
}

/* A smooth wave the whole mesh shares (a few basis vectors carry it) until frame
 * `from`, then each vertex's own random walk on top (no low-rank structure: the
 * wavelet codes it with fewer bits). */
static void walk_clip(anim *a, uint32_t T, uint32_t from)
{
    uint64_t rng = 0x2545F4914F6CDD1Dull;
    float *walk;
    uint32_t t, k;
    anim_make(a, 16, 12, T, 0.3);
    walk = (float *)calloc((size_t)a->V * 3, sizeof(float));
    for (t = from; t < T; t++)
        for (k = 0; k < a->V * 3; k++) {
            const double u = (double)(test_rng_next(&rng) >> 11) / 9007199254740992.0 - 0.5;
            walk[k] += (float)(0.02 * u);
            a->xyz[(size_t)t * a->V * 3 + k] += walk[k];
        }
    free(walk);
}

/* A clip of two characters: the wave for the first half, the walk for the second. */
static void two_character_clip(anim *a, uint32_t T) { walk_clip(a, T, T / 2); }

/* At one lambda the segments choose the lower D + lambda R: the stream costs no
 * more than the lifting mode's or the alternating one, and both kinds are chosen. */
static void test_choice(void)
{
    const uint32_t T = 64, L = 2, K = 4;   /* segments of 16 frames */
    const double lambda = 200.0;
    anim a;
    mem_out mixed = { 0, 0, 0 }, alt = { 0, 0, 0 }, lift = { 0, 0, 0 };
    ml_encoder_config c;
    char kinds[33];
    uint64_t starts[32];
    uint32_t frames;
    double j_mixed, j_alt, j_lift;
    two_character_clip(&a, T);
    c = mixed_config(T, L, K);
    c.target = ML_TARGET_LAMBDA;
    c.target_value = lambda;
    CHECK(encode_anim_tools(&a, c, 0, &mixed) == ML_OK);
    CHECK(encode_anim_tools(&a, c, ML_ENCODER_MIXED_ALTERNATE, &alt) == ML_OK);
    c.mode = ML_MODE_LIFTING;
    CHECK(encode_anim_tools(&a, c, 0, &lift) == ML_OK);
    CHECK(check_layout(&mixed, K, 1u << L, kinds, starts, &frames) == 4);
    j_mixed = grid_sse(&mixed, &a) + lambda * 8.0 * (double)mixed.size;
    j_alt = grid_sse(&alt, &a) + lambda * 8.0 * (double)alt.size;
    j_lift = grid_sse(&lift, &a) + lambda * 8.0 * (double)lift.size;
    printf("choice: segments %s; D + lambda R: mixed %.4g, alternating %.4g, lifting mode %.4g\n", kinds, j_mixed,
           j_alt, j_lift);
    CHECK_MSG(strcmp(kinds, "BBLL") == 0, "segments chose %s", kinds);
    /* the lifting mode's GOPDs are 4 bytes shorter (no first_frame) */
    CHECK(j_mixed <= j_lift + lambda * 8.0 * 4.0 * (T >> L));
    CHECK(j_mixed <= j_alt * 1.0001);
    free(mixed.data); free(alt.data); free(lift.data);
    anim_free(&a);
}

/* A mixed stream at a target: its bpvf (every byte) and KG error. */
static void target_point(const anim *a, ml_encoder_config c, double *bpvf, double *kg, double *sse)
{
    mem_out m = { 0, 0, 0 };
    ml_decoder_config dc;
    ml_decoder *d;
    ml_stream_info info;
    float *dec = (float *)malloc((size_t)a->T * a->V * 12);
    uint32_t n;
    size_t used;
    double mx;
    CHECK(encode_anim(a, c, &m) == ML_OK);
    CHECK(decode_buf(m.data, m.size, 0, 0, dec, NULL, a->T, &n, a->V) == ML_OK && n == a->T);
    ml_decoder_config_default(&dc);
    CHECK(ml_decoder_create(&dc, &d) == ML_OK);
    CHECK(ml_decoder_push(d, m.data, m.size, &used) == ML_OK);
    CHECK(ml_decoder_get_info(d, &info) == ML_OK);
    ml_decoder_destroy(d);
    *bpvf = 8.0 * (double)m.size / ((double)a->T * a->V);
    *kg = anim_kg_error(a, dec, a->T, info.grid_step, &mx);
    *sse = grid_sse(&m, a);
    free(m.data);
    free(dec);
}

/* Error and rate targets in the library: each segment meets its share, each way at
 * what meets it, so the stream lands on the target (the tolerances of the basis
 * mode's targets); and a clip of one segment at a rate gets the better of the two
 * single modes at that rate (its error no more than either's, within the coder's
 * 0.5% rate tolerance), where one slope for both ways jumps over rates. */
static void test_targets(void)
{
    static const double kgs[2] = { 1.0, 0.3 }, rates[2] = { 2.0, 6.0 };
    const uint32_t T = 64, L = 2, K = 4;
    anim a;
    ml_encoder_config c;
    double bpvf, kg, sse, sse_lift, sse_basis;
    int i;
    two_character_clip(&a, T);
    for (i = 0; i < 2; i++) {
        c = mixed_config(T, L, K);
        c.target = ML_TARGET_KG_ERROR;
        c.target_value = kgs[i];
        target_point(&a, c, &bpvf, &kg, &sse);
        printf("targets: KG %.1f%% -> %.4f%% at %.4f bpvf\n", kgs[i], kg, bpvf);
        CHECK_MSG(fabs(kg / kgs[i] - 1.0) < 0.1, "KG target %g%%: %g%%", kgs[i], kg);
        c.target = ML_TARGET_RATE;
        c.target_value = rates[i];
        target_point(&a, c, &bpvf, &kg, &sse);
        printf("targets: rate %.1f -> %.4f bpvf at KG %.4f%%\n", rates[i], bpvf, kg);
        CHECK_MSG(fabs(bpvf / rates[i] - 1.0) < 0.05, "rate target %g: %g bpvf", rates[i], bpvf);
    }
    anim_free(&a);
    for (i = 0; i < 4; i++) {
        /* one segment: the wave with a walk from the middle (the basis way wins), and
         * a walk from the start (the lifting way does) */
        if (i % 2 == 0) walk_clip(&a, T, i == 0 ? T / 2 : 0);
        c = mixed_config(T, L, T >> L);
        c.target = ML_TARGET_RATE;
        c.target_value = rates[i % 2];
        target_point(&a, c, &bpvf, &kg, &sse);
        c.mode = ML_MODE_LIFTING;
        target_point(&a, c, &bpvf, &kg, &sse_lift);
        c.mode = ML_MODE_BASIS;
        target_point(&a, c, &bpvf, &kg, &sse_basis);
        printf("one segment (walk from %s) at %.1f bpvf: squared grid error mixed %.4g, lifting %.4g, basis %.4g\n",
               i < 2 ? "the middle" : "the start", rates[i % 2], sse, sse_lift, sse_basis);
        CHECK_MSG(sse <= 1.02 * (sse_lift < sse_basis ? sse_lift : sse_basis), "one segment at %g bpvf", rates[i % 2]);
        if (i % 2 == 1) anim_free(&a);
    }
}

int main(void)
{
    SC_USE_ALL();
    (void)encode_anim;
    test_alternating();
    test_config();
    test_choice();
    test_targets();
    TEST_MAIN_END("test_mixed_mode");
}
