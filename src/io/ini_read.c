/* ini_read.c — a line reader for libinih that refuses lines over its buffer, and files that
 * are not text. */
#include <errno.h>
#include <string.h>

#include "diag.h"
#include "ini_read.h"
#include "lines.h"

static char *reader(char *str, int num, void *stream)
{
    cm_ini *r = stream;
    size_t len;
    int rc = cm_lines_fgets(r->fp, str, (size_t)num, &len);
    if (rc == CM_LINE_EOF)
        return NULL;
    r->line++;
    if (rc == CM_LINE_ERROR) {
        cm_diag(r->path, r->line, "read error: %s", strerror(errno));
        r->refused++;
        return NULL;
    }
    if (rc == CM_LINE_NUL) { /* a binary file, or an endless one as /dev/zero: read no more */
        cm_diag(r->path, r->line, "binary data (NUL byte) in a text file");
        r->refused++;
        return NULL;
    }
    if (rc == CM_LINE_LONG) {
        cm_diag(r->path, r->line, "line too long (more than %d characters)", num - 1);
        r->refused++;
        str[0] = '\0'; /* libinih sees an empty line */
    }
    if (r->on_line) /* libinih skips a byte-order mark itself */
        r->on_line(r->ctx, str + (r->line == 1 ? cm_lines_bom(str, len) : 0));
    return str;
}

int cm_ini_parse(cm_ini *r, ini_handler handler, void *user)
{
    r->line = 0;
    r->refused = 0;
    int rc = ini_parse_stream(reader, r, handler, user);
    if (r->refused)
        return -1;
    if (rc < 0) {
        cm_diag(r->path, 0, "out of memory reading it");
        return -1;
    }
    return rc;
}
