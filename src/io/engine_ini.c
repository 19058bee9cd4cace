/* engine_ini.c — engine-file reader: libinih does the INI syntax, this file the meaning.
 * The lines reach libinih through cm_ini_parse (ini_read.c), which counts them and refuses
 * those too long for libinih's buffer. */
#include <config.h>

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_multifit.h>
#include <ini.h>

#include "diag.h"
#include "engine_ini.h"
#include "ini_read.h"
#include "inputs.h"
#include "lib/analysis.h"
#include "lib/deriv.h"
#include "lib/geometry.h"
#include "lib/recon.h"

#ifndef CM_PKGDATADIR
#define CM_PKGDATADIR "/usr/local/share/crankmon"
#endif

enum kind { K_STR, K_INT, K_DBL, K_LIST, K_LABELS, K_WHEEL };

struct key {
    const char *section, *name;
    enum kind kind;
    size_t off;    /* offset into cm_engine */
    double lo, hi; /* range in file units (inclusive unless noted) */
    int lo_open;   /* lo excluded */
    double scale;  /* file unit -> SI */
    int optional;  /* may be absent: the field stays 0 */
};

#define OFF(m) offsetof(cm_engine, m)
#define DEG (M_PI / 180.0)

static const struct key keys[] = {
    {"engine", "name", K_STR, OFF(name), 0, 0, 0, 1, 0},
    {"engine", "cylinders", K_INT, OFF(ncyl), 1, CM_MAX_CYL, 0, 1, 0},
    {"engine", "strokes", K_INT, OFF(strokes), 2, 4, 0, 1, 0},
    {"engine", "crank_radius_m", K_DBL, OFF(r), 0, 2, 1, 1, 0},
    {"engine", "rod_length_m", K_DBL, OFF(l), 0, 10, 1, 1, 0},
    {"engine", "piston_area_m2", K_DBL, OFF(ap), 0, 10, 1, 1, 0},
    {"engine", "reciprocating_mass_kg", K_DBL, OFF(mp), 0, 1e4, 0, 1, 0},
    {"engine", "rod_inertia_kgm2", K_DBL, OFF(jcr), 0, 1e4, 0, 1, 0},
    {"engine", "inertia_kgm2", K_DBL, OFF(je), 0, 1e6, 1, 1, 0},
    {"engine", "compression_ratio", K_DBL, OFF(cr), 1, 100, 1, 1, 0},
    {"engine", "friction_Nms", K_DBL, OFF(b), 0, 1e4, 0, 1, 0},
    /* the crank's first torsional mode against the flywheel; 0 or absent: a rigid shaft */
    {"engine", "crank_mode_Hz", K_DBL, OFF(crank_mode_hz), 0, 1e5, 0, 1, 1},
    {"firing", "phase_deg", K_LIST, OFF(phase), 0, 720, 0, DEG, 0},
    {"firing", "labels", K_LABELS, OFF(label), 0, 0, 0, 1, 0},
    {"sensors", "teeth", K_INT, OFF(teeth), 1, 10000, 0, 1, 0},
    {"sensors", "tooth0_deg", K_DBL, OFF(tooth0), 0, 360, 0, DEG, 0}, /* 360 excluded below */
    /* a missing-tooth wheel: "Z-M" (the last M positions before tooth 0) or the positions */
    {"sensors", "pattern", K_WHEEL, OFF(missing), 0, 0, 0, 1, 1},
    {"sensors", "missing_teeth", K_WHEEL, OFF(missing), 0, 0, 0, 1, 1},
    {"sensors", "pressure_step_deg", K_DBL, OFF(pstep), 0, 10, 1, DEG, 0},
    {"template", "w", K_DBL, OFF(tpl.w), 0, 100, 1, 1, 0},
    {"template", "pmax_MPa", K_DBL, OFF(tpl.pmax), 0, 100, 1, 1e6, 0},
    {"template", "p0_MPa", K_DBL, OFF(tpl.p0), 0, 100, 0, 1e6, 0},
    {"template", "peak_deg", K_DBL, OFF(tpl.peak), -90, 90, 0, DEG, 0},
    {"baseline", "mu", K_DBL, OFF(base.mu), 0, 100, 1, 1, 0},
    {"baseline", "sigma", K_DBL, OFF(base.sigma), 0, 100, 1, 1, 0},
    {"baseline", "k", K_DBL, OFF(base.k), 0, 100, 1, 1, 0},
};
#define NKEYS (sizeof keys / sizeof keys[0])

