/* report.c — the thesis's chapter-4 tables for a recording: the three estimators side by
 * side, each run over the whole recording with the session's other settings. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "console/commands.h"
#include "io/diag.h"

struct acc {
    long n, nfail;
    double je, je2, jm, js, ts, tc, rms, rsr, rms0, rsr0, rpm;
    long ncyc;
    /* reconstruction (the same for every estimator: kept in acc[0]) */
    long nr, nrp, faults[CM_MAX_CYL + 1], unjudged;
    double dp[CM_MAX_CYL], pmax[CM_MAX_CYL], thpk[CM_MAX_CYL], imep[CM_MAX_CYL], ca50[CM_MAX_CYL];
    double tp_rms, tp_rsr, p_rms, p_rsr, fitpk;
    double band_mode; /* the highest of the windows' band_mode (0: a rigid crank) */
};

static int collect(void *ctx, int which, const cm_result *r, const cm_cycle *last)
{
    (void)last;
    struct acc *a = (struct acc *)ctx + which;
    /* the reconstruction: the thesis model's in acc[0], the combustion model's in acc[3] */
    if ((which == 0 || which == 3) && r->recon_ok) {
        a->nr++;
        for (int i = 0; i < r->ncyl; i++) {
            a->dp[i] += r->dp[i];
            a->pmax[i] += r->pmax[i];
            a->thpk[i] += r->thpk[i];
            a->imep[i] += r->imep[i];
            a->ca50[i] += r->ca50[i];
        }
        if (r->fault >= 0)
            a->faults[r->fault]++;
        else if (r->judgement == CM_JUDGE_UNJUDGED)
            a->unjudged++;
        if (r->band_mode > a->band_mode)
            a->band_mode = r->band_mode;
        if (isfinite(r->tp_rms)) {
            a->nrp++;
            a->tp_rms += r->tp_rms;
            a->tp_rsr += r->tp_rsr;
            a->p_rms += r->p_rms;
            a->p_rsr += r->p_rsr;
        }
    }
    if (r->estimator < 0 || which == 3)
        return 0;
    if (!isfinite(r->je)) {
        a->nfail++;
        return 0;
    }
    double g = r->gamma_deg * M_PI / 180;
    a->n++;
    a->je += r->je;
    a->je2 += r->je * r->je;
    a->jm += r->je_mean;
    a->js += r->je_std;
    a->ts += r->th * cos(g);
    a->tc += r->th * sin(g);
    a->rms += r->dw_rms;
    a->rsr += r->dw_rsr;
    a->rms0 += r->dw0_rms;
    a->rsr0 += r->dw0_rsr;
    a->rpm += r->rpm;
    return 0;
}

struct report {
    cm_job job;
    cm_session *s;
    cm_job_snap snap;
    cm_analysis *an[4]; /* the three estimators with the template; the combustion model */
    struct acc acc[4];
    int nan;
    cm_baseline comb_base; /* the combustion model's decision's baseline */
    cm_pass *pass;
    cm_rec_counts k;
    cm_settings st; /* the settings it runs with (commands may change the session's) */
};

static void report_free(cm_job *j)
{
    struct report *R = (struct report *)j;
    cm_pass_close(R->pass, -1);
    for (int i = 0; i < 4; i++)
        cm_analysis_free(R->an[i]);
    cm_job_snap_free(&R->snap);
    free(R);
}

static void report_progress(cm_job *j, char *buf, size_t n)
{
    cm_job_pass_progress(((struct report *)j)->pass, buf, n);
}

static int report_tables(struct report *R);

static int report_step(cm_job *j)
{
    struct report *R = (struct report *)j;
    int rc = cm_pass_step(R->pass, NULL);
    if (rc == CM_REC_CYCLE)
        return 1;
    R->k = *cm_pass_counts(R->pass);
    int st = cm_pass_close(R->pass, rc < 0 ? -rc : 0);
    R->pass = NULL;
    if (st) {
        cm_diag(R->snap.where, R->snap.line, "report: the recording could not be read through");
        return -1;
    }
    return report_tables(R);
}

