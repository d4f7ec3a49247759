/* The connectivity bit I/O's pricing mode (conn_bitio.h), which the permutation
 * encoder uses to choose among the ways to a triangle: priced before each symbol is
 * coded, the bits add up to what the range coder then writes (within its flush and
 * rounding), pricing leaves the models as they were, and a symbol the models expect
 * is priced below one they do not. The coded symbols also decode back. */
#include <math.h>
#include <string.h>
#include "testutil.h"
#include "conn_bitio.h"
#include "buffer.h"
#include "memory.h"

#define CTX 8
#define NSYM 30000
#define EGP_TEST 12

typedef struct models { ml_abit bit[CTX]; ml_abit eg[EGP_TEST]; } models;

/* symbol k: an adaptive bit of context k % CTX, skewed by context, or every fifth an
 * Exp-Golomb value (geometric-ish) with a bypass suffix */
static void make_symbols(uint64_t *rng, int *bits, uint32_t *vals)
{
    int k;
    for (k = 0; k < NSYM; k++) {
        const uint64_t r = test_rng_next(rng);
        const double p_one = 0.05 + 0.11 * (k % CTX);      /* 0.05 .. 0.82 */
        bits[k] = (double)(r >> 11) / 9007199254740992.0 < p_one;
        vals[k] = (uint32_t)((r >> 3) & 7u) * (uint32_t)((r >> 6) & 3u) + (uint32_t)(((r >> 9) & 63u) == 0) * 200u;
    }
}

/* prices symbol k with the models as they are */
static double price(models *m, int k, int bit, uint32_t val)
{
    double bits = 0.0;
    ml_bitio c;
    memset(&c, 0, sizeof(c));
    c.cost = &bits;
    if (k % 5 == 4) ml_bio_eg(&c, m->eg, EGP_TEST, val, 1000);
    else ml_bio_abit(&c, &m->bit[k % CTX], bit);
    return c.bad ? -1e9 : bits;   /* (fails the sum's check below) */
}

static uint32_t code(ml_bitio *io, models *m, int k, int bit, uint32_t val)
{
    if (k % 5 == 4) return ml_bio_eg(io, m->eg, EGP_TEST, val, 1000);
    return (uint32_t)ml_bio_abit(io, &m->bit[k % CTX], bit);
}

int main(void)
{
    static int bits[NSYM];
    static uint32_t vals[NSYM];
    models m, before, dm;
    ml_allocator a = ml_allocator_resolve(NULL);
    ml_buffer out;
    ml_range_encoder e;
    ml_range_decoder d;
    ml_bitio io;
    uint64_t rng = 0x5eed1234abcdull;
    double priced = 0.0, priced_bits = 0.0, inverted = 0.0;
    int k, pricing_kept_models = 1, same = 1;
    make_symbols(&rng, bits, vals);
    ml_abit_init(m.bit, CTX);
    ml_abit_init(m.eg, EGP_TEST);
    ml_buffer_init(&out, &a);
    ml_renc_init(&e, &out);
    memset(&io, 0, sizeof(io));
    io.enc = &e;
    for (k = 0; k < NSYM; k++) {
        before = m;
        {
            const double b = price(&m, k, bits[k], vals[k]);
            priced += b;
            if (k % 5 != 4) {
                priced_bits += b;
                inverted += price(&m, k, !bits[k], vals[k]);
            }
        }
        if (memcmp(&before, &m, sizeof(m)) != 0) pricing_kept_models = 0;
        code(&io, &m, k, bits[k], vals[k]);
    }
    ml_renc_flush(&e);
    CHECK(!out.failed);
    CHECK_MSG(pricing_kept_models, "pricing changed a model");
    /* the coder's output: the priced bits plus its flush (5 bytes) and rounding */
    CHECK_MSG(fabs(8.0 * (double)out.size - priced) < 0.002 * priced + 48.0,
              "priced %.1f bits, coded %zu bytes", priced, out.size);
    /* the models learnt the skew: the other bit costs more */
    CHECK_MSG(inverted > 1.5 * priced_bits, "inverted bits priced %.1f against %.1f", inverted, priced_bits);
    fprintf(stderr, "  %d symbols: priced %.1f bits, coded %zu bytes (%.1f bits); the adaptive bits %.1f, inverted %.1f\n",
            NSYM, priced, out.size, 8.0 * (double)out.size, priced_bits, inverted);
    /* and they decode back */
    ml_abit_init(dm.bit, CTX);
    ml_abit_init(dm.eg, EGP_TEST);
    ml_rdec_init(&d, out.data, out.size);
    memset(&io, 0, sizeof(io));
    io.dec = &d;
    for (k = 0; k < NSYM && same; k++) {
        const uint32_t got = code(&io, &dm, k, 0, 0);
        same = !io.bad && got == (k % 5 == 4 ? vals[k] : (uint32_t)bits[k]);
    }
    CHECK_MSG(same, "symbol %d decoded wrong", k - 1);
    CHECK(memcmp(&dm, &m, sizeof(m)) == 0);
    ml_buffer_free(&out);
    TEST_MAIN_END("test_bitio");
}