struct ctx {
    const char *path;
    cm_engine *e;
    cm_ini ini;        /* the reader; ini.line is the line being parsed */
    long seen[NKEYS];  /* line of each key, 0 if absent */
    long sect_line[8]; /* line of each known section header */
    int nphase, nlabel;
    long phase_line, label_line;
    int pattern_z;   /* Z of "pattern = Z-M", 0 if none */
    long wheel_line; /* line of pattern or missing_teeth */
    char wheel_key[16];
    int errors;
};

static const char *const sections[] = {"engine", "firing", "sensors", "template", "baseline"};
#define NSECT (sizeof sections / sizeof sections[0])

static int section_index(const char *s)
{
    for (size_t i = 0; i < NSECT; i++)
        if (strcmp(s, sections[i]) == 0)
            return (int)i;
    return -1;
}

/* libinih does not report section headers to the handler in Debian's build: note their
 * lines here, for "missing key" messages. */
static void note_section(void *ctx, const char *s)
{
    struct ctx *c = ctx;
    while (*s == ' ' || *s == '\t')
        s++;
    if (*s != '[')
        return;
    const char *end = strchr(s, ']');
    if (!end || end - s - 1 >= 64)
        return;
    char name[64];
    memcpy(name, s + 1, (size_t)(end - s - 1));
    name[end - s - 1] = '\0';
    int si = section_index(name);
    if (si >= 0 && !c->sect_line[si])
        c->sect_line[si] = c->ini.line;
}

static void err(struct ctx *c, long line, const char *key, const char *what)
{
    cm_diag(c->path, line, "%s: %s", key, what);
    c->errors++;
}

static int parse_list(struct ctx *c, const struct key *k, const char *value, int *count)
{
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", value);
    int n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        while (*tok == ' ' || *tok == '\t')
            tok++;
        size_t len = strlen(tok);
        while (len > 0 && (tok[len - 1] == ' ' || tok[len - 1] == '\t'))
            tok[--len] = '\0';
        if (n >= CM_MAX_CYL) {
            err(c, c->ini.line, k->name, "too many values");
            return -1;
        }
        if (k->kind == K_LIST) {
            char *end;
            errno = 0;
            double v = strtod(tok, &end);
            if (!*tok || *end || errno || !isfinite(v)) {
                char m[128];
                snprintf(m, sizeof m, "value %d is not a number", n + 1);
                err(c, c->ini.line, k->name, m);
                return -1;
            }
            c->e->phase[n] = v;
        } else {
            if (!*tok || len >= CM_LABEL_MAX) {
                char m[128];
                snprintf(m, sizeof m, "label %d must have 1 to %d characters", n + 1,
                         CM_LABEL_MAX - 1);
                err(c, c->ini.line, k->name, m);
                return -1;
            }
            memcpy(c->e->label[n], tok, len + 1);
        }
        n++;
    }
    *count = n;
    return 0;
}

/* pattern = Z-M, or missing_teeth = P1, P2, ...: the positions are checked against teeth
 * once all keys are read (check_whole). */
