/* lines.h — a line reader over a file descriptor with a bounded line length, for files that
 * may be huge, binary, CRLF, cut mid-row, or still being written (follow mode).
 * A line longer than the limit is reported as too long and skipped whole, never stored. */
#ifndef CM_LINES_H
#define CM_LINES_H

#include <stddef.h>
#include <stdio.h>
#include <sys/types.h>

#define CM_LINE_MAX 4096

typedef struct cm_lines {
    int fd;
    long lineno; /* number of the line last returned (1-based) */
    char buf[65536];
    size_t beg, end; /* unread bytes buf[beg..end) */
    char line[CM_LINE_MAX + 1];
    size_t len;   /* bytes of the line being assembled */
    int overlong; /* the line being assembled passed CM_LINE_MAX */
    int eof;      /* the last read() returned 0: end of a pipe, or of the file for now */
    /* a checksum (FNV-1a) of the first head_len bytes read, to tell a file rewritten from
     * its start from one that only grew */
    size_t head_len;
    unsigned long long head_hash;
} cm_lines;

#define CM_LINES_HEAD 65536
/* FNV-1a of n bytes, continuing from h (start with CM_FNV_START). */
#define CM_FNV_START 1469598103934665603ULL
unsigned long long cm_fnv1a(unsigned long long h, const void *p, size_t n);

enum {
    CM_LINE_OK = 1,      /* a whole line in l->line (no end-of-line, no CR), length *len */
    CM_LINE_EOF = 0,     /* end of data; a partial last line is left pending */
    CM_LINE_LONG = 2,    /* a line over CM_LINE_MAX was skipped */
    CM_LINE_PARTIAL = 3, /* at end of file: a last line without end of line (a cut row),
                            its bytes in l->line, length *len */
    CM_LINE_NUL = 4,     /* cm_lines_fgets: a NUL byte, which no text file holds */
    CM_LINE_ERROR = -1   /* read error (errno) */
};

void cm_lines_init(cm_lines *l, int fd);
/* Next line. With follow != 0, a partial last line is kept for when more data comes and
 * CM_LINE_EOF is returned; otherwise it is returned once as CM_LINE_PARTIAL. Following, a
 * line over CM_LINE_MAX is also CM_LINE_EOF after each buffer read of it, so that a call
 * ends even on a file that never ends its line (the skipping goes on at the next call). */
int cm_lines_next(cm_lines *l, int follow, size_t *len);
/* Forget buffered data (the file was replaced or truncated); line numbers restart. */
void cm_lines_reset(cm_lines *l, int fd);

/* The length of a UTF-8 byte-order mark at the start of s (n bytes): 3, or 0 without one.
 * An editor on Windows may begin a text file with one; it is no part of the first line. */
size_t cm_lines_bom(const char *s, size_t n);

/* One line of a small text file (a command file, an INI file) read from fp into buf (cap
 * bytes, at least 2): its bytes without the end of line (LF or CRLF), NUL-terminated, the
 * length in *len. CM_LINE_OK; CM_LINE_PARTIAL for a last line without an end of line (its
 * bytes in buf); CM_LINE_EOF at the end with nothing read; CM_LINE_LONG for a line of more
 * than cap - 1 bytes, read to its end and dropped; CM_LINE_NUL at a NUL byte, the rest of
 * the line left unread (the file is not text: stop reading it); CM_LINE_ERROR on a read
 * error, a directory's for one (errno). */
int cm_lines_fgets(FILE *fp, char *buf, size_t cap, size_t *len);

/* After a write to f failed (a full disk, a file size limit), part of a line may end the
 * file: drop what stdio still holds for f and, when it is a regular file, cut it back to the
 * end of its last whole line after offset whole (the end of what was last flushed whole), so
 * that a reader never takes a cut row for a row. */
void cm_lines_cut_partial(FILE *f, off_t whole);

#endif
