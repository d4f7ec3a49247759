/* Replays every committed fuzz corpus file (fuzz/corpus/TARGET/FILE) through its
 * harness, built here without a fuzzing engine, under the sanitizers of make check:
 * the seeds from real encodes and every input the fuzzers found worth keeping
 * (crashes that were fixed among them) must pass the harnesses' invariants. A
 * failed invariant aborts. Run from the repository root. */
#define FUZZ_REPLAY 1
#include <dirent.h>
#include "testutil.h"
#include "../fuzz/fuzz_decode.c"
#include "../fuzz/fuzz_pieces.c"
#include "../fuzz/fuzz_resilient.c"
#include "../fuzz/fuzz_seek.c"
#include "../fuzz/fuzz_roundtrip.c"
#include "../fuzz/fuzz_conn.c"
#include "../fuzz/fuzz_header.c"
#include "../fuzz/fuzz_alloc.c"
#include "../fuzz/fuzz_obj.c"
#include "../fuzz/fuzz_pc2.c"
#include "../fuzz/fuzz_gltf.c"

typedef int (*entry_fn)(const uint8_t *, size_t);

static unsigned char *slurp(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *p = NULL;
    long n;
    if (!f) return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
        p = (unsigned char *)malloc((size_t)n + 1);
        if (p && fread(p, 1, (size_t)n, f) != (size_t)n) { free(p); p = NULL; }
        *size = (size_t)n;
    }
    fclose(f);
    return p;
}

static unsigned replay(const char *target, entry_fn fn)
{
    char path[1024];
    DIR *dir;
    struct dirent *de;
    unsigned n = 0;
    snprintf(path, sizeof(path), "fuzz/corpus/%s", target);
    dir = opendir(path);
    CHECK_MSG(dir != NULL, "no corpus %s", path);
    if (!dir) return 0;
    while ((de = readdir(dir)) != NULL) {
        size_t size = 0;
        unsigned char *data;
        if (de->d_name[0] == '.') continue;
        snprintf(path, sizeof(path), "fuzz/corpus/%s/%s", target, de->d_name);
        data = slurp(path, &size);
        CHECK_MSG(data != NULL, "cannot read %s", path);
        if (!data) continue;
        fn(data, size);   /* aborts on a broken invariant */
        free(data);
        n++;
    }
    closedir(dir);
    return n;
}

int main(void)
{
    static const struct { const char *name; entry_fn fn; } targets[] = {
        { "decode", fuzz_entry_decode }, { "pieces", fuzz_entry_pieces },
        { "resilient", fuzz_entry_resilient }, { "seek", fuzz_entry_seek },
        { "roundtrip", fuzz_entry_roundtrip }, { "conn", fuzz_entry_conn },
        { "header", fuzz_entry_header }, { "alloc", fuzz_entry_alloc },
        { "obj", fuzz_entry_obj }, { "pc2", fuzz_entry_pc2 }, { "gltf", fuzz_entry_gltf },
    };
    unsigned i;
    for (i = 0; i < sizeof(targets) / sizeof(targets[0]); i++) {
        unsigned n = replay(targets[i].name, targets[i].fn);
        CHECK_MSG(n > 0, "corpus %s is empty", targets[i].name);
        fprintf(stderr, "  fuzz replay %-9s %u inputs\n", targets[i].name, n);
    }
    TEST_MAIN_END("test_fuzz_replay");
}