static void parse_wheel(struct ctx *c, const char *name, const char *value)
{
    cm_engine *e = c->e;
    if (c->wheel_line) {
        err(c, c->ini.line, name, "the wheel is already given by pattern or missing_teeth");
        return;
    }
    c->wheel_line = c->ini.line;
    snprintf(c->wheel_key, sizeof c->wheel_key, "%s", name);
    if (strcmp(name, "pattern") == 0) {
        char *end;
        errno = 0;
        long z = strtol(value, &end, 10);
        long m = -1;
        if (*end == '-') {
            const char *mm = end + 1;
            m = strtol(mm, &end, 10);
            if (end == mm)
                m = -1;
        }
        if (!*value || *end || errno || z < 2 || z > 10000 || m < 0 || m >= z / 2 ||
            m > CM_MAX_MISSING) {
            err(c, c->ini.line, name,
                "must be Z-M, Z teeth less M missing (60-2, 36-1), M below Z/2");
            return;
        }
        c->pattern_z = (int)z;
        e->nmissing = (int)m;
        for (int i = 0; i < m; i++)
            e->missing[i] = (int)(z - m + i);
        return;
    }
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", value);
    char *save = NULL;
    int n = 0;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        char *end;
        errno = 0;
        long v = strtol(tok, &end, 10);
        while (*end == ' ' || *end == '\t')
            end++;
        if (end == tok || *end || errno || v < 0 || v > 10000) {
            err(c, c->ini.line, name, "must be tooth positions 1 to Z-1, separated by commas");
            return;
        }
        if (n == CM_MAX_MISSING) {
            err(c, c->ini.line, name, "too many missing teeth");
            return;
        }
        if (n > 0 && v <= e->missing[n - 1]) {
            err(c, c->ini.line, name, "positions must increase");
            return;
        }
        e->missing[n++] = (int)v;
    }
    e->nmissing = n;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    struct ctx *c = user;
    int si = section_index(section);
    if (si < 0)
        return 1; /* other sections belong to other tools (crankmon-sim) */
    if (!name)
        return 1; /* a section header, where inih is built to report them */
    size_t i;
    for (i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].section, section) == 0 && strcmp(keys[i].name, name) == 0)
            break;
    if (i == NKEYS) {
        err(c, c->ini.line, name, "unknown key");
        return 1;
    }
    const struct key *k = &keys[i];
    if (c->seen[i]) {
        char m[96];
        snprintf(m, sizeof m, "given twice (first on line %ld)", c->seen[i]);
        err(c, c->ini.line, name, m);
        return 1;
    }
    c->seen[i] = c->ini.line;
    char *base = (char *)c->e + k->off;
    switch (k->kind) {
    case K_STR:
        if (!*value || strlen(value) >= sizeof c->e->name)
            err(c, c->ini.line, name, "must have 1 to 127 characters");
        else
            snprintf(base, sizeof c->e->name, "%s", value);
        break;
    case K_INT:
    case K_DBL: {
        char *end;
        errno = 0;
        double v = strtod(value, &end);
        if (!*value || *end || errno || !isfinite(v)) {
            err(c, c->ini.line, name, "not a number");
            break;
        }
        if (k->kind == K_INT && v != floor(v)) {
            err(c, c->ini.line, name, "not a whole number");
            break;
        }
        if (v < k->lo || v > k->hi || (k->lo_open && v == k->lo)) {
            char m[128];
            snprintf(m, sizeof m, "%g is out of range (%s %g to %g)", v,
                     k->lo_open ? "above" : "from", k->lo, k->hi);
            err(c, c->ini.line, name, m);
            break;
        }
        if (k->kind == K_INT)
            *(int *)base = (int)v;
        else
            *(double *)base = v * k->scale;
        break;
    }
    case K_LIST:
        if (parse_list(c, k, value, &c->nphase) == 0)
            c->phase_line = c->ini.line;
        break;
    case K_LABELS:
        if (parse_list(c, k, value, &c->nlabel) == 0)
            c->label_line = c->ini.line;
        break;
    case K_WHEEL:
        parse_wheel(c, name, value);
        break;
    }
    return 1;
}

static long key_line(const struct ctx *c, const char *name)
{
    for (size_t i = 0; i < NKEYS; i++)
        if (strcmp(keys[i].name, name) == 0)
            return c->seen[i];
    return 0;
}

