/* Entropy coder: adaptive bits and bypass bits round-trip for every probability
 * regime, the coded size approaches the source entropy, coefficient arrays of every
 * shape (all zero, sparse, heavy-tailed, the largest magnitude) round-trip exactly,
 * and corrupt input never decodes out of range. The rate estimate's fast path for
 * quantized contiguous arrays equals its general loop exactly, models included. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "testutil.h"
#include "coef_coder.h"
#include "range_coder.h"

static void test_bits(void)
{
    const ml_allocator a = ml_allocator_resolve(NULL);
    const double p1s[] = { 0.001, 0.05, 0.3, 0.5, 0.9, 0.999 };
    size_t k;
    uint64_t rng = 99;
    for (k = 0; k < sizeof(p1s) / sizeof(p1s[0]); k++) {
        enum { N = 200000 };
        static unsigned char bits[N];
        static uint32_t byp[N];
        ml_buffer out;
        ml_range_encoder e;
        ml_range_decoder d;
        ml_prob pe = ML_PROB_INIT, pd = ML_PROB_INIT;
        double h = -(p1s[k] * log2(p1s[k]) + (1 - p1s[k]) * log2(1 - p1s[k]));
        int i, ok = 1;
        ml_buffer_init(&out, &a);
        ml_renc_init(&e, &out);
        for (i = 0; i < N; i++) {
            bits[i] = (unsigned char)((double)(test_rng_next(&rng) >> 11) / 9007199254740992.0 < p1s[k]);
            ml_renc_bit(&e, &pe, bits[i]);
            if ((i & 63) == 0) { byp[i] = (uint32_t)(test_rng_next(&rng) >> 40) & 0xFFFFF; ml_renc_bypass(&e, byp[i], 20); }
        }
        ml_renc_flush(&e);
        /* Near the source entropy plus the bypass bits. An estimator that moves 1/32
         * toward each bit pays for its own noise: a few percent at moderate skew, more
         * where the probability floor (31/32768) and the noise meet at extreme skew. */
        {
            double tol = (p1s[k] < 0.01 || p1s[k] > 0.99) ? 1.15 : 1.06;
            CHECK_MSG(8.0 * out.size <= N * h * tol + (N / 64 + 1) * 20 + 64, "p=%g: %zu bytes for entropy %.0f bits",
                      p1s[k], out.size, N * h);
        }
        ml_rdec_init(&d, out.data, out.size);
        for (i = 0; i < N && ok; i++) {
            if (ml_rdec_bit(&d, &pd) != bits[i]) ok = 0;
            if ((i & 63) == 0 && ml_rdec_bypass(&d, 20) != byp[i]) ok = 0;
        }
        CHECK_MSG(ok, "bits round trip at p=%g", p1s[k]);
        CHECK(d.overrun == 0 && d.pos == out.size);
        ml_buffer_free(&out);
    }
}

static void roundtrip_array(const int32_t *v, uint32_t n, const char *what)
{
    const ml_allocator a = ml_allocator_resolve(NULL);
    ml_buffer out;
    ml_range_encoder e;
    ml_range_decoder d;
    ml_coef_model me, md;
    int32_t *got = (int32_t *)malloc((n + 1) * sizeof(int32_t) * 2);
    ml_buffer_init(&out, &a);
    ml_coef_model_init(&me);
    ml_coef_model_init(&md);
    ml_renc_init(&e, &out);
    ml_coef_encode(&e, &me, v, 1, n);
    /* a second array with stride 2, reusing the adapted model */
    ml_coef_encode(&e, &me, v, 2, n / 2);
    ml_renc_flush(&e);
    ml_rdec_init(&d, out.data, out.size);
    CHECK(ml_coef_decode(&d, &md, got, 1, n));
    CHECK_MSG(memcmp(got, v, n * sizeof(int32_t)) == 0, "array round trip: %s", what);
    CHECK(ml_coef_decode(&d, &md, got, 2, n / 2));
    {
        uint32_t i, ok = 1;
        for (i = 0; i < n / 2; i++) if (got[2 * i] != v[2 * i]) ok = 0;
        CHECK_MSG(ok, "strided array round trip: %s", what);
    }
    CHECK(d.overrun == 0 && d.pos == out.size);
    free(got);
    ml_buffer_free(&out);
}

static void test_arrays(void)
{
    enum { N = 5000 };
    static int32_t v[N];
    uint64_t rng = 7;
    uint32_t i;
    memset(v, 0, sizeof(v));
    roundtrip_array(v, N, "all zero");
    v[N - 1] = -1;
    roundtrip_array(v, N, "one value at the end");
    for (i = 0; i < N; i++) v[i] = (test_rng_next(&rng) % 10 == 0) ? (int32_t)(test_rng_next(&rng) % 7) - 3 : 0;
    roundtrip_array(v, N, "sparse small");
    for (i = 0; i < N; i++) {
        double u = (double)((test_rng_next(&rng) >> 11) + 1) / 9007199254740993.0;
        int32_t m = (int32_t)floor(-log(u) * 40.0);
        v[i] = (test_rng_next(&rng) & 1) ? m : -m;
    }
    roundtrip_array(v, N, "laplacian");
    for (i = 0; i < N; i++) v[i] = (int32_t)(test_rng_next(&rng) % (2u * (ML_COEF_MAX - 1) + 1)) - (ML_COEF_MAX - 1);
    v[0] = ML_COEF_MAX - 1; v[1] = -(ML_COEF_MAX - 1); v[2] = 2; v[3] = -2;
    roundtrip_array(v, N, "uniform up to the largest magnitude");
    roundtrip_array(v, 1, "single value");
}

