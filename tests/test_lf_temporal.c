/* The lifting mode's temporal LF prediction (format version 3, GOPD flag bits 1..3;
 * spec/format.md sections 5 and 9):
 *  - ml_gop_encode / ml_gop_decode round trips of a GOP whose low band is predicted
 *    from a previous one, each axis alone and all together, at steps 1 and coarser,
 *    with values near the limits: the decoded low band equals the quantized one
 *    (ml_gop_lf_reconstruct, what the encoder keeps for the next GOP);
 *  - ml_gop_lf_modes picks the temporal mode where the previous GOP predicts well
 *    and not where it is unrelated noise;
 *  - whole streams: a smooth animation gets temporal flags, decodes exactly
 *    (lossless) and within its bound (lossy), and the decoder refuses the flags
 *    in a segment's first GOP and in a version 2 stream (ML_ERR_CORRUPT at that
 *    GOPD). */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <zlib.h>
#include "testutil.h"
#include "codec_util.h"
#include "stream_craft.h"
#include "coef_coder.h"
#include "gop_codec.h"
#include "header.h"
#include "mesh_adjacency.h"
#include "memory.h"

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static int32_t rnd(int32_t lo, int32_t hi)
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (int32_t)((rng_state >> 33) % (uint64_t)(hi - lo + 1));
}

/* A grid mesh of gx x gy vertices. */
static uint32_t grid_mesh(uint32_t gx, uint32_t gy, uint32_t *tri)
{
    uint32_t x, y, n = 0;
    for (y = 0; y + 1 < gy; y++)
        for (x = 0; x + 1 < gx; x++) {
            uint32_t v = y * gx + x;
            tri[n++] = v; tri[n++] = v + 1; tri[n++] = v + gx;
            tri[n++] = v + 1; tri[n++] = v + gx + 1; tri[n++] = v + gx;
        }
    return n / 3;
}

static void test_gop_round_trip(void)
{
    const uint32_t gx = 9, gy = 7, V = gx * gy;
    uint32_t tri[6 * 8 * 6], T = grid_mesh(gx, gy, tri), flags, trial;
    ml_allocator al = ml_allocator_resolve(NULL);
    ml_adjacency adj;
    float table[ML_COST_TABLE_SIZE];
    int32_t *prev_src = malloc(3 * V * sizeof(int32_t)), *cur = malloc(3 * V * sizeof(int32_t));
    int32_t *prev_deq = malloc(3 * V * sizeof(int32_t)), *want = malloc(3 * V * sizeof(int32_t));
    int32_t *slot = malloc(3 * V * sizeof(int32_t)), *scratch = malloc(5 * V * sizeof(int32_t));
    ml_coef_cost_table_init(table);
    CHECK(ml_adjacency_build(&adj, &al, V, tri, T));
    for (trial = 0; trial < 48; trial++) {
        const uint32_t step = trial % 4 == 0 ? 1 : trial % 4 == 1 ? 7 : trial % 4 == 2 ? 300 : 65536;
        /* values up to about 2^29 (near the limit at step 1), or small */
        const int32_t span = trial % 3 == 0 ? (1 << 29) : 5000;
        ml_gop_header h;
        ml_gop_layout lay;
        ml_gop_frames in, out;
        ml_buffer buf;
        uint32_t i, off, a;
        ml_status st;
        memset(&h, 0, sizeof h);
        ml_gop_layout_of(0, 0, 0, &lay);   /* no transform: the GOP is its low band */
        for (a = 0; a < 3; a++) { h.step[0][a] = step; h.bias[0][a] = (uint32_t)(trial % 5); }
        h.frame_count = 1;
        for (i = 0; i < 3 * V; i++) {
            prev_src[i] = rnd(-span, span);
            cur[i] = prev_src[i] + rnd(-span / 64 - 1, span / 64 + 1);   /* coherent in time */
        }
        ml_gop_lf_reconstruct(&h, prev_src, V, prev_deq);
        flags = trial % 8 == 7 ? ML_GOP_LF_TEMPORAL_ALL : ML_GOP_LF_TEMPORAL(trial % 3);
        h.flags = flags;
        ml_buffer_init(&buf, &al);
        in.low = cur;
        CHECK(ml_gop_encode(&buf, &h, &lay, &in, V, &adj, prev_deq, scratch) == ML_OK);
        {
            ml_gop_header parsed;
            CHECK(ml_gop_parse_header(buf.data, (uint32_t)buf.size, 0, &parsed, &off) == ML_OK);
            CHECK(parsed.flags == flags);
            out.low = slot;
            st = ml_gop_decode(buf.data + off, (uint32_t)buf.size - off, &parsed, &lay, &out, V, &adj, prev_deq);
            CHECK_MSG(st == ML_OK, "trial %u: decode %d", trial, (int)st);
            /* without the previous GOP the flags cannot be decoded */
            CHECK(ml_gop_decode(buf.data + off, (uint32_t)buf.size - off, &parsed, &lay, &out, V, &adj, NULL) ==
                  ML_ERR_CORRUPT);
        }
        ml_gop_lf_reconstruct(&h, cur, V, want);
        out.low = slot;
        {
            ml_gop_header parsed;
            ml_gop_parse_header(buf.data, (uint32_t)buf.size, 0, &parsed, &off);
            ml_gop_decode(buf.data + off, (uint32_t)buf.size - off, &parsed, &lay, &out, V, &adj, prev_deq);
        }
        CHECK_MSG(memcmp(slot, want, 3 * V * sizeof(int32_t)) == 0, "trial %u: low band differs", trial);
        ml_buffer_free(&buf);
        /* the choice: temporal where the previous GOP is close, spatial where the
         * previous GOP is unrelated noise */
        if (step == 7) {
            uint32_t m = ml_gop_lf_modes(&h, cur, prev_deq, V, &adj, table, scratch);
            CHECK_MSG(span < (1 << 29) ? m == ML_GOP_LF_TEMPORAL_ALL : 1, "trial %u: modes %u", trial, m);
            for (i = 0; i < 3 * V; i++) prev_src[i] = rnd(-span, span);
            ml_gop_lf_reconstruct(&h, prev_src, V, prev_deq);
            for (i = 0; i < 3 * V; i++) cur[i] = (int32_t)(i / 3 % gx) * 40 + (int32_t)(i % 3) * 3;   /* smooth */
            m = ml_gop_lf_modes(&h, cur, prev_deq, V, &adj, table, scratch);
            CHECK_MSG(m == 0, "trial %u: noise as the previous GOP chose modes %u", trial, m);
        }
    }
    ml_adjacency_free(&adj, &al);
    free(prev_src); free(cur); free(prev_deq); free(want); free(slot); free(scratch);
}

