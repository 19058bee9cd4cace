/* calibrate.c — the command `calibrate save`: run the commissioning recording through the
 * analysis, learn the drive-line calibration and the IMEP gain from it (lib/calib.c: the
 * least squares), fit the pressure template to the measured pressures, save, and say what
 * it changes on the same recording. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "console/commands.h"
#include "io/diag.h"
#include "lib/calib.h"

struct learn {
    const cm_engine *e;
    cm_analysis *an;
    cm_calib_learn *L;
};

static int learn_window(void *ctx, int which, const cm_result *r, const cm_cycle *last)
{
    (void)which;
    (void)last;
    struct learn *w = ctx;
    cm_calib_learn_window(w->L, w->e, w->an, r);
    return 0;
}

int cm_calibrate(cm_session *s, const char *path, const char *where, long line)
{
    const cm_engine *e = &s->engine;
    cm_calib_learn L, A, B;
    int okL = cm_calib_learn_init(&L, e) == 0, okA = cm_calib_learn_init(&A, e) == 0;
    int okB = cm_calib_learn_init(&B, e) == 0;
    cm_analysis *an = cm_analysis_alloc(e);
    int status = -1;
    cm_rec_counts k;
    if (!okL || !okA || !okB || !an) {
        cm_diag(where, line, "calibrate: out of memory");
        goto out;
    }
    /* learn without a calibration, and with the template from the settings */
    cm_session base = *s;
    base.calib.m = 0;
    base.learn_pending = 0;
    if (cm_session_prepare(&base, an)) {
        cm_diag(where, line, "calibrate: cannot set up the analysis");
        goto out;
    }
    struct learn wl = {e, an, &L};
    if (cm_session_run(&base, &an, 1, learn_window, &wl, &k)) {
        cm_diag(where, line, "calibrate: the recording could not be read through");
        goto out;
    }
    cm_calib cal;
    int nmeas;
    const char *why;
    if (cm_calib_gains(&L, &cal, &nmeas, &why)) {
        cm_diag(where, line, "calibrate: %s", why);
        goto out;
    }
    cm_calib_mean_pressure(&L, L.psum);
    cm_settings ns = s->settings;
    double fit = cm_tpl_fit(e, L.psum, &ns.tpl);
    if (!isfinite(fit) || cm_settings_check(e, &ns, &why)) {
        cm_diag(where, line, "calibrate: the template does not fit the measured pressures");
        goto out;
    }
    /* the combustion model, from the same pressures: too few cycles carry too much of
     * their own cycle-to-cycle variation to stand for the engine */
    if (L.ncyc < CM_COMB_MIN_CYCLES) {
        cm_diag(where, line,
                "calibrate: %ld cycles with pressures: the combustion model needs %d at least",
                L.ncyc, CM_COMB_MIN_CYCLES);
        goto out;
    }
    cal.comb.rpm = cal.rpm;
    cal.comb.tq_sd = 1.0; /* measured below */
    if (cm_comb_learn(e, L.psum, &cal.comb, &why)) {
        cm_diag(where, line, "calibrate: combustion model: %s", why);
        goto out;
    }
    /* what it changes, on the same recording */
    cm_session after = base;
    after.settings = ns;
    after.calib = cal;
    after.settings.tpl.model = CM_MODEL_THESIS; /* the template's IMEP gain */
    struct learn wa = {e, an, &A};
    if (cm_session_prepare(&after, an) || cm_session_run(&after, &an, 1, learn_window, &wa, &k))
        A.nw = 0;
    cal.imep_gain = cm_calib_imep_gain(&A);
    /* the combustion model from speed on the same run: how far its torque stays from the
     * speed's, the noise its priors are weighed against */
    cm_session comb = after;
    comb.settings = ns;
    comb.settings.tpl.model = CM_MODEL_COMBUSTION;
    comb.calib.comb.tq_sd = 1e-3; /* all but no prior while measuring */
    struct learn wb = {e, an, &B};
    if (cm_session_prepare(&comb, an) || cm_session_run(&comb, &an, 1, learn_window, &wb, &k) ||
        B.nw == 0 || !(B.rows > 0)) {
        cm_diag(where, line, "calibrate: combustion model: no estimate from speed on this run");
        goto out;
    }
    cal.comb.tq_sd = B.rows / B.nw;
    if (cm_calib_save(path, s->engine_name, &cal, &ns.tpl))
        goto out;
    s->calib = cal;
    s->settings = ns;
    s->calibrated = 1;
    double gmin = INFINITY, gmax = 0, phmax = 0;
    for (int h = 1; h <= cal.m; h++) {
        double g = hypot(cal.re[h], cal.im[h]), ph = fabs(atan2(cal.im[h], cal.re[h]));
        gmin = fmin(gmin, g);
        gmax = fmax(gmax, g);
        phmax = fmax(phmax, ph * 180 / M_PI);
    }
    cm_say(s, "calibration learned from %ld windows at %.0f rpm, saved to %s", L.nw, cal.rpm, path);
    cm_say(s,
           "  drive line: gain %.3f to %.3f, phase up to %.1f deg over %d harmonics (%d "
           "measured, the others interpolated)",
           gmin, gmax, phmax, cal.m, nmeas);
    cm_say(s, "  template: w %.2f, pmax %.2f MPa, p0 %.3f MPa, peak %.2f deg (fit RSR %.1f %%)",
           ns.tpl.w, ns.tpl.pmax / 1e6, ns.tpl.p0 / 1e6, ns.tpl.peak * 180 / M_PI, fit);
    if (A.nw)
        cm_say(s,
               "  on this recording: torque RSR %.1f %% -> %.1f %%, pressure RSR %.1f %% -> "
               "%.1f %%",
               L.tp / L.nw, A.tp / A.nw, L.pr / L.nw, A.pr / A.nw);
    if (cal.imep_gain > 0)
        cm_say(s, "  IMEP: measured %.3f MPa, template %.3f MPa: IMEP gain %.3f",
               A.imep_meas / 1e6 / A.nw / e->ncyl, A.imep_tpl / 1e6 / A.nw / e->ncyl,
               cal.imep_gain);
    cm_say(s,
           "  combustion: n %.3f, closing %.1f deg, opening %.1f deg, manifold %.3f MPa, "
           "premixed %.0f %% over %.1f deg, diffusion over %.1f deg (fit RSR %.1f %%)",
           cal.comb.n, cal.comb.ivc * 180 / M_PI, cal.comb.evo * 180 / M_PI,
           cal.comb.pman / 1e6, 100 * cal.comb.beta, cal.comb.d1 * 180 / M_PI,
           cal.comb.d2 * 180 / M_PI, cal.comb.fit_rsr);
    cm_say(s, "  combustion from speed on this run: IMEP off by %.1f %% (mean), torque noise %.2f N m",
           100 * B.imep_err / B.nw, cal.comb.tq_sd);
    status = 0;
