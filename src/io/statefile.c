/* statefile.c — baseline, calibration and wheel files. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "diag.h"
#include "ini_read.h"
#include "inputs.h"
#include "statefile.h"

/* Where the temporary file goes: beside the file itself (a symbolic link is followed, so
 * that the link stays and its target is replaced). */
static void target_of(const char *path, char *out, size_t n)
{
    struct stat st;
    char *real;
    if (lstat(path, &st) == 0 && S_ISLNK(st.st_mode) && (real = realpath(path, NULL))) {
        snprintf(out, n, "%s", real);
        free(real);
    } else {
        snprintf(out, n, "%s", path);
    }
}

int cm_atomic_open(cm_atomic *a, const char *path)
{
    memset(a, 0, sizeof *a);
    snprintf(a->path, sizeof a->path, "%s", path);
    if (cm_output_check_replace(path)) /* replaced by a rename: a state file read whole may be */
        return -1;
    struct stat st;
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        /* a device or a pipe (/dev/stdout, a fifo): written in place, never replaced */
        a->fp = fopen(path, "w");
        if (!a->fp) {
            cm_diag(path, 0, "cannot write: %s", strerror(errno));
            return -1;
        }
        return 0;
    }
    cm_output_hold(path); /* until the rename: no other output may be renamed over it */
    char target[sizeof a->path];
    target_of(path, target, sizeof target);
    snprintf(a->tmp, sizeof a->tmp, "%s.XXXXXX", target);
    snprintf(a->dest, sizeof a->dest, "%s", target);
    int fd = mkstemp(a->tmp);
    if (fd < 0) {
        cm_diag(path, 0, "cannot write: %s", strerror(errno));
        a->tmp[0] = '\0';
        cm_output_drop(path);
        return -1;
    }
    /* the mode a new file would get (mkstemp makes it 0600) */
    mode_t um = umask(0);
    umask(um);
    if (fchmod(fd, 0666 & ~um) || !(a->fp = fdopen(fd, "w"))) {
        cm_diag(path, 0, "cannot write: %s", strerror(errno));
        close(fd);
        unlink(a->tmp);
        a->tmp[0] = '\0';
        cm_output_drop(path);
        return -1;
    }
    return 0;
}

int cm_atomic_commit(cm_atomic *a)
{
    if (a->tmp[0])
        cm_output_drop(a->path);
    /* errno is taken where the failure is seen, never from an older call */
    int err = 0;
    if (fflush(a->fp) == EOF)
        err = errno;
    else if (ferror(a->fp))
        err = EIO;
    else if (a->tmp[0] && fsync(fileno(a->fp)))
        err = errno;
    if (fclose(a->fp) == EOF && !err)
        err = errno;
    a->fp = NULL;
    if (err) {
        cm_diag(a->path, 0, "write error: %s", strerror(err));
        if (a->tmp[0])
            unlink(a->tmp);
        return -1;
    }
    if (!a->tmp[0])
        return 0;
    if (rename(a->tmp, a->dest)) {
        err = errno;
        cm_diag(a->path, 0, "cannot replace: %s", strerror(err));
        unlink(a->tmp);
        return -1;
    }
    /* the rename itself is on disk once the directory is */
    char dir[sizeof a->dest];
    snprintf(dir, sizeof dir, "%s", a->dest);
    char *slash = strrchr(dir, '/');
    if (slash)
        *(slash == dir ? slash + 1 : slash) = '\0';
    else
        snprintf(dir, sizeof dir, ".");
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    return 0;
}

void cm_atomic_abort(cm_atomic *a)
{
    if (a->tmp[0])
        cm_output_drop(a->path);
    if (a->fp)
        fclose(a->fp);
    a->fp = NULL;
    if (a->tmp[0])
        unlink(a->tmp);
}

static void put_list(FILE *fp, const char *key, const double *v, int n)
{
    fprintf(fp, "%s = ", key);
    for (int i = 0; i < n; i++)
        fprintf(fp, "%s%.6f", i ? ", " : "", v[i]);
    fputc('\n', fp);
}