double cm_engine_template_rcond(const cm_engine *e)
{
    /* the least squares of the reconstruction (recon.h): each column a cylinder's template
     * gas torque, each row the cosine or sine of one harmonic within the analysis band */
    double orders = cm_deriv_default_orders(e), lambda = e->r / e->l, apr = e->ap * e->r;
    int np = cm_engine_cycle_points(e), n = e->ncyl;
    cm_deriv *d = cm_deriv_alloc(e, orders);
    cm_series *s = d ? cm_series_alloc(d) : NULL;
    double *grid = malloc((size_t)np * sizeof *grid);
    gsl_matrix *X = NULL;
    gsl_multifit_linear_workspace *w = NULL;
    double rcond = NAN;
    cm_tpl t = {e->tpl.w, e->tpl.pmax, e->tpl.p0, e->tpl.peak, 0, 0, CM_MODEL_THESIS};
    if (!s || !grid)
        goto out;
    int m = s->m, rows = 2 * m;
    if (rows <= n) {
        rcond = 0; /* fewer harmonics than cylinders: no unique answer */
        goto out;
    }
    X = gsl_matrix_alloc((size_t)rows, (size_t)n);
    w = gsl_multifit_linear_alloc((size_t)rows, (size_t)n);
    if (!X || !w)
        goto out;
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < np; j++) {
            double th = j * e->pstep;
            grid[j] = apr * cm_tpl_pressure(e, &t, i, t.peak, th) * cm_c1(th - e->phase[i], lambda);
        }
        cm_deriv_fit_grid(d, grid, np, 0.0, s);
        for (int h = 1; h <= m; h++) {
            gsl_matrix_set(X, (size_t)(2 * (h - 1)), (size_t)i, s->a[h]);
            gsl_matrix_set(X, (size_t)(2 * (h - 1) + 1), (size_t)i, s->b[h]);
        }
    }
    rcond = gsl_multifit_linear_svd(X, w) == 0 ? gsl_multifit_linear_rcond(w) : 0;
out:
    gsl_multifit_linear_free(w);
    gsl_matrix_free(X);
    free(grid);
    cm_series_free(s);
    cm_deriv_free(d);
    return rcond;
}

/* Checks between keys, once all are read. */
static void check_whole(struct ctx *c)
{
    cm_engine *e = c->e;
    char m[160];
    if (e->strokes != 2 && e->strokes != 4) {
        err(c, key_line(c, "strokes"), "strokes", "must be 2 or 4");
        return;
    }
    if (e->l <= e->r)
        err(c, key_line(c, "rod_length_m"), "rod_length_m", "must be longer than crank_radius_m");
    double cyc_deg = 180.0 * e->strokes;
    if (c->phase_line) {
        if (c->nphase != e->ncyl) {
            snprintf(m, sizeof m, "%d values for %d cylinders", c->nphase, e->ncyl);
            err(c, c->phase_line, "phase_deg", m);
        }
        for (int i = 0; i < c->nphase && i < e->ncyl; i++) {
            if (e->phase[i] < 0 || e->phase[i] >= cyc_deg) {
                snprintf(m, sizeof m, "value %d (%g) is outside 0 to %g degrees", i + 1,
                         e->phase[i], cyc_deg);
                err(c, c->phase_line, "phase_deg", m);
            }
            e->phase[i] *= DEG;
        }
    }
    if (c->label_line) {
        if (c->nlabel != e->ncyl) {
            snprintf(m, sizeof m, "%d labels for %d cylinders", c->nlabel, e->ncyl);
            err(c, c->label_line, "labels", m);
        }
        for (int i = 0; i < c->nlabel; i++)
            for (int j = 0; j < i; j++)
                if (strcmp(e->label[i], e->label[j]) == 0) {
                    snprintf(m, sizeof m, "label %s given twice", e->label[i]);
                    err(c, c->label_line, "labels", m);
                }
    }
    double pts = M_PI * e->strokes / e->pstep;
    if (fabs(pts - round(pts)) > 1e-6 || round(pts) < 8) {
        snprintf(m, sizeof m, "must divide the %g-degree cycle into a whole number of steps",
                 cyc_deg);
        err(c, key_line(c, "pressure_step_deg"), "pressure_step_deg", m);
    }
    if (c->wheel_line) {
        if (c->pattern_z && c->pattern_z != e->teeth) {
            snprintf(m, sizeof m, "%d teeth, but teeth = %d", c->pattern_z, e->teeth);
            err(c, c->wheel_line, c->wheel_key, m);
        }
        if (e->nmissing && (e->missing[0] == 0 || e->missing[e->nmissing - 1] >= e->teeth)) {
            snprintf(m, sizeof m, "positions must be 1 to %d (tooth 0 is the reference)",
                     e->teeth - 1);
            err(c, c->wheel_line, c->wheel_key, m);
        }
        if (2 * e->nmissing >= e->teeth)
            err(c, c->wheel_line, c->wheel_key, "half the wheel or more is missing");
    }
    if (e->tooth0 >= 2.0 * M_PI)
        err(c, key_line(c, "tooth0_deg"), "tooth0_deg", "must be below 360 degrees");
    if (!c->errors && cm_engine_min_inertia(e) <= 0.0)
        err(c, key_line(c, "inertia_kgm2"), "inertia_kgm2",
            "too small: the effective inertia J(theta) becomes zero or negative");
    if (c->errors)
        return;
    /* what the model cannot serve is refused here, not answered with nonsense later */
    if (!(e->tpl.p0 < e->tpl.pmax)) {
        snprintf(m, sizeof m, "%g MPa must be below pmax_MPa (%g MPa)", e->tpl.p0 / 1e6,
                 e->tpl.pmax / 1e6);
        err(c, key_line(c, "p0_MPa"), "p0_MPa", m);
        return;
    }
    double orders = cm_deriv_default_orders(e);
    if (!(2 * orders < e->teeth)) {
        snprintf(m, sizeof m,
                 "%d teeth cannot resolve the %g engine orders the analysis needs "
                 "(Nyquist): more than %g are needed",
                 e->teeth, orders, 2 * orders);
        err(c, key_line(c, "teeth"), "teeth", m);
        return;
    }
    cm_settings st;
    const char *why;
    cm_settings_defaults(e, &st);
    if (cm_settings_check(e, &st, &why)) {
        err(c, key_line(c, "cylinders"), "cylinders", why);
        return;
    }
    double rc = cm_engine_template_rcond(e);
    if (isnan(rc)) {
        cm_diag(c->path, 0, "out of memory checking the cylinders' template torques");
        c->errors++;
    } else if (!(rc >= CM_ENGINE_MIN_RCOND)) {
        snprintf(m, sizeof m,
                 "the cylinders' template torques cannot be told apart in the %g orders "
                 "of the analysis (template matrix reciprocal condition %.2g, below %g)",
                 orders, rc, CM_ENGINE_MIN_RCOND);
        err(c, key_line(c, "phase_deg"), "phase_deg", m);
    }
}

