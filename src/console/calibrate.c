/* calibrate.c — learn the drive-line calibration from a commissioning run with pressures:
 * for each harmonic of the cycle, the complex gain from the pressures' torque to the torque
 * from speed (least squares over the windows), and the pressure template fitted to the
 * measured pressures. A speed-only run then divides each harmonic of its torque by the
 * gain before the template fit. And the IMEP gain: the symmetric template (5.5) holds less
 * work than a diesel's pressure trace, whose expansion side is fuller than its compression
 * side; the run measures the ratio of the measured IMEP to the calibrated template's. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "console/commands.h"
#include "io/diag.h"
#include "lib/geometry.h"

struct learn {
    const cm_engine *e;
    cm_analysis *an;
    double nre[CM_CAL_MAXH + 1], nim[CM_CAL_MAXH + 1], den[CM_CAL_MAXH + 1];
    int m;
    double *psum;
    long nw, nrec;
    double rpm, load, tp, pr;
    double imep_meas, imep_tpl; /* sums over windows and cylinders [Pa] */
};

static int learn_window(void *ctx, int which, const cm_result *r, const cm_cycle *last)
{
    (void)which;
    (void)last;
    struct learn *L = ctx;
    if (r->estimator < 0 || !r->recon_ok)
        return 0;
    double sre[CM_CAL_MAXH + 1], sim[CM_CAL_MAXH + 1], pre[CM_CAL_MAXH + 1], pim[CM_CAL_MAXH + 1];
    int m = cm_recon_harmonics(cm_analysis_recon(L->an), sre, sim, pre, pim);
    if (m == 0)
        return 0;
    L->m = m;
    for (int h = 1; h <= m; h++) {
        /* S conj(P) and |P|^2 */
        L->nre[h] += sre[h] * pre[h] + sim[h] * pim[h];
        L->nim[h] += sim[h] * pre[h] - sre[h] * pim[h];
        L->den[h] += pre[h] * pre[h] + pim[h] * pim[h];
    }
    size_t pn = (size_t)cm_engine_cycle_points(L->e) * (size_t)L->e->ncyl;
    const double *p = cm_analysis_window_pressure(L->an);
    for (size_t j = 0; j < pn; j++)
        L->psum[j] += p[j];
    int np = cm_engine_cycle_points(L->e);
    double vd = cm_engine_swept_volume(L->e);
    for (int i = 0; i < L->e->ncyl; i++) {
        L->imep_meas += cm_cylinder_work(L->e, i, p + (size_t)i * np, np) / vd;
        L->imep_tpl += r->imep[i];
    }
    L->nw++;
    L->rpm += r->rpm;
    if (isfinite(r->load_Nm)) {
        L->load += r->load_Nm;
        L->nrec++;
    }
    L->tp += r->tp_rsr;
    L->pr += r->p_rsr;
    return 0;
}

int cm_calibrate(cm_session *s, const char *path, const char *where, long line)
{
    const cm_engine *e = &s->engine;
    struct learn L;
    memset(&L, 0, sizeof L);
    L.e = e;
    size_t pn = (size_t)cm_engine_cycle_points(e) * (size_t)e->ncyl;
    L.psum = calloc(pn, sizeof *L.psum);
    cm_analysis *an = cm_analysis_alloc(e);
    int status = -1;
    cm_rec_counts k;
    if (!L.psum || !an) {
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
    L.an = an;
    if (cm_session_run(&base, &an, 1, learn_window, &L, &k)) {
        cm_diag(where, line, "calibrate: the recording could not be read through");
        goto out;
    }
    if (L.nw == 0) {
        cm_diag(where, line, "calibrate: no window with pressures: a calibration needs them");
        goto out;
    }
    cm_calib cal;
    memset(&cal, 0, sizeof cal);
    cal.m = L.m;
    /* A gain can be measured only where the pressures put torque: harmonics with at least
     * 3 % of the largest one's (on a healthy six, the multiples of the bank and firing
     * frequencies). The others take the gain interpolated between their measured
     * neighbours, the drive line's response being smooth in frequency; below the first
     * measured one and above the last, its value. */
    double pmaxh = 0;
    int measured[CM_CAL_MAXH + 1], nmeas = 0;
    for (int h = 1; h <= L.m; h++)
        pmaxh = fmax(pmaxh, L.den[h]);
    for (int h = 1; h <= L.m; h++) {
        measured[h] = L.den[h] >= 0.03 * 0.03 * pmaxh && L.den[h] > 0;
        if (measured[h]) {
            cal.re[h] = L.nre[h] / L.den[h];
            cal.im[h] = L.nim[h] / L.den[h];
            nmeas++;
        }
    }
    if (nmeas == 0) {
        cm_diag(where, line, "calibrate: no torque in the pressures");
        goto out;
    }
    for (int h = 1; h <= L.m; h++) {
        if (measured[h])
            continue;
        int lo = h - 1, hi = h + 1;
        while (lo >= 1 && !measured[lo])
            lo--;
        while (hi <= L.m && !measured[hi])
            hi++;
        if (lo < 1)
            lo = hi;
        if (hi > L.m)
            hi = lo;
        double f = hi == lo ? 0 : (double)(h - lo) / (hi - lo);
        cal.re[h] = (1 - f) * cal.re[lo] + f * cal.re[hi];
        cal.im[h] = (1 - f) * cal.im[lo] + f * cal.im[hi];
    }
    cal.rpm = L.rpm / L.nw;
    cal.load_Nm = L.nrec ? L.load / L.nrec : NAN;
    cal.windows = L.nw;
    for (size_t j = 0; j < pn; j++)
        L.psum[j] /= L.nw;
    cm_settings ns = s->settings;
    double fit = cm_tpl_fit(e, L.psum, &ns.tpl);
    const char *why;
    if (!isfinite(fit) || cm_settings_check(e, &ns, &why)) {
        cm_diag(where, line, "calibrate: the template does not fit the measured pressures");
        goto out;
    }
    /* what it changes, on the same recording */
    struct learn A;
    memset(&A, 0, sizeof A);
    A.e = e;
    A.an = an;
    A.psum = L.psum; /* the template is fitted already: free to be summed into */
    cm_session after = base;
    after.settings = ns;
    after.calib = cal;
    if (cm_session_prepare(&after, an) || cm_session_run(&after, &an, 1, learn_window, &A, &k))
        A.nw = 0;
    if (A.nw && A.imep_tpl > 0 && A.imep_meas > 0)
        cal.imep_gain = A.imep_meas / A.imep_tpl;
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
    status = 0;
out:
    cm_analysis_free(an);
    free(L.psum);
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