int cm_baseline_save(const char *path, const cm_engine *e, const char *engine_name,
                     const cm_baseline *b, int average)
{
    cm_atomic a;
    if (cm_atomic_open(&a, path))
        return -1;
    fprintf(a.fp, "# crankmon healthy baseline: each cylinder's statistic (its IMEP under the\n"
                  "# combustion model, its template dP under the thesis's) over the median of\n"
                  "# its window (mu), and its spread over the windows learned from (sd)\n");
    fprintf(a.fp, "[baseline]\nengine = %s\ncylinders = %d\nwindows = %ld\naverage = %d\n",
            engine_name, e->ncyl, b->windows, average);
    fprintf(a.fp, "rpm = %.2f\nfloor = %.6f\nstatistic = %s\n", b->rpm, b->floor,
            b->stat == CM_STAT_IMEP ? "imep" : "dP");
    put_list(a.fp, "mu", b->mu, e->ncyl);
    put_list(a.fp, "sd", b->sd, e->ncyl);
    return cm_atomic_commit(&a);
}

/* A small reader for both files: the handler records values by key, with line numbers. */
struct rd {
    const char *path;
    cm_ini ini; /* the reader; ini.line is the line being parsed */
    long line;  /* where a message about the whole file points */
    int errors;
    /* the keys given so far, to refuse one given twice */
    struct {
        char section[32], name[32];
        long line;
    } keys[48];
    int nkeys;
    long gain_line[CM_CAL_MAXH + 1];
    /* baseline */
    cm_baseline *b;
    int nmu, nsd;
    /* calibration */
    cm_calib *c;
    cm_tpl *t;
    int have_tpl[4];
    unsigned ncomb; /* [combustion] keys given, a bit each */
    const cm_engine *e;
    const char *engine_name;
    long engine_line;
    char engine[256];
    /* baseline: its cylinders and window length, checked against the session */
    double cylinders, average;
    long cylinders_line, average_line;
    /* wheel */
    double *wheel; /* [teeth] relative interval errors */
    long *wseen;   /* [teeth] line where given, 0: not yet */
    double wteeth; /* teeth = */
    double wmode;  /* mode_Hz = */
    /* profile */
    cm_profile *prof;
    char dir[4096]; /* the profile's directory, for its relative paths */
    long prof_file_line[CM_PROF_NFILES];
    int missing; /* files it names that cannot be read */
};

static void rd_err(struct rd *r, const char *key, const char *what)
{
    cm_diag(r->path, r->ini.line, "%s: %s", key, what);
    r->errors++;
}

/* 0 for a key's first appearance, 1 (after reporting) for a repeat. prev: where an indexed
 * key (t5, h3) was first given, or NULL for a named key. */
static int repeated(struct rd *r, const char *section, const char *name, long *prev)
{
    long first = 0;
    if (prev) {
        first = *prev;
        if (!first)
            *prev = r->ini.line;
    } else {
        for (int i = 0; i < r->nkeys && !first; i++)
            if (strcmp(r->keys[i].section, section) == 0 && strcmp(r->keys[i].name, name) == 0)
                first = r->keys[i].line;
        if (!first && r->nkeys < (int)(sizeof r->keys / sizeof r->keys[0]) &&
            strlen(section) < sizeof r->keys[0].section && strlen(name) < sizeof r->keys[0].name) {
            snprintf(r->keys[r->nkeys].section, sizeof r->keys[0].section, "%s", section);
            snprintf(r->keys[r->nkeys].name, sizeof r->keys[0].name, "%s", name);
            r->keys[r->nkeys++].line = r->ini.line;
        }
    }
    if (!first)
        return 0;
    char m[96];
    snprintf(m, sizeof m, "given twice (first on line %ld)", first);
    rd_err(r, name, m);
    return 1;
}

static int num(struct rd *r, const char *key, const char *v, double *out)
{
    char *end;
    errno = 0;
    double d = strtod(v, &end);
    if (!*v || *end || errno || !isfinite(d)) {
        rd_err(r, key, "not a number");
        return -1;
    }
    *out = d;
    return 0;
}

/* A count of windows: a whole number from 0 to 10^9 (a cast of anything else to long is
 * undefined). */
static int count(struct rd *r, const char *key, const char *v, long *out)
{
    double d;
    if (num(r, key, v, &d))
        return -1;
    if (d != floor(d) || d < 0 || d > 1e9) {
        rd_err(r, key, "not a whole number from 0 to 1000000000");
        return -1;
    }
    *out = (long)d;
    return 0;
}

