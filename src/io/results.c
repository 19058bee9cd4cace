/* results.c — the result writers. One table of columns serves both formats. */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "diag.h"
#include "results.h"

enum { T_DBL, T_LONG, T_EST, T_FLAG };

struct col {
    const char *name;
    size_t off;
    int type;
    int prec; /* digits after the point */
};

#define C(m) offsetof(cm_result, m)
static const struct col cols[] = {
    {"cycle", C(cycle), T_LONG, 0},
    {"rpm", C(rpm), T_DBL, 2},
    {"estimator", C(estimator), T_EST, 0},
    {"JE_kgm2", C(je), T_DBL, 4},
    {"Th_Nm", C(th), T_DBL, 1},
    {"gamma_deg", C(gamma_deg), T_DBL, 1},
    {"JE_mean_kgm2", C(je_mean), T_DBL, 4},
    {"JE_std_kgm2", C(je_std), T_DBL, 4},
    {"dw_rms", C(dw_rms), T_DBL, 5},
    {"dw_rsr", C(dw_rsr), T_DBL, 2},
    {"dw0_rms", C(dw0_rms), T_DBL, 5},
    {"dw0_rsr", C(dw0_rsr), T_DBL, 2},
    {"load_Nm", C(load_Nm), T_DBL, 1},
    {"ident_flag", C(ident_flag), T_FLAG, 0},
};
#define NCOLS (sizeof cols / sizeof cols[0])

struct cm_out {
    FILE *fp;
    char path[1024];
    int format, is_stdout, failed;
};

static int check(cm_out *o, int rc)
{
    if (rc < 0 && !o->failed) {
        cm_diag(o->path, 0, "write error: %s", strerror(errno));
        o->failed = 1;
    }
    return o->failed ? -1 : 0;
}

cm_out *cm_out_open(const char *path, int format)
{
    cm_out *o = calloc(1, sizeof *o);
    if (!o)
        return NULL;
    o->format = format;
    snprintf(o->path, sizeof o->path, "%s", strcmp(path, "-") == 0 ? "(standard output)" : path);
    if (strcmp(path, "-") == 0) {
        o->fp = stdout;
        o->is_stdout = 1;
    } else if (!(o->fp = fopen(path, "w"))) {
        cm_diag(path, 0, "cannot write results: %s", strerror(errno));
        free(o);
        return NULL;
    }
    if (format == CM_FMT_CSV) {
        int rc = 0;
        for (size_t i = 0; i < NCOLS && rc >= 0; i++)
            rc = fprintf(o->fp, "%s%s", i ? "," : "", cols[i].name);
        if (rc >= 0)
            rc = fputc('\n', o->fp) == EOF ? -1 : 0;
        if (rc >= 0)
            rc = fflush(o->fp) == EOF ? -1 : 0;
        check(o, rc);
    }
    return o;
}

int cm_out_row(cm_out *o, const cm_result *r)
{
    if (o->failed)
        return -1;
    int rc = 0;
    int json = o->format == CM_FMT_JSON;
    if (json)
        rc = fputc('{', o->fp) == EOF ? -1 : 0;
    for (size_t i = 0; i < NCOLS && rc >= 0; i++) {
        const struct col *c = &cols[i];
        const char *sep = i ? "," : "";
        if (json)
            rc = fprintf(o->fp, "%s\"%s\":", sep, c->name);
        else
            rc = fprintf(o->fp, "%s", sep);
        if (rc < 0)
            break;
        const char *p = (const char *)r + c->off;
        if (c->type == T_LONG) {
            rc = fprintf(o->fp, "%ld", *(const long *)p);
        } else if (c->type == T_EST || c->type == T_FLAG) {
            int v = *(const int *)p;
            if (v >= 0 && c->type == T_EST)
                rc = fprintf(o->fp, json ? "\"%s\"" : "%s", cm_est_name(v));
            else if (v >= 0)
                rc = fprintf(o->fp, "%d", v);
            else if (json)
                rc = fputs("null", o->fp);
        } else {
            double v = *(const double *)p;
            if (isfinite(v))
                rc = fprintf(o->fp, "%.*f", c->prec, v);
            else if (json)
                rc = fputs("null", o->fp);
        }
    }
    if (rc >= 0)
        rc = fputs(json ? "}\n" : "\n", o->fp);
    if (rc >= 0)
        rc = fflush(o->fp) == EOF ? -1 : 0;
    return check(o, rc);
}

int cm_out_close(cm_out *o)
{
    if (!o)
        return 0;
    int rc = o->failed ? -1 : 0;
    if (!o->failed && fflush(o->fp) == EOF)
        rc = check(o, -1);
    if (!o->is_stdout && fclose(o->fp) == EOF && rc == 0)
        rc = check(o, -1);
    free(o);
    return rc;
}