out:
    cm_analysis_free(an);
    cm_calib_learn_free(&L);
    cm_calib_learn_free(&A);
    cm_calib_learn_free(&B);
    return status;
}

/* One operating point for the wheel: the mean tooth speeds and pressures of every cycle of
 * the recording at path that has pressures. 0, or -1 after reporting. */
static int wheel_point(cm_session *s, const char *path, double *w, double *p, long *n,
                       const char *where, long line)
{
    const cm_engine *e = &s->engine;
    int st, nt = cm_engine_cycle_teeth(e);
    size_t pn = (size_t)cm_engine_cycle_points(e) * (size_t)e->ncyl;
    cm_rec *rec = cm_rec_open(path, e, 0, &st);
    if (!rec) {
        cm_diag(where, line, "wheel learn: %s: cannot be read", path);
        return -1;
    }
    const cm_cycle *cy;
    int rc;
    *n = 0;
    while ((rc = cm_rec_next(rec, &cy)) == CM_REC_CYCLE) {
        if (!cy->has_p)
            continue;
        for (int k = 0; k < nt; k++)
            w[k] += cy->omega[k];
        for (size_t j = 0; j < pn; j++)
            p[j] += cy->p[j];
        ++*n;
    }
    cm_rec_close(rec);
    if (rc < 0) {
        cm_diag(where, line, "wheel learn: %s: stopped by bad data", path);
        return -1;
    }
    if (*n == 0) {
        cm_diag(where, line,
                "wheel learn: %s: no cycle with pressures (the wheel is learned "
                "against the model of the measured pressures)",
                path);
        return -1;
    }
    for (int k = 0; k < nt; k++)
        w[k] /= *n;
    for (size_t j = 0; j < pn; j++)
        p[j] /= *n;
    return 0;
}