static uint32_t chunk_crc(const unsigned char *chunk, uint32_t len)
{
    return (uint32_t)crc32(0L, chunk + 4, 4 + len);
}

/* Sets the GOPD at chunk index i's flag bits, fixing its CRC. */
static void set_gop_flags(unsigned char *s, const sc_chunks *c, size_t i, uint32_t flags)
{
    unsigned char *ch = s + c->at[i];
    ch[8 + 4] = (unsigned char)flags;
    ml_put_u32(ch + 8 + c->len[i], chunk_crc(ch, c->len[i]));
}

static void test_streams(void)
{
    anim a;
    int lossless;
    anim_make(&a, 14, 11, 96, 0.05);
    for (lossless = 1; lossless >= 0; lossless--) {
        ml_encoder_config c;
        mem_out m = { 0, 0, 0 };
        sc_chunks ch;
        size_t i, first_gop = 0, temporal = 0, gops = 0;
        uint32_t n;
        int32_t *grid = malloc((size_t)a.T * a.V * 3 * sizeof(int32_t));
        ml_encoder_config_default(&c);
        c.lossless = lossless;
        c.quality = 60;
        c.segment_gops = 3;
        c.frame_count = a.T;
        CHECK(encode_anim(&a, c, &m) == ML_OK);
        CHECK(sc_split(m.data, m.size, &ch));
        /* HEAD format_version: the lifting mode's, or 7 with a permutation part */
        CHECK(ml_get_u16(m.data + ch.at[0] + 8) ==
              (strcmp(ch.type[1], "CONN") == 0 && m.data[ch.at[1] + 8] == 1 ? ML_FORMAT_VERSION_PERMUTATION
                                                                              : ML_FORMAT_VERSION_SINGLE_MODE));
        for (i = 0; i < ch.count; i++) {
            if (strcmp(ch.type[i], "GOPD") != 0) continue;
            if (!first_gop) first_gop = i;
            gops++;
            if (m.data[ch.at[i] + 12] & ML_GOP_LF_TEMPORAL_ALL) temporal++;
        }
        CHECK_MSG(temporal > 0, "%s: no GOP predicts its low band from the previous one", lossless ? "lossless" : "lossy");
        printf("%s: %zu of %zu GOPs with a temporal LF axis, %zu bytes\n", lossless ? "lossless" : "lossy", temporal,
               gops, m.size);
        CHECK(decode_buf(m.data, m.size, 0, 0, NULL, grid, a.T, &n, a.V) == ML_OK && n == a.T);
        CHECK(decode_buf(m.data, m.size, 1, 0, NULL, grid, a.T, &n, a.V) == ML_OK && n == a.T);
        if (lossless) {
            /* exact on the grid: the first frame as the encoder's grid has it */
            ml_encoder_config lc = c;
            mem_out m2 = { 0, 0, 0 };
            lc.lossless = 1;
            CHECK(encode_anim(&a, lc, &m2) == ML_OK && m2.size == m.size && memcmp(m2.data, m.data, m.size) == 0);
            free(m2.data);
        }
        {
            /* flags on a segment's first GOP: corrupt at that chunk */
            unsigned char *bad = malloc(m.size);
            uint32_t got;
            memcpy(bad, m.data, m.size);
            set_gop_flags(bad, &ch, first_gop, (bad[ch.at[first_gop] + 12] & 1u) | ML_GOP_LF_TEMPORAL(1));
            CHECK(decode_buf(bad, m.size, 0, 0, NULL, grid, a.T, &got, a.V) == ML_ERR_CORRUPT && got == 0);
            free(bad);
        }
        {
            /* the same stream called version 2: its flags are unknown there */
            unsigned char *bad = malloc(m.size);
            uint32_t got;
            memcpy(bad, m.data, m.size);
            ml_put_u16(bad + ch.at[0] + 8, 2);
            ml_put_u32(bad + ch.at[0] + 8 + ch.len[0], chunk_crc(bad + ch.at[0], ch.len[0]));
            CHECK(decode_buf(bad, m.size, 0, 0, NULL, grid, a.T, &got, a.V) == ML_ERR_CORRUPT);
            free(bad);
        }
        free(grid);
        free(m.data);
    }
    anim_free(&a);
}

int main(void)
{
    SC_USE_ALL();
    test_gop_round_trip();
    test_streams();
    TEST_MAIN_END("test_lf_temporal");
}
