#include "mode_choice.h"

#include <math.h>
#include <stdlib.h>

#include "cli_common.h"
#include "metrics.h"
#include "mlf_source.h"

double mode_bpvf(uint64_t bytes, uint32_t vertices, uint32_t frames)
{
    return vertices && frames ? 8.0 * (double)bytes / ((double)vertices * (double)frames) : 0.0;
}

int mode_candidate_measure(mode_candidate *cand, seq_reader *input, int reorder, int triangle_list, char *err,
                           size_t errlen)
{
    mlf_source *src = NULL;
    metrics m;
    metrics_result r;
    float *a = NULL, *b = NULL, *c = NULL;
    uint32_t *order = NULL;
    const uint32_t V = seq_reader_vertex_count(input);
    uint32_t frames = 0;
    int got_a, got_b, result = -1;
    if (mlf_source_open(cand->path, NULL, NULL, &src, err, errlen) != 0) return -1;
    if (mlf_source_info(src)->vertex_count != V) {
        cli_set_error(err, errlen, "%s: the %s stream has %lu vertices, the input %lu", cand->path,
                      cand->mode_name, (unsigned long)mlf_source_info(src)->vertex_count, (unsigned long)V);
        goto done;
    }
    a = malloc(3 * sizeof(float) * (size_t)V);
    b = malloc(3 * sizeof(float) * (size_t)V);
    if (!a || !b) {
        cli_set_error(err, errlen, "%s: out of memory", cand->path);
        goto done;
    }
    if (reorder == ML_REORDER_ALL) {
        /* the decoded vertex order[v] is input vertex v (ML_REORDER_TRIANGLES keeps
         * the vertices as given) */
        char why[CLI_ERR_SIZE];
        if (!(order = seq_reader_coder_order(input, triangle_list, why, sizeof why))) {
            cli_set_error(err, errlen, "%s: the input: %s", cand->path, why);
            goto done;
        }
        if (!(c = malloc(3 * sizeof(float) * (size_t)V))) {
            cli_set_error(err, errlen, "%s: out of memory", cand->path);
            goto done;
        }
    }
    metrics_init(&m, V);
    for (;;) {
        got_a = seq_reader_next(input, a, err, errlen);
        if (got_a < 0) goto done;
        got_b = mlf_source_next(src, b, err, errlen);
        if (got_b < 0) goto done;
        if (got_a != got_b) {
            cli_set_error(err, errlen, "%s: the %s stream ends %s the input (frame %lu)", cand->path,
                          cand->mode_name, got_a ? "before" : "after", (unsigned long)frames);
            goto done;
        }
        if (!got_a) break;
        if (order) seq_frame_to_input_order(order, V, b, c);
        metrics_add_frame(&m, a, order ? c : b);
        frames++;
    }
    metrics_get(&m, &r);
    cand->kg_error = r.kg_error_percent;
    cand->rmse_over_diag = r.rmse_over_diag;
    result = 0;
done:
    mlf_source_close(src);
    free(a);
    free(b);
    free(c);
    free(order);
    return result;
}

double mode_score(const mode_candidate *cand)
{
    /* a lossless candidate (error 0) gets the score of a tiny error, not -inf,
     * so that two of them still compare by rate */
    const double e = cand->kg_error > 1e-9 ? cand->kg_error : 1e-9;
    return mode_bpvf(cand->bytes, cand->vertices, cand->frames) + 3.0 * log2(e);
}

/* How far a candidate is from meeting the target, as a ratio (<= 1: it meets it). */
static double target_ratio(const mode_candidate *c, const mode_target *t)
{
    switch (t ? t->kind : MODE_TARGET_NONE) {
    case MODE_TARGET_RATE: return mode_bpvf(c->bytes, c->vertices, c->frames) / (1.02 * t->value);
    case MODE_TARGET_KG: return c->kg_error / (1.05 * t->value);
    case MODE_TARGET_RMSE: return c->rmse_over_diag / (1.05 * t->value);
    default: return 0.0;
    }
}

int mode_choose(const mode_candidate *cand, int n, const mode_target *target)
{
    int i, pick = -1, any_meets = 0;
    for (i = 0; i < n; i++)
        if (cand[i].usable && target_ratio(&cand[i], target) <= 1.0) any_meets = 1;
    for (i = 0; i < n; i++) {
        if (!cand[i].usable) continue;
        if (any_meets) {
            if (target_ratio(&cand[i], target) > 1.0) continue;
            if (pick < 0 || mode_score(&cand[i]) < mode_score(&cand[pick])) pick = i;
        } else if (pick < 0 || target_ratio(&cand[i], target) < target_ratio(&cand[pick], target)) {
            pick = i;
        }
    }
    return pick;
}

void mode_choice_print(FILE *out, const mode_candidate *cand, int n, int pick)
{
    int i;
    fprintf(out, "mode auto: kept %s", cand[pick].mode_name);
    for (i = 0; i < n; i++) {
        if (!cand[i].usable) continue;
        fprintf(out, "%s%s %.4f bpvf at KG %.4f%%", i == 0 ? " (" : "; ", cand[i].mode_name,
                mode_bpvf(cand[i].bytes, cand[i].vertices, cand[i].frames), cand[i].kg_error);
    }
    fprintf(out, ")\n");
}
