/* spatial_probe: what spatial prediction of quantized coefficients would save,
 * before it is built into the format (issue 6). For each band of the whole-sequence
 * transform, quantized with one step, prints the coefficient coder's simulated
 * cost (ml_coef_cost, within 0.2% of real coding) of:
 *   raw        the quantized values in vertex-index order (the current format),
 *   mean/index each value minus the rounded mean of its already-coded mesh
 *              neighbours (smaller index), in vertex-index order,
 *   mean/bfs   the same in breadth-first order over the mesh.
 *   alloc_probe-like usage: spatial_probe IN --topology OBJ [--step S] [--levels N] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "meshlift.h"
#include "seq_reader.h"
#include "lifting.h"
#include "grid.h"
#include "quantizer.h"
#include "coef_coder.h"

static uint32_t *adj_start, *adj;

static void build_adjacency(uint32_t V, const uint32_t *tri, uint32_t T)
{
    uint32_t *deg = calloc(V + 1, sizeof(uint32_t)), t, c, *fill;
    adj_start = calloc(V + 1, sizeof(uint32_t));
    for (t = 0; t < T; t++) for (c = 0; c < 3; c++) deg[tri[3 * t + c]] += 2;
    for (t = 0; t < V; t++) adj_start[t + 1] = adj_start[t] + deg[t];
    adj = malloc((adj_start[V] + 1) * sizeof(uint32_t));
    fill = calloc(V, sizeof(uint32_t));
    for (t = 0; t < T; t++)
        for (c = 0; c < 3; c++) {
            uint32_t a = tri[3 * t + c], b = tri[3 * t + (c + 1) % 3], d = tri[3 * t + (c + 2) % 3];
            adj[adj_start[a] + fill[a]++] = b;
            adj[adj_start[a] + fill[a]++] = d;
        }
    free(deg); free(fill);
}

/* order[i] = vertex coded i-th; rank[v] = its position */
static void bfs_order(uint32_t V, uint32_t *order, uint32_t *rank)
{
    uint32_t head = 0, tail = 0, s, i;
    for (i = 0; i < V; i++) rank[i] = UINT32_MAX;
    for (s = 0; s < V; s++) {
        if (rank[s] != UINT32_MAX) continue;
        rank[s] = tail; order[tail++] = s;
        while (head < tail) {
            uint32_t v = order[head++];
            for (i = adj_start[v]; i < adj_start[v + 1]; i++)
                if (rank[adj[i]] == UINT32_MAX) { rank[adj[i]] = tail; order[tail++] = adj[i]; }
        }
    }
}

static void residuals(const int32_t *q, uint32_t V, const uint32_t *order, const uint32_t *rank, int32_t *out)
{
    uint32_t i, k;
    for (i = 0; i < V; i++) {
        uint32_t v = order[i];
        int64_t sum = 0; uint32_t n = 0;
        for (k = adj_start[v]; k < adj_start[v + 1]; k++)
            if (rank[adj[k]] < i) { sum += q[adj[k]]; n++; }
        out[i] = q[v] - (n ? (int32_t)floor((double)sum / n + 0.5) : 0);
    }
}

