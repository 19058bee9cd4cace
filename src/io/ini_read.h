/* ini_read.h — every INI file crankmon reads (engine, baseline, calibration, wheel) goes
 * through libinih by this one reader. libinih cuts a line at its buffer (INI_MAX_LINE, 200
 * bytes in Debian's build) and parses the tail as a line of its own, so a long comment
 * could set a key; this reader refuses any line that does not fit, and counts the lines for
 * "FILE:LINE:" messages (libinih does not pass line numbers to handlers in that build). */
#ifndef CM_INI_READ_H
#define CM_INI_READ_H

#include <stdio.h>

#include <ini.h>

typedef struct cm_ini {
    const char *path;
    FILE *fp;
    long line;   /* number of the line last handed to libinih */
    int refused; /* lines refused: too long, not text, a read error */
    /* called with every line before libinih sees it (may be NULL) */
    void (*on_line)(void *ctx, const char *line);
    void *ctx;
} cm_ini;

/* Parse the open file r->fp with handler(user, ...). 0 when every line was read; a line
 * number > 0 for the first line libinih could not parse (not reported here); -1 when a line
 * was too long (each reported "FILE:LINE: line too long"), at a NUL byte (the file is not
 * text, and is read no further) or on a read error (reported). */
int cm_ini_parse(cm_ini *r, ini_handler handler, void *user);

#endif
