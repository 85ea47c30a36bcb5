/* Minimal checking helpers shared by the C test programs. Each failed check prints the
 * expression, the values and the library's last error, and the program exits non-zero. */
#ifndef MAGPILE_CTEST_CHECK_H
#define MAGPILE_CTEST_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "magpile.h"

static int check_failures = 0;

static void check_report(const char *file, int line, const char *what) {
    char msg[512];
    magpile_last_error(msg, sizeof msg);
    fprintf(stderr, "%s:%d: check failed: %s (last error: %s)\n", file, line, what, msg);
    check_failures++;
}

/* A call that must succeed. */
#define OK(call)                                                                          \
    do {                                                                                  \
        magpile_status s_ = (call);                                                       \
        if (s_ != MAGPILE_OK) {                                                           \
            check_report(__FILE__, __LINE__, #call);                                      \
            fprintf(stderr, "  status %d (%s)\n", (int)s_, magpile_status_string(s_));    \
            exit(1);                                                                      \
        }                                                                                 \
    } while (0)

/* A call that must fail with a given status. */
#define FAILS_WITH(code, call)                                                            \
    do {                                                                                  \
        magpile_status s_ = (call);                                                       \
        if (s_ != (code)) {                                                               \
            check_report(__FILE__, __LINE__, #call " should return " #code);              \
            fprintf(stderr, "  got %d (%s)\n", (int)s_, magpile_status_string(s_));       \
        }                                                                                 \
    } while (0)

#define CHECK(cond)                                                                       \
    do {                                                                                  \
        if (!(cond)) check_report(__FILE__, __LINE__, #cond);                             \
    } while (0)

/* |got - want| <= tol, with the values printed on failure. */
#define CHECK_CLOSE(got, want, tol)                                                       \
    do {                                                                                  \
        double g_ = (got), w_ = (want), t_ = (tol);                                       \
        if (!(fabs(g_ - w_) <= t_)) {                                                     \
            check_report(__FILE__, __LINE__, #got " ~ " #want);                           \
            fprintf(stderr, "  got %.12g, want %.12g, tolerance %.3g\n", g_, w_, t_);     \
        }                                                                                 \
    } while (0)

static int check_done(const char *name) {
    if (check_failures) {
        fprintf(stderr, "%s: %d check(s) failed\n", name, check_failures);
        return 1;
    }
    printf("%s: all checks passed\n", name);
    return 0;
}

#endif