/* Random bytes as coded data: decoding terminates and never yields a value beyond
 * ML_COEF_MAX (it fails instead). */
static void test_garbage(void)
{
    uint64_t rng = 3;
    int trial;
    for (trial = 0; trial < 200; trial++) {
        unsigned char buf[64];
        int32_t out[1000];
        ml_range_decoder d;
        ml_coef_model m;
        size_t i;
        int ok;
        for (i = 0; i < sizeof(buf); i++) buf[i] = (unsigned char)test_rng_next(&rng);
        ml_coef_model_init(&m);
        ml_rdec_init(&d, buf, sizeof(buf));
        ok = ml_coef_decode(&d, &m, out, 1, 1000);
        if (ok)
            for (i = 0; i < 1000; i++) CHECK(out[i] < ML_COEF_MAX && out[i] > -ML_COEF_MAX);
    }
}

/* Contexts driven to their extremes, then runs of their unlikely bit: each such bit
 * shrinks the range by about 2^10, so normalisation must shift more than one byte
 * (an `if` instead of a loop lets the range collapse and the round trip fail).
 * Whether a run hits depends on the range when it starts, so the lead-in length
 * varies over many trials. */
static void test_extreme_runs(void)
{
    const ml_allocator a = ml_allocator_resolve(NULL);
    static unsigned char bits[6][3400];
    int trial, failures = 0;
    for (trial = 0; trial < 300; trial++) {
        ml_buffer out;
        ml_range_encoder e;
        ml_range_decoder d;
        ml_prob pe[6], pd[6];
        const int lead = 2000 + trial * 3, total = lead + 400;
        int c, i, ok = 1;
        ml_buffer_init(&out, &a);
        ml_renc_init(&e, &out);
        for (c = 0; c < 6; c++) { pe[c] = pd[c] = ML_PROB_INIT; }
        for (c = 0; c < 6; c++)
            for (i = 0; i < total; i++) {
                int likely = 1, phase = i < lead ? 0 : (i - lead) % 100;  /* p of 0 driven to its floor */
                bits[c][i] = (unsigned char)(i >= lead && phase < 3 ? !likely : likely);
            }
        for (i = 0; i < total; i++)
            for (c = 0; c < 6; c++) ml_renc_bit(&e, &pe[c], bits[c][i]);
        ml_renc_flush(&e);
        ml_rdec_init(&d, out.data, out.size);
        for (i = 0; i < total && ok; i++)
            for (c = 0; c < 6; c++) if (ml_rdec_bit(&d, &pd[c]) != bits[c][i]) ok = 0;
        if (!ok || d.overrun != 0 || d.pos != out.size) failures++;
        ml_buffer_free(&out);
    }
    CHECK_MSG(failures == 0, "%d of 300 runs of unlikely bits at extreme probabilities failed to round-trip", failures);
}

/* ml_coef_cost takes a path of its own for contiguous quantized values (stride 1,
 * step 1); the general loop (here through stride 2) must give the same bits and
 * leave the same models, over sparse, dense, heavy-tailed arrays and the extremes. */
static void test_cost_paths(void)
{
    enum { N = 3000 };
    static int32_t v[N], w[2 * N];
    float table[ML_COST_TABLE_SIZE];
    uint32_t seed = 5, t, i, mismatches = 0;
    ml_coef_cost_table_init(table);
    for (t = 0; t < 120; t++) {
        ml_coef_model m1, m2;
        double c1, c2;
        const uint32_t n = t % 7 == 0 ? 1 + t % 5 : N - t;
        for (i = 0; i < n; i++) {
            uint32_t r;
            seed = seed * 1664525u + 1013904223u;
            r = seed >> 8;
            switch (t % 5) {
            case 0: v[i] = 0; break;                                         /* all zero */
            case 1: v[i] = r % 50 == 0 ? (int32_t)(r % 7) - 3 : 0; break;    /* sparse */
            case 2: v[i] = (int32_t)(r % 9) - 4; break;                      /* dense */
            case 3: v[i] = r % 4 ? 0 : (int32_t)((r >> 4) >> (r % 20)) * ((r & 1) ? -1 : 1); break; /* heavy tail */
            default: v[i] = r % 3 == 0 ? ML_COEF_MAX - 1 : r % 3 == 1 ? -(ML_COEF_MAX - 1) : 0; break;
            }
            w[2 * i] = v[i];
            w[2 * i + 1] = 12345;
        }
        ml_coef_model_init(&m1);
        ml_coef_model_init(&m2);
        /* a second array on the same models: the state carried over must agree too */
        c1 = ml_coef_cost(&m1, table, v, 1, n, 1, 0);
        c1 += ml_coef_cost(&m1, table, v, 1, n / 2, 1, 0);
        c2 = ml_coef_cost(&m2, table, w, 2, n, 1, 0);
        c2 += ml_coef_cost(&m2, table, w, 2, n / 2, 1, 0);
        if (c1 != c2 || memcmp(&m1, &m2, sizeof m1) != 0) mismatches++;
    }
    CHECK_MSG(mismatches == 0, "%u of 120 arrays cost differently on the fast path", mismatches);
}

int main(void)
{
    test_cost_paths();
    test_extreme_runs();
    test_bits();
    test_arrays();
    test_garbage();
    TEST_MAIN_END("test_entropy");
}