int main(int argc, char **argv)
{
    const char *in = NULL, *topo = NULL;
    uint32_t step = 64, levels = 4, V, F = 0, cap = 64, t, k, ntri, b;
    seq_reader *r; char err[512]; float *seq; int i;
    const uint32_t *tri;
    static float table[ML_COST_TABLE_SIZE];
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--topology") && i + 1 < argc) topo = argv[++i];
        else if (!strcmp(argv[i], "--step") && i + 1 < argc) step = (uint32_t)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--levels") && i + 1 < argc) levels = (uint32_t)atoi(argv[++i]);
        else in = argv[i];
    }
    if (!in || seq_reader_open(in, topo, 0, &r, err, sizeof err) != 0) { fprintf(stderr, "usage: spatial_probe IN --topology OBJ [--step S]\n"); return 2; }
    ml_coef_cost_table_init(table);
    V = seq_reader_vertex_count(r); tri = seq_reader_triangles(r, &ntri);
    build_adjacency(V, tri, ntri);
    seq = malloc((size_t)cap * V * 3 * sizeof(float));
    for (;;) { int g; if (F == cap) { cap *= 2; seq = realloc(seq, (size_t)cap * V * 12); } g = seq_reader_next(r, seq + (size_t)F * V * 3, err, sizeof err); if (g <= 0) break; F++; }
    {
        ml_grid g; float mn[3], mx[3];
        int32_t *grid = malloc((size_t)F * V * 12), *coef = malloc((size_t)F * V * 12), *sig = malloc(F * 8 + 8), *scr = malloc(F * 8 + 8);
        uint32_t *order = malloc(V * 4), *rank = malloc(V * 4), *ident = malloc(V * 4);
        int32_t *q = malloc(V * 4), *res = malloc(V * 4);
        const ml_filter_info *fi = ml_filter_get(ML_FILTER_4_2);
        ml_bounds_of(seq, V, mn, mx); ml_grid_from_bounds(&g, 16, mn, mx);
        for (t = 0; t < F; t++) ml_grid_quantize(&g, seq + (size_t)t * V * 3, V, grid + (size_t)t * V * 3);
        for (k = 0; k < V * 3; k++) {
            for (t = 0; t < F; t++) sig[t] = grid[(size_t)t * V * 3 + k];
            ml_lift_forward_reference(fi, levels, sig, F, scr + F, scr);
            for (t = 0; t < F; t++) coef[(size_t)t * V * 3 + k] = scr[F + t];
        }
        bfs_order(V, order, rank);
        for (t = 0; t < V; t++) ident[t] = t;
        printf("%s: step %u, [4,2] %u levels; simulated bits per coefficient\n", in, step, levels);
        printf("%-6s %10s %12s %12s %12s %12s %12s\n", "band", "coeffs", "raw", "mean/index", "mean/bfs", "+nbr ctx", "+nbr+time");
        for (b = 0; b <= levels; b++) {
            uint32_t start = b == 0 ? 0 : ml_lift_low_length(F, b), len = b == 0 ? ml_lift_low_length(F, levels) : ml_lift_low_length(F, b - 1) / 2, a, f;
            double raw = 0, mi = 0, mb = 0, mc = 0, mt = 0;
            static int32_t prevres[3][1 << 20];
            for (f = 0; f < len; f++)
                for (a = 0; a < 3; a++) {
                    ml_coef_model m1, m2, m3, m4, m5;
                    uint32_t *cx = malloc(V * sizeof(uint32_t)), *cx2 = malloc(V * sizeof(uint32_t));
                    uint32_t v;
                    for (v = 0; v < V; v++) q[v] = ml_quantize(coef[(size_t)(start + f) * V * 3 + 3 * v + a], step, b ? step * 6 / 16 : step / 2);
                    ml_coef_model_init(&m1); ml_coef_model_init(&m2); ml_coef_model_init(&m3);
                    if (b == 0) {   /* the low band: raw means differences along the index */
                        int32_t prev = 0;
                        for (v = 0; v < V; v++) { res[v] = q[v] - prev; prev = q[v]; }
                        raw += ml_coef_cost(&m1, table, res, 1, V, 1, 0);
                    } else raw += ml_coef_cost(&m1, table, q, 1, V, 1, 0);
                    residuals(q, V, order, rank, res); mb += ml_coef_cost(&m3, table, res, 1, V, 1, 0);
                    residuals(q, V, ident, ident, res); mi += ml_coef_cost(&m2, table, res, 1, V, 1, 0);
                    /* contexts: twice the mean residual magnitude of the earlier
                     * neighbours; then plus the same vertex's residual magnitude in the
                     * previous frame of this band (the coder would reset per GOP) */
                    for (v = 0; v < V; v++) {
                        uint64_t sm = 0; uint32_t nn = 0, kk;
                        for (kk = adj_start[v]; kk < adj_start[v + 1]; kk++)
                            if (adj[kk] < v) { sm += (uint64_t)(res[adj[kk]] < 0 ? -res[adj[kk]] : res[adj[kk]]); nn++; }
                        cx[v] = nn ? (uint32_t)((2 * sm + nn / 2) / nn) : 0;
                        if (cx[v] > 0xFFFF) cx[v] = 0xFFFF;
                        cx2[v] = cx[v] + (f > 0 && b > 0 ? (uint32_t)(prevres[a][v] < 0 ? -prevres[a][v] : prevres[a][v]) : 0);
                    }
                    ml_coef_model_init(&m4); ml_coef_model_init(&m5);
                    mc += ml_coef_cost_with_context(&m4, table, res, V, cx);
                    mt += ml_coef_cost_with_context(&m5, table, res, V, cx2);
                    memcpy(prevres[a], res, V * sizeof(int32_t));
                    free(cx); free(cx2);
                }
            if (b == 0) {
                /* the low band from the previous GOP's: temporal difference, and the
                 * spatial prediction of that difference */
                double tcost = 0, tscost = 0;
                int32_t *qprev = malloc(V * 4), *d = malloc(V * 4);
                for (a = 0; a < 3; a++)
                    for (f = 0; f < len; f++) {
                        ml_coef_model m6, m7;
                        uint32_t v;
                        for (v = 0; v < V; v++) q[v] = ml_quantize(coef[(size_t)f * V * 3 + 3 * v + a], step, step / 2);
                        if (f == 0) { residuals(q, V, ident, ident, res); ml_coef_model_init(&m6); tcost += ml_coef_cost(&m6, table, res, 1, V, 1, 0); tscost += ml_coef_cost(&m6, table, res, 1, V, 1, 0); }
                        else {
                            for (v = 0; v < V; v++) d[v] = q[v] - qprev[v];
                            ml_coef_model_init(&m6); tcost += ml_coef_cost(&m6, table, d, 1, V, 1, 0);
                            residuals(d, V, ident, ident, res);
                            ml_coef_model_init(&m7); tscost += ml_coef_cost(&m7, table, res, 1, V, 1, 0);
                        }
                        memcpy(qprev, q, V * 4);
                    }
                printf("LF temporal: previous GOP %.4f, spatial of the temporal difference %.4f bits/coef\n",
                       tcost / (len * V * 3.0), tscost / (len * V * 3.0));
                free(qprev); free(d);
            }
            printf("%-6s %10u %12.4f %12.4f %12.4f %12.4f %12.4f\n", b == 0 ? "LF" : (b == 1 ? "HF1" : b == 2 ? "HF2" : b == 3 ? "HF3" : "HF4+"),
                   len * V * 3, raw / (len * V * 3.0), mi / (len * V * 3.0), mb / (len * V * 3.0), mc / (len * V * 3.0), mt / (len * V * 3.0));
        }
    }
    return 0;
}