static int list(struct rd *r, const char *key, const char *v, double *out, int max)
{
    char buf[2048];
    snprintf(buf, sizeof buf, "%s", v);
    int n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        while (*tok == ' ')
            tok++;
        char *end = tok + strlen(tok);
        while (end > tok && end[-1] == ' ')
            *--end = '\0';
        if (n == max) {
            rd_err(r, key, "more values than cylinders");
            return -1;
        }
        if (num(r, key, tok, &out[n]))
            return -1;
        n++;
    }
    return n;
}

/* The combustion model's keys: [name] = value x scale, within [lo, hi] (file units). An
 * optional key may be left out, and is then 0: it came after the first calibrations. */
static const struct comb_key {
    const char *name;
    size_t off;
    double scale, lo, hi;
    int optional;
} comb_keys[] = {
    {"n", offsetof(cm_comb, n), 1, 1.05, 1.6, 0},
    {"ivc_deg", offsetof(cm_comb, ivc), M_PI / 180, -360, -30, 0},
    {"evo_deg", offsetof(cm_comb, evo), M_PI / 180, 30, 360, 0},
    {"blowdown_deg", offsetof(cm_comb, bd), M_PI / 180, 1, 90, 0},
    {"premixed", offsetof(cm_comb, beta), 1, 0, 1, 0},
    {"premixed_m", offsetof(cm_comb, m1), 1, 0.05, 6, 0},
    {"premixed_deg", offsetof(cm_comb, d1), M_PI / 180, 1, 60, 0},
    {"diffusion_m", offsetof(cm_comb, m2), 1, 0.05, 6, 0},
    {"diffusion_deg", offsetof(cm_comb, d2), M_PI / 180, 4, 160, 0},
    {"manifold_MPa", offsetof(cm_comb, pman), 1e6, -0.1, 10, 0},
    {"soc_prior_deg", offsetof(cm_comb, soc_sd), M_PI / 180, 0.1, 30, 0},
    {"manifold_prior_MPa", offsetof(cm_comb, pman_sd), 1e6, 0.001, 10, 0},
    {"duration_prior", offsetof(cm_comb, dur_sd), 1, 0.01, 1, 0},
    {"premixed_per_heat", offsetof(cm_comb, beta_q), 1, -5, 5, 1},
    {"torque_noise_Nm", offsetof(cm_comb, tq_sd), 1, 1e-6, 1e6, 0},
    {"fit_rsr", offsetof(cm_comb, fit_rsr), 1, 0, 100, 0},
    {"rpm", offsetof(cm_comb, rpm), 1, 0, 1e5, 0},
};
#define NCOMB (sizeof comb_keys / sizeof comb_keys[0])

static int comb_key(struct rd *r, const char *name, const char *value)
{
    double v;
    cm_comb *c = &r->c->comb;
    for (size_t k = 0; k < NCOMB; k++) {
        const struct comb_key *ck = &comb_keys[k];
        if (strcmp(name, ck->name) != 0)
            continue;
        if (num(r, name, value, &v) == 0) {
            if (v < ck->lo || v > ck->hi) {
                char m[96];
                snprintf(m, sizeof m, "out of range (%g to %g)", ck->lo, ck->hi);
                rd_err(r, name, m);
            }
            *(double *)((char *)c + ck->off) = v * ck->scale;
            r->ncomb |= 1u << k;
        }
        return 1;
    }
    int is_soc = strcmp(name, "soc_deg") == 0;
    if (is_soc || strcmp(name, "heat_J") == 0) {
        double tmp[CM_MAX_CYL];
        int n = list(r, name, value, tmp, CM_MAX_CYL);
        if (n < 0)
            return 1;
        if (n != r->e->ncyl) {
            rd_err(r, name, "needs one value a cylinder");
            return 1;
        }
        for (int i = 0; i < n; i++) {
            if (is_soc ? fabs(tmp[i]) > 90 : !(tmp[i] > 0 && tmp[i] < 1e7)) {
                rd_err(r, name, is_soc ? "out of range (-90 to 90)" : "out of range (0 to 1e7)");
                return 1;
            }
            (is_soc ? c->soc : c->q)[i] = is_soc ? tmp[i] * M_PI / 180 : tmp[i];
        }
        r->ncomb |= 1u << (is_soc ? NCOMB : NCOMB + 1);
        return 1;
    }
    rd_err(r, name, "not a key of [combustion]");
    return 1;
}