/* Two recordings are the same when their speed.csv is the same file (device and inode). */
static int same_recording(const char *a, const char *b)
{
    char pa[4200], pb[4200];
    struct stat sa, sb;
    snprintf(pa, sizeof pa, "%s/speed.csv", a);
    snprintf(pb, sizeof pb, "%s/speed.csv", b);
    if (stat(pa, &sa) || stat(pb, &sb))
        return strcmp(a, b) == 0;
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

int cm_wheel_learn_cmd(cm_session *s, const char *path, int npts, char **recs, const char *where,
                       long line)
{
    const cm_engine *e = &s->engine;
    int nt = cm_engine_cycle_teeth(e), status = -1;
    size_t pn = (size_t)cm_engine_cycle_points(e) * (size_t)e->ncyl;
    double **w = calloc((size_t)npts, sizeof *w), **p = calloc((size_t)npts, sizeof *p);
    double *err = malloc((size_t)nt * sizeof *err);
    long total = 0;
    if (!w || !p || !err) {
        cm_diag(where, line, "wheel learn: out of memory");
        goto out;
    }
    /* one recording given twice is one operating point, not two */
    for (int i = 0; i < npts; i++)
        for (int j = 0; j < i; j++)
            if (same_recording(recs[i], recs[j])) {
                cm_diag(where, line,
                        "wheel learn: %s and %s are the same recording: one operating point, "
                        "not two",
                        recs[j], recs[i]);
                goto out;
            }
    for (int i = 0; i < npts; i++) {
        w[i] = calloc((size_t)nt, sizeof *w[i]);
        p[i] = calloc(pn, sizeof *p[i]);
        long n;
        if (!w[i] || !p[i] || wheel_point(s, recs[i], w[i], p[i], &n, where, line))
            goto out;
        total += n;
    }
    cm_wheel_fit fit;
    if (cm_wheel_learn(e, npts, (const double *const *)w, (const double *const *)p, err, &fit)) {
        cm_diag(where, line, "wheel learn: %s", fit.why);
        goto out;
    }
    if (cm_wheel_save(path, s->engine_name, e, err, &fit, npts))
        goto out;
    free(s->wheel);
    s->wheel = err;
    err = NULL;
    cm_say(s, "wheel learned from %d operating points (%ld cycles), saved to %s", npts, total,
           path);
    cm_say(s, "  interval errors %.4f deg rms (first order left out)", fit.rms_deg);
    cm_say(s,
           "  the points' speed against the model %.3f %% rms; left after one wheel pattern and "
           "the fitted terms %.3f %%",
           fit.rms0, fit.rms1);
    if (fit.mode_hz > 0)
        cm_say(s, "  the points show J_E %+.1f %% of the engine file's, the crank mode at %.0f Hz",
               100 * fit.je_rel, fit.mode_hz);
    else
        cm_say(s, "  the points show J_E %+.1f %% of the engine file's, a rigid crank",
               100 * fit.je_rel);
    status = 0;
out:
    for (int i = 0; w && p && i < npts; i++) {
        free(w[i]);
        free(p[i]);
    }
    free(w);
    free(p);
    free(err);
    return status;
}
