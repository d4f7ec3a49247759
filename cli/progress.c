/* Terminal progress display (see progress.h). */
#include "progress.h"

#include <stdio.h>
#include <unistd.h>

static double seconds_between(const struct timespec *a, const struct timespec *b)
{
    return (double)(b->tv_sec - a->tv_sec) + (double)(b->tv_nsec - a->tv_nsec) * 1e-9;
}

void progress_begin(progress *p, const char *label)
{
    p->enabled = isatty(STDERR_FILENO) && clock_gettime(CLOCK_MONOTONIC, &p->start) == 0;
    p->shown = 0;
    p->label = label;
    p->last = p->start;
}

void progress_update(progress *p, uint32_t done, uint32_t total)
{
    struct timespec now;
    if (!p->enabled || clock_gettime(CLOCK_MONOTONIC, &now) != 0)
        return;
    if (seconds_between(&p->start, &now) < 1.0 || (p->shown && seconds_between(&p->last, &now) < 0.2))
        return;
    p->last = now;
    p->shown = 1;
    if (total > 0)
        fprintf(stderr, "\r%s: %lu/%lu frames", p->label, (unsigned long)done, (unsigned long)total);
    else
        fprintf(stderr, "\r%s: %lu frames", p->label, (unsigned long)done);
    fflush(stderr);
}

void progress_end(progress *p)
{
    if (p->shown) {
        /* Overwrite the line with blanks so later messages start clean. */
        fprintf(stderr, "\r%60s\r", "");
        fflush(stderr);
    }
    p->shown = 0;
}