/* PATH as the profile names it: absolute, or relative to the profile's directory. */
static void profile_path(struct rd *r, const char *key, const char *v, char *out, size_t n)
{
    int len = v[0] == '/' || !r->dir[0] ? snprintf(out, n, "%s", v)
                                        : snprintf(out, n, "%s/%s", r->dir, v);
    if (len < 0 || (size_t)len >= n)
        rd_err(r, key, "path too long");
}

static const char *const prof_keys[CM_PROF_NFILES] = {"wheel", "calibration", "baseline"};

static int profile_key(struct rd *r, const char *section, const char *name, const char *value)
{
    cm_profile *p = r->prof;
    double v;
    if (strcmp(section, "profile") != 0) {
        rd_err(r, name, section[0] ? "not in [profile]" : "before [profile]");
        return 1;
    }
    if (!value[0]) {
        rd_err(r, name, "empty");
        return 1;
    }
    if (strcmp(name, "engine") == 0) {
        size_t len = strlen(value);
        if (strchr(value, '/') || (len > 4 && strcmp(value + len - 4, ".ini") == 0))
            profile_path(r, name, value, p->engine, sizeof p->engine);
        else
            snprintf(p->engine, sizeof p->engine, "%s", value);
        p->engine_line = r->ini.line;
        return 1;
    }
    if (strcmp(name, "average") == 0) {
        if (num(r, name, value, &v) == 0) {
            if (v != floor(v) || v < 1 || v > 100000)
                rd_err(r, name, "not a whole number of cycles from 1 to 100000");
            else
                p->average = (int)v;
        }
        return 1;
    }
    for (int k = 0; k < CM_PROF_NFILES; k++)
        if (strcmp(name, prof_keys[k]) == 0) {
            profile_path(r, name, value, p->file[k], sizeof p->file[k]);
            r->prof_file_line[k] = r->ini.line;
            return 1;
        }
    rd_err(r, name, "not a key of [profile] (engine, wheel, calibration, baseline, average)");
    return 1;
}

