/* Fuzz target: round trip. A small mesh and its frames are derived from the input,
 * encoded with settings from the input (lossless or lossy; quality, rule or fixed
 * steps; quality, KG, rate or RMSE targets; any filter, levels, segment length, grid bits; grid or arbitrary
 * triangles; valence coder or triangle list; input or traversal order), decoded,
 * and checked:
 *   - the stream decodes with ML_OK to exactly the frames pushed, and the triangles
 *     (in traversal order only their count, and the frames only in number);
 *   - lossless: every grid coordinate equals the input's on the stream's grid;
 *   - lossy: every grid coordinate is within the bound the steps imply.
 *
 * The lossy bound, in grid units, per axis. The encoder quantizes each coefficient
 * c of band b with step s (the largest step any GOP used for that band and axis):
 * q = sign(c) floor((|c| + r) / s) with 0 <= r < s, and the decoder reconstructs
 * |q| s + floor(s bias / 16), bias <= 15, so |c - c'| < 2s. The spatial prediction
 * codes the quantized values exactly. The inverse lifting of one level then takes
 * errors e_s (low band) and e_d (high band) to
 *   even: e_s + e_d / 2 + 1          (update: floor((dl + dr + 2) / 4); the floor of a
 *                                      perturbed value moves by at most |delta| + 1)
 *   odd:  e_d + 2 sum|c_i| e_even / 2^sh + 1   (prediction)
 * and the level's output error is the larger; from level N down to 1 this gives the
 * bound on the reconstructed grid. */
#include <math.h>
#include "fuzz_common.h"
#include "bytes.h"
#include "chunk.h"
#include "gop_codec.h"
#include "grid.h"
#include "lifting.h"

typedef struct rt_in { const uint8_t *p; size_t n, pos; } rt_in;
static uint32_t rt_byte(rt_in *in) { return in->pos < in->n ? in->p[in->pos++] : 0; }

typedef struct rt_out { uint8_t *data; size_t size, cap; } rt_out;

static int rt_write(void *user, const void *data, size_t size)
{
    rt_out *o = (rt_out *)user;
    if (o->size + size > o->cap) {
        size_t cap = o->cap ? o->cap : 4096;
        uint8_t *q;
        while (cap < o->size + size) cap *= 2;
        q = (uint8_t *)realloc(o->data, cap);
        FUZZ_CHECK(q != NULL);
        o->data = q;
        o->cap = cap;
    }
    memcpy(o->data + o->size, data, size);
    o->size += size;
    return 0;
}

/* Largest step of each band and axis over the stream's GOPD chunks. */
static void rt_max_steps(const uint8_t *s, size_t n, uint32_t levels, uint32_t mx[ML_MAX_LEVELS + 1][3])
{
    size_t pos = ML_SIGNATURE_SIZE;
    memset(mx, 0, sizeof(uint32_t) * (ML_MAX_LEVELS + 1) * 3);
    while (pos + ML_CHUNK_OVERHEAD <= n) {
        uint32_t len = ml_get_u32(s + pos);
        if (memcmp(s + pos + 4, "GOPD", 4) == 0) {
            ml_gop_header h;
            uint32_t off, b, a;
            FUZZ_CHECK(ml_gop_parse_header(s + pos + 8, len, levels, &h, &off) == ML_OK);
            for (b = 0; b <= levels; b++)
                for (a = 0; a < 3; a++)
                    if (h.step[b][a] > mx[b][a]) mx[b][a] = h.step[b][a];
        }
        pos += ML_CHUNK_OVERHEAD + (size_t)len;
    }
}

static double rt_bound(ml_filter filter, uint32_t levels, uint32_t mx[ML_MAX_LEVELS + 1][3], int axis)
{
    const ml_filter_info *f = ml_filter_get(filter);
    double e = 2.0 * mx[0][axis], csum = 0.0;
    uint32_t j;
    int i;
    for (i = 0; i < f->predict_pairs; i++) csum += fabs((double)f->predict_coef[i]);
    for (j = levels; j >= 1; j--) {
        double ed = 2.0 * mx[j][axis];
        double even = f->has_update ? e + ed / 2.0 + 1.0 : e;
        double odd = ed + 2.0 * csum * even / (double)(1u << f->predict_shift) + 1.0;
        e = even > odd ? even : odd;
    }
    return e;
}

