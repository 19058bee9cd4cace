/* check.h — a minimal test harness: every check states its tolerance. */
#ifndef CM_CHECK_H
#define CM_CHECK_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int check_failed, check_passed;

#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (cond) {                                                                                \
            check_passed++;                                                                        \
        } else {                                                                                   \
            check_failed++;                                                                        \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);                                   \
            fprintf(stderr, __VA_ARGS__);                                                          \
            fputc('\n', stderr);                                                                   \
        }                                                                                          \
    } while (0)

/* |got - want| <= tol */
#define CHECK_NEAR(got, want, tol, what)                                                           \
    do {                                                                                           \
        double g_ = (got), w_ = (want), t_ = (tol);                                                \
        CHECK(fabs(g_ - w_) <= t_ && isfinite(g_), "%s: got %.12g, want %.12g +- %.3g", what, g_,  \
              w_, t_);                                                                             \
    } while (0)

static inline int check_summary(const char *name)
{
    printf("%s: %d passed, %d failed\n", name, check_passed, check_failed);
    return check_failed ? 1 : 0;
}

/* The engine file shipped in share/engines, read from the source tree. A test of the maths
 * library alone defines CHECK_MATHS_ONLY: it must link without the I/O library. */
#ifndef CHECK_MATHS_ONLY
#include "io/engine_ini.h"
static inline void check_load_engine(const char *name, cm_engine *e)
{
    char path[4096];
    const char *src = getenv("srcdir");
    snprintf(path, sizeof path, "%s/share/engines/%s.ini", src ? src : ".", name);
    if (cm_engine_load(path, e)) {
        fprintf(stderr, "cannot load %s\n", path);
        exit(99);
    }
}
#endif

#endif
