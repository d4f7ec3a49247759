/* --mode auto: which of the candidate streams of one input to keep.
 *
 * Each candidate is a complete stream of the same input in another mode. It is
 * decoded and compared with the input frame by frame (cli/metrics.h), and the
 * candidates are ranked by their rate at equal error: at the rates these codecs
 * work at, each halving of the error costs about one bit per coordinate (6 dB per
 * bit), so a stream of R bpvf at KG error e stands for R + 3 log2(e / e0) bpvf at
 * any common error e0. Targets bring the candidates' errors (--kg-error, --rmse)
 * or rates (--rate) close together, where this correction is small, and a stream
 * that misses its target is kept only when both do; with --quality the score
 * weighs the modes' different trade-offs. */
#ifndef MODE_CHOICE_H
#define MODE_CHOICE_H

#include <stdint.h>
#include <stdio.h>

#include "seq_reader.h"

typedef struct mode_candidate {
    const char *mode_name;
    const char *path;       /* the stream */
    int usable;             /* encoded and measured */
    uint64_t bytes;
    uint32_t frames, vertices;
    double kg_error;        /* percent, on its own decoded frames */
    double rmse_over_diag;  /* ... and the RMSE over the first frame's box diagonal */
} mode_candidate;

/* The target both candidates were encoded for, which a kept stream must meet. */
typedef enum mode_target_kind { MODE_TARGET_NONE, MODE_TARGET_RATE, MODE_TARGET_KG, MODE_TARGET_RMSE } mode_target_kind;
typedef struct mode_target {
    mode_target_kind kind;
    double value;           /* bpvf, KG percent, RMSE / diagonal */
} mode_target;

double mode_bpvf(uint64_t bytes, uint32_t vertices, uint32_t frames);

/* Decodes cand->path next to the frames `input` gives (opened afresh, at its first
 * frame) and sets cand->kg_error. A stream encoded with `reorder` gives its
 * vertices in the coder's order: each is compared with its input vertex
 * (ml_encoder_vertex_order of the input's triangles, coded as a triangle list when
 * triangle_list is set). Returns 0, or -1 with a message. */
int mode_candidate_measure(mode_candidate *cand, seq_reader *input, int reorder, int triangle_list, char *err,
                           size_t errlen);

/* The rate at equal error that ranks the candidates (lower is better). */
double mode_score(const mode_candidate *cand);

/* The index of the usable candidate with the lowest score among those that meet
 * the target (the rate within 2%, KG error or RMSE within 5%: the encoder's
 * tolerances); when none does, the one closest to it. On a tie the earlier one (the
 * caller lists the lowest-latency mode first). At least one must be usable;
 * target may be NULL (no target: the score alone). */
int mode_choose(const mode_candidate *cand, int n, const mode_target *target);

/* One line: the mode kept and what each candidate measured. */
void mode_choice_print(FILE *out, const mode_candidate *cand, int n, int pick);

#endif
