/* Minimal test harness shared by the unit tests: CHECK records a failure with its
 * location and goes on, so one run reports every broken assertion; TEST_MAIN_END
 * prints the totals and sets the exit status. */
#ifndef MESHLIFT_TESTUTIL_H
#define MESHLIFT_TESTUTIL_H

#include <stdio.h>
#include <stdint.h>

static int test_failures;
static int test_checks;

#define CHECK(cond) do { \
    test_checks++; \
    if (!(cond)) { test_failures++; \
        fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); } \
} while (0)

#define CHECK_MSG(cond, ...) do { \
    test_checks++; \
    if (!(cond)) { test_failures++; \
        fprintf(stderr, "%s:%d: check failed: %s: ", __FILE__, __LINE__, #cond); \
        fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); } \
} while (0)

#define TEST_MAIN_END(name) do { (void)test_rng_next; \
    fprintf(stderr, "%s: %d checks, %d failed\n", name, test_checks, test_failures); \
    return test_failures ? 1 : 0; \
} while (0)

/* Deterministic generator for test data (xorshift64*), no global state. */
static uint64_t test_rng_next(uint64_t *s) {
    uint64_t x = *s;
    x ^= x >> 12; x ^= x << 25; x ^= x >> 27;
    *s = x;
    return x * 2685821657736338717ull;
}

#endif
