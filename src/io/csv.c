/* csv.c — field splitting and number parsing for the recording readers. */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "csv.h"

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t'))
        s[--n] = '\0';
    return s;
}

int cm_csv_split(char *line, char **f, int maxf)
{
    int n = 0;
    char *s = line;
    for (;;) {
        char *c = strchr(s, ',');
        if (c)
            *c = '\0';
        if (n == maxf)
            return -1;
        f[n++] = trim(s);
        if (!c)
            return n;
        s = c + 1;
    }
}

int cm_parse_double(const char *s, double *v)
{
    if (!*s)
        return -1;
    char *end;
    errno = 0;
    double d = strtod(s, &end);
    if (*end || errno == ERANGE || !isfinite(d))
        return -1;
    *v = d;
    return 0;
}

int cm_parse_long(const char *s, long lo, long hi, long *v)
{
    if (!*s)
        return -1;
    char *end;
    errno = 0;
    long d = strtol(s, &end, 10);
    if (*end || errno == ERANGE || d < lo || d > hi)
        return -1;
    *v = d;
    return 0;
}