static int rd_handler(void *user, const char *section, const char *name, const char *value)
{
    struct rd *r = user;
    if (!name)
        return 1;
    double v;
    int indexed = (strcmp(section, "error_ppm") == 0 || strcmp(section, "gain") == 0);
    if (!indexed && repeated(r, section, name, NULL))
        return 1;
    if (r->prof)
        return profile_key(r, section, name, value);
    if (strcmp(name, "engine") == 0) {
        snprintf(r->engine, sizeof r->engine, "%s", value);
        r->engine_line = r->ini.line;
        return 1;
    }
    if (r->b && strcmp(section, "baseline") == 0) {
        if (strcmp(name, "cylinders") == 0 && num(r, name, value, &v) == 0) {
            r->cylinders = v;
            r->cylinders_line = r->ini.line;
        } else if (strcmp(name, "average") == 0 && num(r, name, value, &v) == 0) {
            if (v != floor(v) || v < 1 || v > 100000)
                rd_err(r, name, "not a whole number of cycles from 1 to 100000");
            r->average = v;
            r->average_line = r->ini.line;
        } else if (strcmp(name, "mu") == 0)
            r->nmu = list(r, name, value, r->b->mu, CM_MAX_CYL);
        else if (strcmp(name, "sd") == 0)
            r->nsd = list(r, name, value, r->b->sd, CM_MAX_CYL);
        else if (strcmp(name, "windows") == 0)
            count(r, name, value, &r->b->windows);
        else if (strcmp(name, "rpm") == 0 && num(r, name, value, &v) == 0)
            r->b->rpm = v;
        else if (strcmp(name, "statistic") == 0) {
            if (strcmp(value, "imep") == 0)
                r->b->stat = CM_STAT_IMEP;
            else if (strcmp(value, "dP") == 0)
                r->b->stat = CM_STAT_DP;
            else
                rd_err(r, name, "not imep or dP");
        } else if (strcmp(name, "floor") == 0 && num(r, name, value, &v) == 0) {
            if (v < 0 || v > 1)
                rd_err(r, name, "out of range (0 to 1)");
            r->b->floor = v;
        }
        return 1;
    }
    if (r->c && strcmp(section, "template") == 0) {
        static const char *const k[4] = {"w", "pmax_MPa", "p0_MPa", "peak_deg"};
        for (int i = 0; i < 4; i++)
            if (strcmp(name, k[i]) == 0 && num(r, name, value, &v) == 0) {
                r->have_tpl[i] = 1;
                if (i == 0)
                    r->t->w = v;
                else if (i == 1)
                    r->t->pmax = v * 1e6;
                else if (i == 2)
                    r->t->p0 = v * 1e6;
                else
                    r->t->peak = v * M_PI / 180;
            }
        return 1;
    }
    if (r->c && strcmp(section, "combustion") == 0)
        return comb_key(r, name, value);
    if (r->c && strcmp(section, "calibration") == 0) {
        if (strcmp(name, "rpm") == 0 && num(r, name, value, &v) == 0)
            r->c->rpm = v;
        else if (strcmp(name, "load_Nm") == 0 && num(r, name, value, &v) == 0)
            r->c->load_Nm = v;
        else if (strcmp(name, "windows") == 0)
            count(r, name, value, &r->c->windows);
        else if (strcmp(name, "imep_gain") == 0 && num(r, name, value, &v) == 0) {
            if (v >= 0.2 && v <= 5)
                r->c->imep_gain = v;
            else
                rd_err(r, name, "out of range (0.2 to 5)");
        }
        return 1;
    }
    if (r->wheel && strcmp(section, "wheel") == 0) {
        if (strcmp(name, "teeth") == 0 && num(r, name, value, &v) == 0) {
            r->wteeth = v;
            if (v != r->e->teeth)
                rd_err(r, name, "not the engine's number of teeth");
        } else if (strcmp(name, "mode_Hz") == 0 && num(r, name, value, &v) == 0) {
            /* the crank's first mode the commissioning points showed; 0: none found */
            if (v != 0 && !(v >= 10 && v <= 1e5))
                rd_err(r, name, "out of range (0, or 10 to 100000 Hz)");
            r->wmode = v;
        }
        return 1;
    }
    if (r->wheel && strcmp(section, "error_ppm") == 0) {
        int k;
        char tail;
        if (sscanf(name, "t%d%c", &k, &tail) != 1 || k < 0 || k >= r->e->teeth) {
            rd_err(r, name, "not an interval t0 to t(teeth - 1)");
            return 1;
        }
        if (repeated(r, section, name, &r->wseen[k]))
            return 1;
        if (num(r, name, value, &v) == 0) {
            if (fabs(v) > 1e5)
                rd_err(r, name, "out of range (-100000 to 100000 ppm)");
            r->wheel[k] = v * 1e-6;
        }
        return 1;
    }
    if (r->c && strcmp(section, "gain") == 0) {
        int h;
        char tail;
        double g[2];
        if (sscanf(name, "h%d%c", &h, &tail) != 1 || h < 1 || h > CM_CAL_MAXH) {
            rd_err(r, name, "not a harmonic h1 to h64");
            return 1;
        }
        if (repeated(r, section, name, &r->gain_line[h]))
            return 1;
        if (list(r, name, value, g, 2) != 2) {
            if (!r->errors)
                rd_err(r, name, "needs two numbers: real, imaginary");
            return 1;
        }
        if (!(g[0] * g[0] + g[1] * g[1] > 1e-6) || g[0] * g[0] + g[1] * g[1] > 1e6) {
            rd_err(r, name, "gain out of range (0.001 to 1000)");
            return 1;
        }
        r->c->re[h] = g[0];
        r->c->im[h] = g[1];
        if (h > r->c->m)
            r->c->m = h;
        return 1;
    }
    return 1;
}

