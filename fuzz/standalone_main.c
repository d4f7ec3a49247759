/* A main for the harnesses without libFuzzer: runs LLVMFuzzerTestOneInput on each
 * file named on the command line, or on standard input when none is. Link one
 * harness with it for AFL++ (afl-clang-fast fuzz/fuzz_decode.c fuzz/standalone_main.c
 * ..., then afl-fuzz -i fuzz/corpus/decode -o out -- ./a.out), or to replay a crash
 * under a debugger. */
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_stream(FILE *f)
{
    size_t n = 0, cap = 1 << 16;
    uint8_t *buf = (uint8_t *)malloc(cap);
    size_t got;
    if (!buf) return 1;
    while ((got = fread(buf + n, 1, cap - n, f)) > 0) {
        n += got;
        if (n == cap) {
            uint8_t *p = (uint8_t *)realloc(buf, cap * 2);
            if (!p) { free(buf); return 1; }
            buf = p;
            cap *= 2;
        }
    }
    LLVMFuzzerTestOneInput(buf, n);
    free(buf);
    return 0;
}

int main(int argc, char **argv)
{
    int i;
    if (argc < 2) return run_stream(stdin);
    for (i = 1; i < argc; i++) {
        FILE *f = fopen(argv[i], "rb");
        if (!f) { perror(argv[i]); return 1; }
        if (run_stream(f)) { fclose(f); return 1; }
        fclose(f);
    }
    return 0;
}
