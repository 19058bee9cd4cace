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

#endif
