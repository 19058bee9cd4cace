/* diag.c — the diagnostics sink. */
#include <gsl/gsl_errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <sysexits.h>

#include "diag.h"

static cm_diag_sink g_sink;
static void *g_ctx;
static long g_count;
static const char *g_program;

void cm_diag_set_program(const char *name)
{
    g_program = name;
}

void cm_diag_set_sink(cm_diag_sink sink, void *ctx)
{
    g_sink = sink;
    g_ctx = ctx;
}

long cm_diag_count(void)
{
    return g_count;
}

void cm_diag(const char *file, long line, const char *fmt, ...)
{
    char msg[1024];
    int n;
    if (line > 0)
        n = snprintf(msg, sizeof msg, "%s:%ld: ", file, line);
    else
        n = snprintf(msg, sizeof msg, "%s: ", file);
    if (n < 0 || (size_t)n >= sizeof msg)
        n = 0;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg + n, sizeof msg - (size_t)n, fmt, ap);
    va_end(ap);
    /* one line: no control characters from the input reach the terminal */
    for (char *c = msg; *c; c++)
        if ((unsigned char)*c < 0x20 || *c == 0x7f)
            *c = '?';
    g_count++;
    if (g_sink)
        g_sink(g_ctx, msg);
    else {
        if (g_program)
            fprintf(stderr, "%s: ", g_program);
        fputs(msg, stderr);
        fputc('\n', stderr);
        fflush(stderr);
    }
}

static void (*g_fatal_hook)(void);

void cm_diag_set_fatal_hook(void (*hook)(void))
{
    g_fatal_hook = hook;
}

void cm_diag_gsl_handler(const char *reason, const char *file, int line, int gsl_errno)
{
    (void)file;
    (void)line;
    if (gsl_errno != GSL_ENOMEM)
        return; /* returned to the caller, who checks it */
    if (g_fatal_hook)
        g_fatal_hook();
    fprintf(stderr, "%s%sout of memory (GSL: %s)\n", g_program ? g_program : "",
            g_program ? ": " : "", reason ? reason : "");
    exit(EX_SOFTWARE);
}

static long g_oom;

void cm_diag_oom_note(void)
{
    g_oom++;
}

long cm_diag_oom_count(void)
{
    return g_oom;
}
