/* failmalloc.c — a shared object for LD_PRELOAD (tests/oom.sh) whose malloc, calloc and
 * realloc fail (NULL, errno ENOMEM) as the environment says, to see what crankmon does when
 * memory runs out; ulimit -v cannot, since it fails in the dynamic loader first.
 *
 *   CM_FAILMALLOC_AFTER=N    every call after the first N fails (counted from the start
 *                            of the process, the loader's own included)
 *   CM_FAILMALLOC_ABOVE=B    every request of more than B bytes fails
 *   CM_FAILMALLOC_REPORT=1   at exit, "failmalloc: C calls, F failed" on standard error
 *
 * Without them it counts and fails nothing. glibc only (__libc_malloc and its kin); not
 * for a sanitizer or valgrind build, which bring their own allocator. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t k, size_t n);
extern void *__libc_realloc(void *p, size_t n);

/* the prototypes of what is replaced, for -Wmissing-prototypes */
void *malloc(size_t n);
void *calloc(size_t k, size_t n);
void *realloc(void *p, size_t n);

static int g_init;
static unsigned long g_after = (unsigned long)-1, g_calls, g_failed;
static size_t g_above = (size_t)-1;

/* the numbers read by hand: getenv and strtoul allocate nothing, but this is plainer */
static unsigned long number(const char *s)
{
    unsigned long v = 0;
    while (s && *s >= '0' && *s <= '9')
        v = v * 10 + (unsigned long)(*s++ - '0');
    return v;
}

static void report(void)
{
    char buf[96];
    int n = snprintf(buf, sizeof buf, "failmalloc: %lu calls, %lu failed\n", g_calls, g_failed);
    if (n > 0 && write(2, buf, (size_t)n) < 0)
        return;
}

/* 1 when this request is to fail */
static int fail(size_t n)
{
    if (!g_init) {
        g_init = 1;
        const char *a = getenv("CM_FAILMALLOC_AFTER"), *b = getenv("CM_FAILMALLOC_ABOVE");
        if (a && *a)
            g_after = number(a);
        if (b && *b)
            g_above = (size_t)number(b);
        const char *r = getenv("CM_FAILMALLOC_REPORT");
        if (r && *r == '1')
            atexit(report);
    }
    g_calls++;
    if (g_calls > g_after || n > g_above) {
        g_failed++;
        errno = ENOMEM;
        return 1;
    }
    return 0;
}

void *malloc(size_t n)
{
    return fail(n) ? NULL : __libc_malloc(n);
}

void *calloc(size_t k, size_t n)
{
    return fail(k && n > (size_t)-1 / k ? (size_t)-1 : k * n) ? NULL : __libc_calloc(k, n);
}

void *realloc(void *p, size_t n)
{
    return fail(n) ? NULL : __libc_realloc(p, n);
}
