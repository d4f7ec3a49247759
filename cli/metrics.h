/* Streaming comparison of two animations A (the reference) and B, frame by frame.
 *
 * KG error (Karni & Gotsman, in the form of Payan & Antonini eq. 5-6):
 *     KG = 100 * ||G - G'|| / ||G - E(G)||
 * where G is the 3V x T matrix of A, G' the one of B, E(G) holds in column t the
 * mean x, y and z of A's frame t repeated over the vertices, and the norms are
 * Frobenius norms. Also: RMSE over all 3VT coordinates, the largest per-vertex
 * Euclidean error, and the frame with the largest RMSE, each also divided by the
 * bounding-box diagonal of A's first frame. Sums are kept in double. */
#ifndef METRICS_H
#define METRICS_H

#include <stdint.h>

typedef struct metrics {
    uint32_t vertex_count;
    uint32_t frames;
    double error_sq;      /* ||G - G'||^2 */
    double deviation_sq;  /* ||G - E(G)||^2 */
    double max_vertex_error;
    double diagonal;      /* of A's first frame */
    double worst_frame_error_sq;
    uint32_t worst_frame;
} metrics;

typedef struct metrics_result {
    uint32_t frames;
    double kg_error_percent;    /* +inf if A has no deviation from its means but B differs */
    double rmse, rmse_over_diag;
    double max_error, max_error_over_diag;
    uint32_t worst_frame;       /* 0-based */
    double worst_frame_rmse, worst_frame_rmse_over_diag;
    double diagonal;
} metrics_result;

void metrics_init(metrics *m, uint32_t vertex_count);

/* Adds one frame of A and the same frame of B (3 * vertex_count floats each). */
void metrics_add_frame(metrics *m, const float *a, const float *b);

/* The results so far. Ratios with a zero denominator are 0 when the numerator is 0
 * too, +inf otherwise. */
void metrics_get(const metrics *m, metrics_result *result);

#endif