int cm_report(cm_session *s, const char *where, long line)
{
    struct report *R = calloc(1, sizeof *R);
    if (!R) {
        cm_diag(where, line, "report: out of memory");
        return -1;
    }
    R->job = (cm_job){"report", report_step, report_progress, report_free};
    R->s = s;
    R->st = s->settings;
    int st;
    if (cm_job_snap_take(&R->snap, s, "report", 1, where, line))
        goto fail;
    /* each model's decision on a baseline learned on its own statistic, else on the engine
     * file's figures (the thesis's mu_h, sigma_h) */
    R->comb_base = R->snap.base;
    if (R->comb_base.windows > 0 && R->comb_base.stat != CM_STAT_IMEP)
        cm_baseline_defaults(&s->engine, &R->comb_base);
    if (R->snap.base.windows > 0 && R->snap.base.stat != CM_STAT_DP)
        cm_baseline_defaults(&s->engine, &R->snap.base);
    for (int i = 0; i < 3; i++) {
        cm_settings one =
            s->settings;         /* the session's calibration and baseline, another estimator */
        one.ident.estimator = i; /* CM_EST_SLS, CM_EST_GE, CM_EST_LSEF */
        one.tpl.model = CM_MODEL_THESIS; /* Table 5.1 is the thesis's template */
        R->an[i] =
            cm_session_analysis(s, &one, &R->snap.base, &R->snap.cal, R->snap.wheel, where, line);
        if (!R->an[i])
            goto fail;
    }
    /* and, once commissioned, the combustion model (its own table beside 5.1) */
    R->nan = 3;
    if (R->snap.cal.comb.ok) {
        cm_settings one = s->settings;
        one.tpl.model = CM_MODEL_COMBUSTION;
        R->an[3] =
            cm_session_analysis(s, &one, &R->comb_base, &R->snap.cal, R->snap.wheel, where, line);
        if (!R->an[3])
            goto fail;
        R->nan = 4;
    }
    R->pass = cm_pass_open(s, s->recpath, 0, R->an, R->nan, collect, R->acc, &st);
    if (!R->pass) {
        cm_diag(where, line, "report: the recording could not be read through");
        goto fail;
    }
    return cm_session_start_job(s, &R->job, where, line);
fail:
    report_free(&R->job);
    return -1;
}

/* One table of the reconstruction's figures per cylinder, its decision and its errors
 * against the measured pressures, from the sums in a. */
static void recon_table(cm_session *s, const struct acc *a, int comb)
{
    const cm_engine *e = &s->engine;
    double n = (double)a->nr;
    cm_say(s, "%s", "");
    if (comb)
        cm_say(s, "Combustion model from speed alone (%ld windows, commissioned at %.0f rpm)",
               a->nr, s->calib.comb.rpm);
    else
        cm_say(s, "Table 5.1  Pressure variation dP from speed alone (%ld windows%s)", a->nr,
               s->calib.m ? ", drive-line calibration applied" : "");
    cm_say(s, "  cylinder      %s   pmax [MPa]  thpk [deg]  IMEP [MPa]%s", comb ? "heat" : "  dP",
           comb ? "  CA50 [deg]" : "");
    for (int i = 0; i < e->ncyl; i++) {
        char extra[32] = "";
        if (comb)
            snprintf(extra, sizeof extra, "   %9.2f", a->ca50[i] / n * 180 / M_PI);
        cm_say(s, "  %d %-4s     %7.4f   %9.3f   %9.2f   %9.4f%s", i + 1, e->label[i], a->dp[i] / n,
               a->pmax[i] / n / 1e6, a->thpk[i] / n * 180 / M_PI, a->imep[i] / n / 1e6, extra);
    }
    char buf[512];
    int len = snprintf(buf, sizeof buf, "  decision%s: healthy in %ld windows",
                       comb ? " on IMEP" : "", a->faults[0]);
    for (int i = 1; i <= e->ncyl; i++)
        if (a->faults[i] && len < (int)sizeof buf)
            len += snprintf(buf + len, sizeof buf - (size_t)len, ", %s faulty in %ld",
                            e->label[i - 1], a->faults[i]);
    if (a->unjudged && len < (int)sizeof buf)
        snprintf(buf + len, sizeof buf - (size_t)len,
                 ", not judged in %ld (no baseline learned with this model)", a->unjudged);
    cm_say(s, "%s", buf);
    if (!s->calib.m)
        cm_say(s, "  UNCALIBRATED (no calibrate save): pmax and IMEP of the engine file's template");
    if (a->band_mode > 0) { /* how far the figures lean on the crank's model */
        double r = a->band_mode, g = 2 * r * r / (1 - r * r);
        cm_say(s,
               "  the analysis band reaches %.0f %% of the crank's first mode (%.0f Hz, %s): "
               "each 1 %% the mode is off moves its top order's torque %.1f %%",
               100 * r, e->crank_mode_hz, s->crank_src, g);
    }
    if (a->nrp) {
        double m = (double)a->nrp;
        cm_say(s,
               "  against the measured pressures: torque RMS %.1f N m (RSR %.1f %%), "
               "pressure RMS %.3f MPa (RSR %.1f %%)",
               a->tp_rms / m, a->tp_rsr / m, a->p_rms / m / 1e6, a->p_rsr / m);
    }
}

