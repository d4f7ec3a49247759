/* Fuzz target: the command line's PC2 point cache reader (cli/pc2.c).
 *
 * Input: the file. Invariants: opening returns 0 or -1, an error names the file; an
 * accepted file's header says what its size holds (32 + 12 x points x samples
 * bytes); reading gives at most the header's samples, each of finite coordinates,
 * then 0 for good, or -1 naming the file; the reader allocates a sample buffer only
 * once a sample is read (a header of 2^24 points and no samples allocates
 * nothing: the fuzzer's malloc limit would report it). */
#include "fuzz_common.h"
#include <math.h>
#include <unistd.h>
#include "pc2.h"

FUZZ_ENTRY(pc2)
{
    char path[128], err[512];
    pc2_reader *r = NULL;
    FILE *f;
    snprintf(path, sizeof(path), "/tmp/meshlift-fuzz-pc2-%ld.pc2", (long)getpid());
    f = fopen(path, "wb");
    FUZZ_CHECK(f != NULL);
    FUZZ_CHECK(size == 0 || fwrite(data, 1, size, f) == size);
    FUZZ_CHECK(fclose(f) == 0);
    err[0] = '\0';
    if (pc2_reader_open(path, &r, err, sizeof(err)) != 0) {
        FUZZ_CHECK(strncmp(err, path, strlen(path)) == 0 && err[strlen(path)] == ':');
    } else {
        const uint32_t V = pc2_reader_point_count(r), T = pc2_reader_sample_count(r);
        uint32_t got = 0, i;
        float *xyz;
        int status;
        FUZZ_CHECK(V >= 1 && (uint64_t)size == PC2_HEADER_SIZE + 12u * (uint64_t)V * T);
        /* (no samples: a buffer of one point; the reader must not write to it) */
        xyz = (float *)malloc(T ? 12u * (size_t)V : 12u);
        FUZZ_CHECK(xyz != NULL);
        while ((status = pc2_reader_next(r, xyz, err, sizeof(err))) == 1) {
            for (i = 0; i < 3 * V; i++) FUZZ_CHECK(isfinite(xyz[i]));
            got++;
            FUZZ_CHECK(got <= T);
        }
        FUZZ_CHECK(status == 0 ? got == T : status == -1);
        if (status == -1) FUZZ_CHECK(strncmp(err, path, strlen(path)) == 0);
        free(xyz);
        pc2_reader_close(r);
    }
    remove(path);
    return 0;
}
