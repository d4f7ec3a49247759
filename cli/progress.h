/* "frames done" progress on stderr, for long runs only: nothing unless stderr is a
 * terminal (so logs and pipes stay clean), nothing during the first second, and at
 * most a few updates per second. */
#ifndef PROGRESS_H
#define PROGRESS_H

#include <stdint.h>
#include <time.h>

typedef struct progress {
    int enabled;
    int shown;
    const char *label;
    struct timespec start, last;
} progress;

void progress_begin(progress *p, const char *label);

/* total 0 = unknown. */
void progress_update(progress *p, uint32_t done, uint32_t total);

/* Clears the progress line if one was shown. */
void progress_end(progress *p);

#endif