static int rd_run(struct rd *r)
{
    r->ini.path = r->path;
    r->ini.fp = fopen(r->path, "r");
    if (!r->ini.fp) {
        cm_diag(r->path, 0, "cannot open: %s", strerror(errno));
        return -1;
    }
    int rc = cm_ini_parse(&r->ini, rd_handler, r);
    fclose(r->ini.fp);
    cm_input_add_whole(r->path); /* read whole and closed: a save may replace it */
    r->line = r->ini.line;
    if (rc < 0)
        return -1;
    if (rc > 0) {
        cm_diag(r->path, rc, "not an INI line");
        return -1;
    }
    if (r->prof)
        return r->errors ? -1 : 0;
    if (!r->engine[0]) {
        r->ini.line = 0;
        rd_err(r, "engine", "missing: the file does not say which engine it was made for");
    } else if (strcmp(r->engine, r->engine_name) != 0) {
        r->ini.line = r->engine_line;
        char m[512];
        snprintf(m, sizeof m, "made for engine '%s', not '%s'", r->engine, r->engine_name);
        rd_err(r, "engine", m);
    }
    return r->errors ? -1 : 0;
}

int cm_baseline_load(const char *path, const cm_engine *e, const char *engine_name, int *average,
                     cm_baseline *b)
{
    cm_baseline nb;
    cm_baseline_defaults(e, &nb);
    struct rd r = {0};
    r.path = path;
    r.b = &nb;
    r.e = e;
    r.engine_name = engine_name;
    r.nmu = r.nsd = -1;
    if (rd_run(&r))
        return -1;
    if (!r.cylinders_line || !r.average_line) {
        cm_diag(path, r.line, "%s: missing from [baseline]",
                r.cylinders_line ? "average" : "cylinders");
        return -1;
    }
    if (r.cylinders != e->ncyl) {
        cm_diag(path, r.cylinders_line, "cylinders: %g, the engine has %d", r.cylinders, e->ncyl);
        return -1;
    }
    if (r.nmu != e->ncyl || r.nsd != e->ncyl) {
        cm_diag(path, r.line, "mu, sd: need %d values each, one a cylinder", e->ncyl);
        return -1;
    }
    for (int i = 0; i < e->ncyl; i++)
        if (!(nb.mu[i] > 0 && nb.mu[i] < 10) || !(nb.sd[i] >= 0 && nb.sd[i] < 10)) {
            cm_diag(path, r.line, "mu, sd: cylinder %d out of range", i + 1);
            return -1;
        }
    if (nb.windows < 1)
        nb.windows = 1;
    nb.learn_left = 0;
    *b = nb;
    *average = (int)r.average;
    return 0;
}

int cm_calib_save(const char *path, const char *engine_name, const cm_calib *c, const cm_tpl *t)
{
    cm_atomic a;
    if (cm_atomic_open(&a, path))
        return -1;
    fprintf(a.fp, "# crankmon drive-line calibration: torque from speed = gain x torque from\n"
                  "# the pressures, per harmonic of the cycle; and the template fitted to the\n"
                  "# measured pressures of the run it was learned from\n");
    fprintf(a.fp, "[calibration]\nengine = %s\nrpm = %.2f\nload_Nm = %.1f\nwindows = %ld\n",
            engine_name, c->rpm, c->load_Nm, c->windows);
    if (c->imep_gain > 0)
        fprintf(a.fp, "imep_gain = %.4f\n", c->imep_gain);
    fprintf(a.fp, "[template]\nw = %.4f\npmax_MPa = %.4f\np0_MPa = %.4f\npeak_deg = %.3f\n", t->w,
            t->pmax / 1e6, t->p0 / 1e6, t->peak * 180 / M_PI);
    fprintf(a.fp, "[gain]\n");
    for (int h = 1; h <= c->m; h++)
        fprintf(a.fp, "h%d = %.6f, %.6f\n", h, c->re[h], c->im[h]);
    if (c->comb.ok) {
        const cm_comb *m = &c->comb;
        fprintf(a.fp, "# the combustion model (crankmon-model(7)) fitted to the run's pressures\n"
                      "[combustion]\n");
        for (size_t k = 0; k < NCOMB; k++)
            fprintf(a.fp, "%s = %.6g\n", comb_keys[k].name,
                    *(const double *)((const char *)m + comb_keys[k].off) / comb_keys[k].scale);
        double deg[CM_MAX_CYL];
        for (int i = 0; i < c->comb.ncyl; i++)
            deg[i] = m->soc[i] * 180 / M_PI;
        put_list(a.fp, "soc_deg", deg, c->comb.ncyl);
        put_list(a.fp, "heat_J", m->q, c->comb.ncyl);
    }
    return cm_atomic_commit(&a);
}