int cm_engine_load(const char *path, cm_engine *e)
{
    struct ctx c;
    memset(&c, 0, sizeof c);
    memset(e, 0, sizeof *e);
    c.path = path;
    c.e = e;
    c.ini.path = path;
    c.ini.on_line = note_section;
    c.ini.ctx = &c;
    c.ini.fp = fopen(path, "r");
    if (!c.ini.fp) {
        if (errno == ENOMEM)
            cm_diag_oom_note(); /* the C library's own allocation: status 70 */
        cm_diag(path, 0, "cannot open engine file: %s", strerror(errno));
        return -1;
    }
    cm_input_add(path);
    int rc = cm_ini_parse(&c.ini, handler, &c);
    fclose(c.ini.fp);
    if (rc > 0) {
        cm_diag(path, rc, "not an INI line");
        return -1;
    }
    if (rc < 0)
        return -1;
    for (size_t i = 0; i < NKEYS; i++) {
        if (c.seen[i] || keys[i].optional)
            continue;
        int si = section_index(keys[i].section);
        long at = c.sect_line[si] ? c.sect_line[si] : c.ini.line;
        char m[96];
        snprintf(m, sizeof m, "missing from [%s]", keys[i].section);
        err(&c, at, keys[i].name, m);
    }
    if (!c.errors)
        check_whole(&c);
    return c.errors ? -1 : 0;
}

const char *cm_datadir(void)
{
    const char *d = getenv("CRANKMON_DATADIR");
    return d && *d ? d : CM_PKGDATADIR;
}

const char *cm_engine_path(const char *name, char *buf, size_t n)
{
    size_t len = strlen(name);
    if (strchr(name, '/') || (len > 4 && strcmp(name + len - 4, ".ini") == 0))
        snprintf(buf, n, "%s", name);
    else
        snprintf(buf, n, "%s/engines/%s.ini", cm_datadir(), name);
    return buf;
}