FUZZ_ENTRY(roundtrip)
{
    rt_in in;
    uint32_t gx, gy, V, T = 0, F, t, v, pushed = 0, i, steps[3 * (ML_MAX_LEVELS + 1)];
    uint32_t *tri;
    float *xyz, *frames;
    double scale;
    int own_tri;
    ml_encoder_config c;
    ml_encoder *e;
    ml_status s;
    rt_out out = { NULL, 0, 0 };
    fuzz_alloc enc_counter;
    in.p = data; in.n = size; in.pos = 0;
    gx = 1 + rt_byte(&in) % 8;
    gy = 1 + rt_byte(&in) % 8;
    V = gx * gy;
    F = rt_byte(&in) % 41;
    ml_encoder_config_default(&c);
    {
        uint32_t b = rt_byte(&in);
        c.filter = (ml_filter)(b & 3);
        c.levels = (b >> 2) % (ML_MAX_LEVELS + 1);
        b = rt_byte(&in);
        c.segment_gops = b % 5;
        c.lossless = (b >> 3) & 1;
        c.allocation = (ml_allocation)((b >> 4) % 3);
        own_tri = (b >> 6) & 1;
        c.reorder = (b >> 7) & 1;
        c.quality = (float)(rt_byte(&in) % 101);
        c.grid_bits = ML_MIN_GRID_BITS + rt_byte(&in) % (ML_MAX_GRID_BITS - ML_MIN_GRID_BITS + 1);
        scale = ldexp(1.0, -(int)(rt_byte(&in) % 12));
        b = rt_byte(&in);
        if (b & 1) c.frame_count = F;
        c.triangle_list = (b >> 1) & 1;
        /* bits 2-3: the target of the bit allocation (quality, KG error, rate, RMSE),
         * its value from the quality byte */
        if (c.allocation == ML_ALLOCATION_RD) {
            switch ((b >> 2) & 3) {
            case 1: c.target = ML_TARGET_KG_ERROR; c.target_value = 0.05 + 0.05 * c.quality; break;
            case 2: c.target = ML_TARGET_RATE; c.target_value = 0.5 + 0.155 * c.quality; break;
            case 3: c.target = ML_TARGET_RMSE; c.target_value = 1e-5 * (1.0 + c.quality); break;
            default: break;
            }
        }
    }
    for (i = 0; i < 3 * (c.levels + 1); i++) {
        uint32_t b0 = rt_byte(&in), b1 = rt_byte(&in);
        steps[i] = 1 + ((b0 | (b1 << 8)) % 3000);
    }
    c.fixed_steps = steps;
    /* triangles: the grid's, or any list read from the input */
    tri = (uint32_t *)malloc(sizeof(uint32_t) * 3 * (2 * (size_t)V + 2));
    FUZZ_CHECK(tri != NULL);
    if (own_tri) {
        T = rt_byte(&in) % (2 * V + 1);
        for (i = 0; i < 3 * T; i++) tri[i] = rt_byte(&in) % V;
    } else {
        uint32_t x, y;
        for (y = 0; y + 1 < gy; y++)
            for (x = 0; x + 1 < gx; x++) {
                uint32_t q = y * gx + x;
                tri[3 * T] = q; tri[3 * T + 1] = q + 1; tri[3 * T + 2] = q + gx; T++;
                tri[3 * T] = q + 1; tri[3 * T + 1] = q + gx + 1; tri[3 * T + 2] = q + gx; T++;
            }
    }
    /* frames: a sheet plus input-driven offsets, smooth-ish in time */
    xyz = (float *)calloc((size_t)V * 3, sizeof(float));
    frames = (float *)malloc((size_t)(F ? F : 1) * V * 3 * sizeof(float));
    FUZZ_CHECK(xyz && frames);
    memset(&enc_counter, 0, sizeof(enc_counter));
    c.allocator.alloc = fuzz_alloc_fn;
    c.allocator.free = fuzz_free_fn;
    c.allocator.user = &enc_counter;
    c.write = rt_write;
    c.write_user = &out;
    s = ml_encoder_create(&c, V, tri, T, &e);
    if (s != ML_OK) {
        FUZZ_CHECK(s == ML_ERR_INVALID_ARGUMENT && e == NULL);
        FUZZ_CHECK(enc_counter.live == 0);
        free(tri); free(xyz); free(frames);
        return 0;
    }
    for (v = 0; v < V; v++) {
        xyz[3 * v] = (float)(v % gx) / (float)gx;
        xyz[3 * v + 1] = (float)(v / gx) / (float)gy;
    }
    for (t = 0; t < F; t++) {
        for (v = 0; v < 3 * V; v++) xyz[v] += (float)((double)(int8_t)rt_byte(&in) * scale / 128.0);
        s = ml_encoder_push_frame(e, xyz);
        if (s == ML_ERR_RANGE) continue;   /* off the grid's headroom: not consumed */
        FUZZ_CHECK(s == ML_OK);
        memcpy(frames + (size_t)pushed * V * 3, xyz, (size_t)V * 3 * sizeof(float));
        pushed++;
    }
    s = ml_encoder_finish(e);
    ml_encoder_destroy(e);
    FUZZ_CHECK(enc_counter.live == 0 && enc_counter.blocks == 0);
    if (s == ML_ERR_INVALID_ARGUMENT && c.frame_count && pushed != F) goto done;  /* count given, frames refused */
    FUZZ_CHECK(s == ML_OK);
    {
        ml_decoder_config dc;
        ml_decoder *d;
        ml_stream_info info;
        ml_conn_info ci;
        ml_grid g;
        uint32_t mx[ML_MAX_LEVELS + 1][3], n = 0, idx;
        double bound[3];
        int32_t *want = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t));
        int32_t *got = (int32_t *)malloc((size_t)V * 3 * sizeof(int32_t));
        const uint32_t *dtri;
        uint32_t dT;
        size_t used;
        int a;
        FUZZ_CHECK(want && got);
        fuzz_decoder_config(&dc, NULL);
        FUZZ_CHECK(ml_decoder_create(&dc, &d) == ML_OK);
        FUZZ_CHECK(ml_decoder_push(d, out.data, out.size, &used) == ML_OK);
        FUZZ_CHECK(ml_decoder_get_info(d, &info) == ML_OK);
        g.bits = info.grid_bits;
        memcpy(g.origin, info.grid_origin, sizeof(g.origin));
        g.step = info.grid_step;
        FUZZ_CHECK(ml_decoder_get_triangles(d, &dtri, &dT) == ML_OK && dT == T);
        FUZZ_CHECK(ml_decoder_get_connectivity(d, &ci) == ML_OK);
        for (i = 0; i < 3 * T; i++) FUZZ_CHECK(dtri[i] < V);
        if (!ci.traversal_order) FUZZ_CHECK(T == 0 || memcmp(dtri, tri, 3 * (size_t)T * sizeof(uint32_t)) == 0);
        else FUZZ_CHECK(c.reorder);
        rt_max_steps(out.data, out.size, c.levels, mx);
        for (a = 0; a < 3; a++) bound[a] = rt_bound(c.filter, c.levels, mx, a);
        for (;;) {
            ml_status ps = ml_decoder_pull_frame_grid(d, got, &idx);
            if (ps == ML_NEED_INPUT) {
                size_t more;
                FUZZ_CHECK(used < out.size);
                FUZZ_CHECK(ml_decoder_push(d, out.data + used, out.size - used, &more) == ML_OK);
                used += more;
                continue;
            }
            if (ps != ML_OK) break;
            FUZZ_CHECK(idx == n && n < pushed);
            FUZZ_CHECK(ml_grid_quantize(&g, frames + (size_t)n * V * 3, V, want));
            for (v = 0; v < 3 * V && !ci.traversal_order; v++) {
                double err = fabs((double)got[v] - (double)want[v]);
                if (c.lossless ? err != 0.0 : err > bound[v % 3]) {
                    fprintf(stderr, "frame %u value %u: got %d want %d (bound %g, lossless %d)\n",
                            n, v, got[v], want[v], bound[v % 3], c.lossless);
                    abort();
                }
            }
            n++;
        }
        FUZZ_CHECK(used == out.size);
        FUZZ_CHECK(ml_decoder_finish(d) == ML_OK);
        FUZZ_CHECK(ml_decoder_pull_frame_grid(d, got, &idx) == ML_END);
        FUZZ_CHECK(n == pushed);
        ml_decoder_destroy(d);
        free(want);
        free(got);
    }
done:
    free(out.data);
    free(tri);
    free(xyz);
    free(frames);
    return 0;
}
