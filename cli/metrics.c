/* Error measures between two animations (see metrics.h). */
#include "metrics.h"

#include <math.h>
#include <string.h>

void metrics_init(metrics *m, uint32_t vertex_count)
{
    memset(m, 0, sizeof *m);
    m->vertex_count = vertex_count;
}

static double bounding_box_diagonal(const float *xyz, uint32_t vertex_count)
{
    double lo[3], hi[3], d2 = 0.0;
    uint32_t i;
    int c;
    for (c = 0; c < 3; c++)
        lo[c] = hi[c] = xyz[c];
    for (i = 1; i < vertex_count; i++)
        for (c = 0; c < 3; c++) {
            double v = xyz[3 * (size_t)i + c];
            if (v < lo[c]) lo[c] = v;
            if (v > hi[c]) hi[c] = v;
        }
    for (c = 0; c < 3; c++)
        d2 += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return sqrt(d2);
}

void metrics_add_frame(metrics *m, const float *a, const float *b)
{
    double mean[3] = {0.0, 0.0, 0.0};
    double frame_error_sq = 0.0, deviation_sq = 0.0;
    size_t i, n = m->vertex_count;
    int c;

    if (n == 0)
        return;
    if (m->frames == 0)
        m->diagonal = bounding_box_diagonal(a, m->vertex_count);

    /* Two passes over A for the deviation from the frame mean: summing squares and
     * subtracting n * mean^2 would cancel catastrophically for a mesh far from the
     * origin. */
    for (i = 0; i < n; i++)
        for (c = 0; c < 3; c++)
            mean[c] += a[3 * i + c];
    for (c = 0; c < 3; c++)
        mean[c] /= (double)n;

    for (i = 0; i < n; i++) {
        double vertex_sq = 0.0;
        for (c = 0; c < 3; c++) {
            double av = a[3 * i + c];
            double d = av - (double)b[3 * i + c];
            double dev = av - mean[c];
            vertex_sq += d * d;
            deviation_sq += dev * dev;
        }
        frame_error_sq += vertex_sq;
        if (sqrt(vertex_sq) > m->max_vertex_error)
            m->max_vertex_error = sqrt(vertex_sq);
    }
    m->error_sq += frame_error_sq;
    m->deviation_sq += deviation_sq;
    if (m->frames == 0 || frame_error_sq > m->worst_frame_error_sq) {
        m->worst_frame_error_sq = frame_error_sq;
        m->worst_frame = m->frames;
    }
    m->frames++;
}

static double ratio(double num, double den)
{
    if (den > 0.0)
        return num / den;
    return num == 0.0 ? 0.0 : HUGE_VAL;
}

void metrics_get(const metrics *m, metrics_result *r)
{
    double coordinates = 3.0 * (double)m->vertex_count * (double)m->frames;
    memset(r, 0, sizeof *r);
    r->frames = m->frames;
    r->diagonal = m->diagonal;
    if (m->frames == 0 || m->vertex_count == 0)
        return;
    r->kg_error_percent = 100.0 * ratio(sqrt(m->error_sq), sqrt(m->deviation_sq));
    r->rmse = sqrt(m->error_sq / coordinates);
    r->rmse_over_diag = ratio(r->rmse, m->diagonal);
    r->max_error = m->max_vertex_error;
    r->max_error_over_diag = ratio(r->max_error, m->diagonal);
    r->worst_frame = m->worst_frame;
    r->worst_frame_rmse = sqrt(m->worst_frame_error_sq / (3.0 * (double)m->vertex_count));
    r->worst_frame_rmse_over_diag = ratio(r->worst_frame_rmse, m->diagonal);
}