int cm_calib_load(const char *path, const cm_engine *e, const char *engine_name, cm_calib *c,
                  cm_tpl *t)
{
    cm_calib nc;
    memset(&nc, 0, sizeof nc);
    cm_tpl nt = *t;
    struct rd r = {0};
    r.path = path;
    r.c = &nc;
    r.t = &nt;
    r.e = e;
    r.engine_name = engine_name;
    if (rd_run(&r))
        return -1;
    for (int h = 1; h <= nc.m; h++)
        if (nc.re[h] == 0 && nc.im[h] == 0) {
            cm_diag(path, r.line, "h%d: missing (gains h1 to h%d needed)", h, nc.m);
            return -1;
        }
    if (nc.m == 0) {
        cm_diag(path, r.line, "[gain]: no harmonic");
        return -1;
    }
    for (size_t k = 0; k < NCOMB && r.ncomb; k++)
        if (comb_keys[k].optional)
            r.ncomb |= 1u << k; /* 0 when it is not given: nc is zeroed */
    if (r.ncomb && r.ncomb != (1u << (NCOMB + 2)) - 1) {
        for (size_t k = 0; k < NCOMB + 2; k++)
            if (!(r.ncomb & (1u << k))) {
                cm_diag(path, r.line, "[combustion] %s: missing",
                        k < NCOMB    ? comb_keys[k].name
                        : k == NCOMB ? "soc_deg"
                                     : "heat_J");
                break;
            }
        return -1;
    }
    nc.comb.ok = r.ncomb != 0;
    nc.comb.ncyl = e->ncyl;
    if (!(nt.w > 0 && nt.w <= 100 && nt.pmax > 0 && nt.p0 >= 0 && nt.p0 < nt.pmax &&
          fabs(nt.peak) <= M_PI / 2)) {
        cm_diag(path, r.line, "[template]: out of range");
        return -1;
    }
    *c = nc;
    *t = nt;
    return 0;
}

int cm_wheel_save(const char *path, const char *engine_name, const cm_engine *e, const double *err,
                  const cm_wheel_fit *fit, int points)
{
    cm_atomic a;
    if (cm_atomic_open(&a, path))
        return -1;
    fprintf(a.fp,
            "# crankmon tooth-wheel calibration: each interval's relative pitch error (the\n"
            "# speed read over interval k is the true one / (1 + error)), learned from %d\n"
            "# operating points with pressures; interval k starts at tooth edge k\n",
            points);
    fprintf(a.fp,
            "[wheel]\nengine = %s\nteeth = %d\npoints = %d\nrms_deg = %.6f\nJE_rel = %.5f\n"
            "mode_Hz = %.1f\n",
            engine_name, e->teeth, points, fit->rms_deg, fit->je_rel, fit->mode_hz);
    fprintf(a.fp, "[error_ppm]\n");
    for (int k = 0; k < e->teeth; k++)
        fprintf(a.fp, "t%d = %.3f\n", k, err[k] * 1e6);
    return cm_atomic_commit(&a);
}

int cm_wheel_load(const char *path, const cm_engine *e, const char *engine_name, double *err,
                  double *mode_hz)
{
    struct rd r = {0};
    r.path = path;
    r.e = e;
    r.engine_name = engine_name;
    r.wheel = calloc((size_t)e->teeth, sizeof *r.wheel);
    r.wseen = calloc((size_t)e->teeth, sizeof *r.wseen);
    int rc = -1;
    if (!r.wheel || !r.wseen) {
        cm_diag(path, 0, "out of memory");
        goto out;
    }
    if (rd_run(&r))
        goto out;
    if (r.wteeth != e->teeth) {
        cm_diag(path, r.line, "[wheel] teeth: missing");
        goto out;
    }
    for (int k = 0; k < e->teeth; k++)
        if (!r.wseen[k]) {
            cm_diag(path, r.line, "t%d: missing (errors t0 to t%d needed)", k, e->teeth - 1);
            goto out;
        }
    /* a four-stroke's cycle holds the wheel twice */
    int nt = cm_engine_cycle_teeth(e);
    for (int k = 0; k < nt; k++)
        err[k] = r.wheel[k % e->teeth];
    if (mode_hz)
        *mode_hz = r.wmode;
    rc = 0;
out:
    free(r.wheel);
    free(r.wseen);
    return rc;
}

