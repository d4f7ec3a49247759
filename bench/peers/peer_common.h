/* What every peer program shares: the whole sequence in memory, a monotonic clock,
 * the memcpy reference, the error of a decoded sequence, and the CSV row in exactly
 * the columns of bench/mlbench.c, so the summarizer treats all codecs alike. */
#ifndef PEER_COMMON_H
#define PEER_COMMON_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct peer_seq {
    uint32_t V, F, T;     /* vertices, frames, triangles */
    uint32_t *tri;        /* 3 * T indices */
    float *xyz;           /* F * V * 3 floats, frame after frame */
} peer_seq;

/* Command line shared by all peers: IN [--topology OBJ] [--name LABEL] [--repeat R]
 * [--quick] [--dump PREFIX]. */
typedef struct peer_args {
    const char *in, *topology, *name;
    const char *dump;     /* write intermediate streams to PREFIX-*, for checks by hand */
    int repeat;
    int quick;            /* fewer operating points, for a smoke test */
} peer_args;

/* Parses the shared arguments; returns 0, or prints usage and returns -1. */
int peer_parse_args(int argc, char **argv, peer_args *a, const char *prog);

/* Loads the whole sequence (file reading is never timed). Exits with a message on
 * failure, since a peer without its input has nothing to measure. */
void peer_load(const peer_args *a, peer_seq *s);
void peer_free(peer_seq *s);

double peer_now(void);   /* CLOCK_MONOTONIC in seconds */

/* Best-of-repeat time of copying the decoded size (F * V * 3 floats) in this process:
 * the physical reference decode speeds are divided by. */
double peer_memcpy_seconds(const peer_seq *s, int repeat);

typedef struct peer_error { double kg_percent, rmse_over_diag, max_over_diag; } peer_error;

/* Error of dec (F * V * 3 floats, the original vertex order) against the original,
 * through cli/metrics.c, the module mlbench uses. */
peer_error peer_measure(const peer_seq *s, const float *dec);

/* One CSV row. params must not contain a comma. Latency and memory columns that
 * do not apply are 0. */
typedef struct peer_row {
    const char *codec;
    char params[160];
    size_t bytes;
    peer_error err;
    double enc_s, dec_s, copy_s;
    size_t enc_peak, dec_peak;
    uint32_t enc_latency, dec_latency;
} peer_row;
void peer_print_row(const peer_args *a, const peer_seq *s, const peer_row *r);

/* With --dump PREFIX, writes n bytes to PREFIX-suffix (else does nothing). */
void peer_dump(const peer_args *a, const char *suffix, const void *data, size_t n);

/* Bounding box of the whole sequence (lo, hi: 3 floats each). */
void peer_bbox(const peer_seq *s, float lo[3], float hi[3]);

#ifdef __cplusplus
}
#endif
#endif
