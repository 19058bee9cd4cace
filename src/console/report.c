/* report.c — the thesis's chapter-4 tables for a recording: the three estimators side by
 * side, each run over the whole recording with the session's other settings. */
#include <math.h>
#include <string.h>

#include "console/commands.h"
#include "io/diag.h"

struct acc {
    long n, nfail;
    double je, je2, jm, js, ts, tc, rms, rsr, rms0, rsr0, rpm;
    long ncyc;
};

static int collect(void *ctx, int which, const cm_result *r, const cm_cycle *last)
{
    (void)last;
    struct acc *a = (struct acc *)ctx + which;
    if (r->estimator < 0)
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

int cm_report(cm_session *s, const char *where, long line)
{
    cm_analysis *an[3] = {NULL, NULL, NULL};
    struct acc acc[3];
    memset(acc, 0, sizeof acc);
    int status = 0;
    for (int i = 0; i < 3; i++) {
        cm_settings st = s->settings;
        st.ident.estimator = i; /* CM_EST_SLS, CM_EST_GE, CM_EST_LSEF */
        an[i] = cm_analysis_alloc(&s->engine);
        if (!an[i] || cm_analysis_set(an[i], &st)) {
            cm_diag(where, line, "report: cannot set up the analysis");
            status = -1;
            goto out;
        }
    }
    cm_rec_counts k;
    if (cm_session_run(s, an, 3, collect, acc, &k)) {
        cm_diag(where, line, "report: the recording could not be read through");
        status = -1;
        goto out;
    }
    if (acc[0].n + acc[1].n + acc[2].n == 0) {
        cm_diag(where, line, "report: no window with pressures: identification needs them");
        status = -1;
        goto out;
    }
    const cm_settings *st = &s->settings;
    const char *hdr = "                                 SLS        GE      LSEF";
    cm_say(s, "crankmon report: %s, engine %s", s->recpath, s->engine_name);
    cm_say(s, "%ld cycles read, windows of %d cycle%s; derivative cut-off %g orders; %s form",
           k.cycles, st->average, st->average == 1 ? "" : "s", st->deriv_orders,
           cm_form_name(st->ident.form));
    cm_say(s, "mean speed %.1f rpm; lambda %g; gain %g", acc[2].rpm / fmax(1, (double)acc[2].n),
           st->ident.lambda, st->ident.gain);
    cm_say(s, "%s", "");
    cm_say(s, "Table 4.1  Engine inertia J_E [kg m^2] (engine file: %.4f)", s->engine.je);
    cm_say(s, "%s", hdr);
#define ROW(label, expr, fmt)                                                                   \
    do {                                                                                        \
        double v_[3];                                                                           \
        for (int i = 0; i < 3; i++) {                                                           \
            const struct acc *a = &acc[i];                                                      \
            double n = (double)a->n;                                                            \
            v_[i] = a->n ? (expr) : NAN;                                                        \
            (void)n;                                                                            \
        }                                                                                       \
        cm_say(s, "  %-26s " fmt " " fmt " " fmt, label, v_[0], v_[1], v_[2]);                  \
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
    s->reported = 1;
out:
    for (int i = 0; i < 3; i++)
        cm_analysis_free(an[i]);
    return status;
}
