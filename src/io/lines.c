/* lines.c — bounded line reader. */
#include <errno.h>
#include <stdio.h>
#include <stdio_ext.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "lines.h"

void cm_lines_init(cm_lines *l, int fd)
{
    memset(l, 0, sizeof *l);
    l->fd = fd;
    l->head_hash = CM_FNV_START;
}

unsigned long long cm_fnv1a(unsigned long long h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) {
        h ^= b[i];
        h *= 1099511628211ULL;
    }
    return h;
}

void cm_lines_reset(cm_lines *l, int fd)
{
    cm_lines_init(l, fd);
}

size_t cm_lines_bom(const char *s, size_t n)
{
    return n >= 3 && memcmp(s, "\xef\xbb\xbf", 3) == 0 ? 3 : 0;
}

int cm_lines_fgets(FILE *fp, char *buf, size_t cap, size_t *len)
{
    size_t n = 0;
    int over = 0, ch;
    errno = 0;
    while ((ch = getc(fp)) != EOF && ch != '\n') {
        if (ch == '\0') {
            buf[n] = '\0';
            *len = n;
            return CM_LINE_NUL;
        }
        if (ch == '\r') { /* CRLF ends the line, a lone CR is a character */
            int next = getc(fp);
            if (next == '\n') {
                ch = next;
                break;
            }
            if (next != EOF)
                ungetc(next, fp);
        }
        if (n + 1 < cap)
            buf[n++] = (char)ch;
        else
            over = 1;
    }
    if (ch == EOF && ferror(fp)) {
        if (!errno)
            errno = EIO;
        return CM_LINE_ERROR;
    }
    buf[n] = '\0';
    *len = n;
    if (over)
        return CM_LINE_LONG;
    if (ch == EOF)
        return n > 0 ? CM_LINE_PARTIAL : CM_LINE_EOF;
    return CM_LINE_OK;
}

static int finish(cm_lines *l, size_t *len)
{
    l->lineno++;
    int over = l->overlong;
    size_t n = l->len;
    l->len = 0;
    l->overlong = 0;
    if (over)
        return CM_LINE_LONG;
    if (n > 0 && l->line[n - 1] == '\r')
        n--;
    l->line[n] = '\0';
    *len = n;
    return CM_LINE_OK;
}

int cm_lines_next(cm_lines *l, int follow, size_t *len)
{
    int reads = 0;
    for (;;) {
        while (l->beg < l->end) {
            char *s = l->buf + l->beg;
            size_t avail = l->end - l->beg;
            char *nl = memchr(s, '\n', avail);
            size_t take = nl ? (size_t)(nl - s) : avail;
            if (!l->overlong) {
                if (l->len + take > CM_LINE_MAX)
                    l->overlong = 1;
                else
                    memcpy(l->line + l->len, s, take);
                l->len += take;
            }
            l->beg += take + (nl ? 1 : 0);
            if (nl)
                return finish(l, len);
        }
        l->beg = l->end = 0;
        /* following, a line that does not end (a device, a binary file) is read a buffer a
         * call, the caller waiting and looking at its signals in between: never for ever */
        if (follow && l->overlong && reads > 0)
            return CM_LINE_EOF;
        reads++;
        ssize_t r = read(l->fd, l->buf, sizeof l->buf);
        if (r < 0) {
            if (errno == EINTR)
                continue;
            if (follow && (errno == EAGAIN || errno == EWOULDBLOCK))
                return CM_LINE_EOF; /* a pipe with nothing more for now */
            return CM_LINE_ERROR;
        }
        if (r == 0) {
            l->eof = 1;
            if (follow || (l->len == 0 && !l->overlong))
                return CM_LINE_EOF;
            /* an unterminated last line: report it once */
            int over = l->overlong;
            l->lineno++;
            *len = over ? 0 : l->len; /* the partial row, for a look at what it is */
            l->line[*len] = '\0';
            l->len = 0;
            l->overlong = 0;
            return over ? CM_LINE_LONG : CM_LINE_PARTIAL;
        }
        l->eof = 0;
        l->end = (size_t)r;
        if (l->head_len < CM_LINES_HEAD) {
            size_t n = CM_LINES_HEAD - l->head_len;
            if (n > (size_t)r)
                n = (size_t)r;
            l->head_hash = cm_fnv1a(l->head_hash, l->buf, n);
            l->head_len += n;
        }
    }
}

void cm_lines_cut_partial(FILE *f, off_t whole)
{
    int fd = fileno(f);
    struct stat st;
    __fpurge(f);
    if (fd < 0 || fstat(fd, &st) || !S_ISREG(st.st_mode) || st.st_size <= whole)
        return;
    off_t keep = whole;
    char buf[8192];
    for (off_t at = whole; at < st.st_size;) {
        size_t want = st.st_size - at < (off_t)sizeof buf ? (size_t)(st.st_size - at) : sizeof buf;
        ssize_t k = pread(fd, buf, want, at);
        if (k <= 0)
            break;
        for (ssize_t i = 0; i < k; i++)
            if (buf[i] == '\n')
                keep = at + i + 1;
        at += k;
    }
    if (ftruncate(fd, keep) == 0)
        lseek(fd, keep, SEEK_SET);
}
