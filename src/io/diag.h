/* diag.h — one-line diagnostics "FILE:LINE: what is wrong" for every reader, sent to a sink
 * that the program chooses (standard error in batch mode, the message line in the console). */
#ifndef CM_DIAG_H
#define CM_DIAG_H

typedef void (*cm_diag_sink)(void *ctx, const char *msg);

/* Route messages to sink (NULL: standard error). */
void cm_diag_set_sink(cm_diag_sink sink, void *ctx);
/* On standard error, prefix each message with "name: " (the program's; NULL: none). */
void cm_diag_set_program(const char *name);
/* "file:line: message"; line <= 0 leaves the line out. */
void cm_diag(const char *file, long line, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Messages sent so far. */
long cm_diag_count(void);

/* A GSL error handler (gsl_set_error_handler) for a program: GSL's own allocations cannot
 * fail quietly (some of its routines use what they could not allocate), so GSL_ENOMEM ends
 * the program with "NAME: out of memory (GSL: reason)" on standard error and status 70
 * (EX_SOFTWARE), after the hook set by cm_diag_set_fatal_hook (the console gives the
 * terminal back). Every other GSL status is left to its caller, as with the handler off. */
void cm_diag_gsl_handler(const char *reason, const char *file, int line, int gsl_errno);
void cm_diag_set_fatal_hook(void (*hook)(void));
/* Allocations that failed so far: counted by a program that wraps malloc (crankmon's
 * link), so that a run sees memory run out wherever a step worked round it or said it
 * its own way. */
void cm_diag_oom_note(void);
long cm_diag_oom_count(void);

#endif
