/* A small unit-test harness: CHECK records a failure and goes on, TEST_MAIN runs the
 * listed tests and prints "N passed, N failed" so the runner's summary is readable. */
#ifndef FC_TEST_HARNESS_H
#define FC_TEST_HARNESS_H

#include <math.h>
#include <stdio.h>

static int harness_failures;
static int harness_checks;

#define CHECK(cond)                                                              \
    do {                                                                         \
        harness_checks++;                                                        \
        if (!(cond)) {                                                           \
            harness_failures++;                                                  \
            printf("%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);      \
        }                                                                        \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                    \
    do {                                                                         \
        double harness_a = (double)(a), harness_b = (double)(b);                 \
        harness_checks++;                                                        \
        if (!(fabs(harness_a - harness_b) <= (double)(tol))) {                   \
            harness_failures++;                                                  \
            printf("%s:%d: %s = %.9g, expected %s = %.9g (tol %g)\n", __FILE__,  \
                   __LINE__, #a, harness_a, #b, harness_b, (double)(tol));       \
        }                                                                        \
    } while (0)

typedef void (*harness_test_fn)(void);

static inline int harness_run(const char *suite, const harness_test_fn *tests,
                              const char *const *names, int count) {
    int passed = 0, failed = 0;
    for (int i = 0; i < count; i++) {
        int before = harness_failures;
        tests[i]();
        if (harness_failures == before) {
            passed++;
        } else {
            failed++;
            printf("FAIL %s.%s\n", suite, names[i]);
        }
    }
    printf("%s: %d passed, %d failed\n", suite, passed, failed);
    return failed == 0 ? 0 : 1;
}

#define TEST_MAIN(suite, ...)                                                    \
    int main(void) {                                                             \
        const harness_test_fn tests[] = {__VA_ARGS__};                           \
        static const char names_str[] = #__VA_ARGS__;                            \
        const char *names[sizeof(tests) / sizeof(tests[0])];                     \
        static char buf[sizeof(names_str)];                                      \
        int n = 0;                                                               \
        unsigned k = 0;                                                          \
        for (unsigned j = 0; j < sizeof(names_str); j++) {                       \
            char c = names_str[j];                                               \
            if (c == ' ') continue;                                              \
            if (c == ',' || c == '\0') {                                         \
                buf[k++] = '\0';                                                 \
                continue;                                                        \
            }                                                                    \
            if (k == 0 || buf[k - 1] == '\0') names[n++] = &buf[k];              \
            buf[k++] = c;                                                        \
        }                                                                        \
        return harness_run(suite, tests, names, n);                              \
    }

#endif
