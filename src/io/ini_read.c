/* ini_read.c — a line reader for libinih that refuses lines over its buffer. */
#include <errno.h>
#include <string.h>

#include "diag.h"
#include "ini_read.h"

/* Skip the rest of an over-long line. */
static void skip_line(FILE *fp)
{
    int ch;
    while ((ch = getc(fp)) != EOF && ch != '\n')
        ;
}

static char *reader(char *str, int num, void *stream)
{
    cm_ini *r = stream;
    char *s = fgets(str, num, r->fp);
    if (!s)
        return NULL;
    r->line++;
    size_t n = strlen(s);
    if (n > 0 && s[n - 1] != '\n' && !feof(r->fp)) {
        /* the buffer is full: fine if the line ends right here (LF or CRLF), else too long */
        int ch = getc(r->fp);
        if (ch == '\r') {
            int ch2 = getc(r->fp);
            if (ch2 != '\n' && ch2 != EOF)
                ungetc(ch2, r->fp), ch = 'x';
        }
        if (ch != '\n' && ch != '\r' && ch != EOF) {
            skip_line(r->fp);
            cm_diag(r->path, r->line, "line too long (more than %d characters)", num - 1);
            r->too_long++;
            str[0] = '\0'; /* libinih sees an empty line */
        }
    }
    if (r->on_line)
        r->on_line(r->ctx, str);
    return str;
}

int cm_ini_parse(cm_ini *r, ini_handler handler, void *user)
{
    r->line = 0;
    r->too_long = 0;
    errno = 0;
    int rc = ini_parse_stream(reader, r, handler, user);
    if (ferror(r->fp)) {
        cm_diag(r->path, r->line, "read error: %s", errno ? strerror(errno) : "unknown");
        return -1;
    }
    if (r->too_long)
        return -1;
    if (rc < 0) {
        cm_diag(r->path, 0, "out of memory reading it");
        return -1;
    }
    return rc;
}