static int report_tables(struct report *R)
{
    cm_session *s = R->s;
    struct acc *acc = R->acc;
    const char *where = R->snap.where;
    long line = R->snap.line;
    const cm_rec_counts k = R->k;
    if (acc[0].n + acc[1].n + acc[2].n + acc[0].nr == 0) {
        cm_diag(where, line, "report: no window could be analysed");
        return -1;
    }
    const cm_settings *st = &R->st;
    const char *hdr = "                                 SLS        GE      LSEF";
    cm_say(s, "crankmon report: %s, engine %s", s->recpath, s->engine_name);
    cm_say(s, "%ld cycles read, windows of %d cycle%s; derivative cut-off %g orders; %s form",
           k.cycles, st->average, st->average == 1 ? "" : "s", st->deriv_orders,
           cm_form_name(st->ident.form));
    cm_say(s, "mean speed %.1f rpm; lambda %g; gain %g", acc[2].rpm / fmax(1, (double)acc[2].n),
           st->ident.lambda, st->ident.gain);
    if (s->engine.crank_mode_hz > 0)
        cm_say(s, "crank: first mode against the flywheel %.0f Hz (%s)", s->engine.crank_mode_hz,
               s->crank_src);
    else
        cm_say(s, "crank: rigid");
    if (acc[0].n + acc[1].n + acc[2].n == 0) {
        cm_say(s, "%s", "");
        cm_say(s, "(no pressures: no identification, tables 4.1-4.3 left out)");
        goto table51;
    }
    cm_say(s, "%s", "");
    cm_say(s, "Table 4.1  Engine inertia J_E [kg m^2] (engine file: %.4f)", s->engine.je);
    cm_say(s, "%s", hdr);
#define ROW(label, expr, fmt)                                                                      \
    do {                                                                                           \
        double v_[3];                                                                              \
        for (int i = 0; i < 3; i++) {                                                              \
            const struct acc *a = &acc[i];                                                         \
            double n = (double)a->n;                                                               \
            v_[i] = a->n ? (expr) : NAN;                                                           \
            (void)n;                                                                               \
        }                                                                                          \
        cm_say(s, "  %-26s " fmt " " fmt " " fmt, label, v_[0], v_[1], v_[2]);                     \
    } while (0)
    ROW("mean over windows", a->je / n, "%9.4f");
    ROW("std over windows", sqrt(fmax(0, a->je2 / n - (a->je / n) * (a->je / n))), "%9.4f");
    ROW("within-cycle mean", a->jm / n, "%9.4f");
    ROW("within-cycle std", a->js / n, "%9.4f");
    cm_say(s, "%s", "");
    cm_say(s, "Table 4.2  Harmonic torque T_h sin(theta + gamma)");
    cm_say(s, "%s", hdr);
    ROW("T_h [N m]", hypot(a->ts, a->tc) / n, "%9.1f");
    ROW("gamma [deg]", fmod(atan2(a->tc, a->ts) * 180 / M_PI + 360, 360), "%9.1f");
    cm_say(s, "%s", "");
    cm_say(s, "Table 4.3  Velocity residual, identified model (in the analysis band)");
    cm_say(s, "%s", hdr);
    ROW("RMS [rad/s]", a->rms / n, "%9.4f");
    ROW("RSR [%]", a->rsr / n, "%9.1f");
    ROW("nominal model RMS [rad/s]", a->rms0 / n, "%9.4f");
    ROW("nominal model RSR [%]", a->rsr0 / n, "%9.1f");
#undef ROW
    for (int i = 0; i < 3; i++)
        if (acc[i].nfail)
            cm_say(s, "%s: %ld windows without an estimate", cm_est_name(i), acc[i].nfail);
table51:
    if (acc[0].nr)
        recon_table(s, &acc[0], 0);
    if (R->nan == 4 && acc[3].nr)
        recon_table(s, &acc[3], 1);
    s->reported = 1;
    return 0;
}
