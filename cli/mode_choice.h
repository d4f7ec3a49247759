/* --mode auto: which of the candidate streams of one input to keep.
 *
 * Each candidate is a complete stream of the same input in another mode. It is
 * decoded and compared with the input frame by frame (cli/metrics.h), and the
 * candidates are ranked by their rate at equal error: at the rates these codecs
 * work at, each halving of the error costs about one bit per coordinate (6 dB per
 * bit), so a stream of R bpvf at KG error e stands for R + 3 log2(e / e0) bpvf at
 * any common error e0. Targets bring the candidates' errors (--kg-error, --rmse)
 * or rates (--rate) close together, where this correction is small; with
 * --quality it weighs the modes' different trade-offs. */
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
} mode_candidate;

double mode_bpvf(uint64_t bytes, uint32_t vertices, uint32_t frames);

/* Decodes cand->path next to the frames `input` gives (opened afresh, at its first
 * frame) and sets cand->kg_error. Returns 0, or -1 with a message. */
int mode_candidate_measure(mode_candidate *cand, seq_reader *input, char *err, size_t errlen);

/* The rate at equal error that ranks the candidates (lower is better). */
double mode_score(const mode_candidate *cand);

/* The index of the usable candidate with the lowest score; on a tie the earlier
 * one (the caller lists the lowest-latency mode first). At least one must be usable. */
int mode_choose(const mode_candidate *cand, int n);

/* One line: the mode kept and what each candidate measured. */
void mode_choice_print(FILE *out, const mode_candidate *cand, int n, int pick);

#endif