int cm_profile_load(const char *path, cm_profile *p)
{
    static struct rd r; /* large: not on the stack */
    memset(&r, 0, sizeof r);
    memset(p, 0, sizeof *p);
    r.path = path;
    r.prof = p;
    if (access(path, F_OK) != 0) {
        cm_diag(path, 0, "cannot open: %s", strerror(errno));
        return -2; /* a profile asked for that is not there: input not found */
    }
    const char *slash = strrchr(path, '/');
    if (slash)
        snprintf(r.dir, sizeof r.dir, "%.*s", (int)(slash == path ? 1 : slash - path), path);
    if (rd_run(&r))
        return -1;
    if (!p->engine[0]) {
        cm_diag(path, r.line, "engine: missing from [profile]");
        return -1;
    }
    /* a file named that is not there is said here, by the line that names it */
    for (int k = 0; k < CM_PROF_NFILES; k++)
        if (p->file[k][0] && access(p->file[k], R_OK) != 0) {
            cm_diag(path, r.prof_file_line[k], "%s: %s: %s", prof_keys[k], p->file[k],
                    strerror(errno));
            return -2;
        }
    return 0;
}

/* How the profile at dir names file: by its name when it is in dir, else absolutely. */
static void profile_name(const char *dir, const char *file, char *out, size_t n)
{
    char *rd = realpath(dir, NULL), *rf = realpath(file, NULL);
    const char *b = rf ? strrchr(rf, '/') : NULL;
    if (rd && b && (size_t)(b - rf) == strlen(rd) && strncmp(rf, rd, strlen(rd)) == 0)
        snprintf(out, n, "%s", b + 1);
    else
        snprintf(out, n, "%s", rf ? rf : file);
    free(rd);
    free(rf);
}

int cm_make_dir_of(const char *path)
{
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (!slash || slash == dir)
        return 0;
    *slash = '\0';
    for (char *q = dir + 1;; q++)
        if (*q == '/' || !*q) {
            char c = *q;
            *q = '\0';
            if (mkdir(dir, 0777) && errno != EEXIST) {
                cm_diag(path, 0, "cannot make the directory %s: %s", dir, strerror(errno));
                return -1;
            }
            if (!(*q = c))
                break;
        }
    return 0;
}

int cm_profile_save(const char *path, const cm_profile *p)
{
    if (cm_make_dir_of(path))
        return -1;
    char dir[4096];
    const char *slash = strrchr(path, '/');
    if (slash)
        snprintf(dir, sizeof dir, "%.*s", (int)(slash == path ? 1 : slash - path), path);
    else
        snprintf(dir, sizeof dir, ".");
    cm_atomic a;
    if (cm_atomic_open(&a, path))
        return -1;
    fprintf(a.fp,
            "# crankmon test-cell profile (crankmon-files(5)): the engine, its commissioning\n"
            "# and the window length; paths relative to this file's directory\n"
            "[profile]\n");
    char name[4096];
    size_t len = strlen(p->engine);
    if (strchr(p->engine, '/') || (len > 4 && strcmp(p->engine + len - 4, ".ini") == 0)) {
        profile_name(dir, p->engine, name, sizeof name);
        fprintf(a.fp, "engine = %s\n", name);
    } else {
        fprintf(a.fp, "engine = %s\n", p->engine);
    }
    for (int k = 0; k < CM_PROF_NFILES; k++)
        if (p->file[k][0]) {
            profile_name(dir, p->file[k], name, sizeof name);
            fprintf(a.fp, "%s = %s\n", prof_keys[k], name);
        }
    if (p->average > 0)
        fprintf(a.fp, "average = %d\n", p->average);
    return cm_atomic_commit(&a);
}

int cm_profile_default(const char *engine_name, char *buf, size_t n)
{
    const char *d = getenv("XDG_CONFIG_HOME"), *home = getenv("HOME");
    if (d && *d)
        snprintf(buf, n, "%s/crankmon/%s.profile", d, engine_name);
    else if (home && *home)
        snprintf(buf, n, "%s/.config/crankmon/%s.profile", home, engine_name);
    else
        return -1;
    return 0;
}
