/* test_ident.c — the three estimators against known answers: exact recovery of J_E and the
 * harmonic torque on noise-free data made by the forward model, the memory of lsef, and the
 * convergence of the gradient estimator. */
#include <gsl/gsl_errno.h>

#include "check.h"
#include "lib/analysis.h"
#include "lib/deriv.h"
#include "lib/geometry.h"
#include "lib/ident.h"
#include "lib/model.h"

static const cm_engine *g_e;

/* peaked pressure pulses after each TDC, as a template would give [Pa] */
static void pressures(const cm_engine *e, double *p, int np)
{
    for (int i = 0; i < e->ncyl; i++)
        for (int j = 0; j < np; j++) {
            double s = sin((j * e->pstep - e->phase[i] - 0.12) / (e->strokes == 4 ? 4 : 2));
            p[(size_t)i * np + j] = 11e6 / (30.25 * s * s + 1) - 0.45e6;
        }
}

/* The noise-free periodic speed w[cycle teeth] [rad/s] of a known engine at omega0
 * [rad/s]: J_E je [kg m^2], Delta T = th sin(theta + gam) [N m, rad], under the pulses
 * p[ncyl * points] [Pa] of pressures(), which it fills. */
static void known_speed(const cm_engine *e, double je, double th, double gam, double omega0,
                        double *p, double *w, const char *name)
{
    int np = cm_engine_cycle_points(e);
    double *tq = malloc((size_t)np * sizeof *tq);
    pressures(e, p, np);
    cm_gas_torque_table(e, p, (size_t)np, tq);
    cm_fwd *f = cm_fwd_alloc(e);
    cm_fwd_params truth = {je, e->b, th * cos(gam), th * sin(gam)};
    cm_fwd_result fr;
    CHECK(cm_fwd_set_torque_table(f, tq, (size_t)np) == 0 &&
              cm_fwd_periodic(f, &truth, omega0, w, &fr) == 0,
          "%s: forward model", name);
    cm_fwd_free(f);
    free(tq);
}

/* noise-free recording of a known engine: J_E = 4.5, Delta T = 300 sin(theta + 40 deg);
 * f1 > 0: read on the flywheel of a crank of that first mode [Hz]; analysed with the
 * engine file's crank_mode_Hz = fa */
static void recovery2(const cm_engine *e0, double f1, double fa, int est, int form, int bounded,
                      const char *name)
{
    cm_engine eng = *e0;
    eng.crank_mode_hz = fa;
    const cm_engine *e = &eng;
    g_e = e;
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e);
    double *p = malloc((size_t)np * e->ncyl * sizeof *p);
    double *w = malloc((size_t)nt * sizeof *w);
    const double je = 4.5, th = 300, gam = 40 * M_PI / 180, omega0 = 125.66; /* 1200 rpm */
    known_speed(e, je, th, gam, omega0, p, w, name);
    if (f1 > 0) /* read at the flywheel, to the highest order one spring holds for */
        CHECK(cm_flywheel_teeth(e, f1, omega0, w) == 0, "%s: read at the flywheel", name);
    cm_analysis *a = cm_analysis_alloc(e);
    cm_settings s = *cm_analysis_settings(a);
    s.ident.estimator = est;
    s.ident.form = form;
    s.ident.lsef_bounded = bounded;
    s.deriv_orders = fmin(30, e->teeth / 2 - 1); /* noise-free: keep the orders there are */
    CHECK(cm_analysis_set(a, &s) == 0, "%s: settings", name);
    cm_result r = {0};
    for (int c = 0; c < 40; c++)
        cm_analysis_cycle(a, c, w, NULL, p, 1200, &r);
    char what[160];
    if (f1 != fa) { /* the rigid model on a flexible crank: J_E (f / f1)^2 low */
        CHECK(r.je > 0.95 * je && r.je < 0.985 * je, "%s: J_E %.4f is 1.5-5 %% low", name, r.je);
        goto out;
    }
    snprintf(what, sizeof what, "%s: J_E [kg m^2] within 0.5 %%", name);
    CHECK_NEAR(r.je, je, 0.005 * je, what);
    snprintf(what, sizeof what, "%s: T_h [N m] within 2 %%", name);
    CHECK_NEAR(r.th, th, 0.02 * th, what);
    snprintf(what, sizeof what, "%s: gamma [deg] within 1 deg", name);
    CHECK_NEAR(r.gamma_deg, 40, 1, what);
    snprintf(what, sizeof what, "%s: identified model residual [rad/s]", name);
    CHECK_NEAR(r.dw_rms, 0, 2e-4, what);
    CHECK(r.dw0_rms > 10 * r.dw_rms,
          "%s: the nominal model (J_E 4.004, no Delta T) is worse: "
          "%.3g vs %.3g rad/s",
          name, r.dw0_rms, r.dw_rms);
out:
    cm_analysis_free(a);
    free(p);
    free(w);
}

static void recovery(const cm_engine *e, double f1, int est, int form, int bounded,
                     const char *name)
{
    recovery2(e, f1, f1, est, form, bounded, name);
}

/* exact synthetic rows y = J x - ts sin - tc cos - c0 (torque form) */
static void rows(int n, double je, double *theta, double *x, double *y)
{
    for (int k = 0; k < n; k++) {
        theta[k] = 2 * M_PI * (k + 0.5) / n;
        x[k] = 150 * sin(6 * theta[k] + 0.3) + 40 * cos(12 * theta[k]) + 20 * sin(theta[k]);
        y[k] = je * x[k] - 50 * sin(theta[k]) - 20 * cos(theta[k]) + 990;
    }
}

static void lsef_memory(const cm_engine *e)
{
    enum { N = 118 };
    double theta[N], x[N], y[N];
    cm_ident *id = cm_ident_alloc(e, N);
    cm_ident_settings s = *cm_ident_get(id);
    s.estimator = CM_EST_LSEF;
    s.form = CM_FORM_TORQUE;
    s.lambda = 0.98; /* memory 50 samples */
    cm_ident_set(id, &s);
    cm_ident_result r;
    rows(N, 4.0, theta, x, y);
    for (int c = 0; c < 10; c++)
        cm_ident_cycle(id, theta, x, y, &r);
    CHECK_NEAR(r.je, 4.0, 1e-6, "lsef before the step [kg m^2]");
    /* step J_E 4.0 -> 4.5 and follow it sample by sample over 3 cycles */
    rows(N, 4.5, theta, x, y);
    double traj[3 * N];
    for (int c = 0; c < 3; c++) {
        cm_ident_cycle(id, theta, x, y, &r);
        memcpy(traj + c * N, cm_ident_trajectory(id), sizeof(double) * N);
    }
    double mem = 1 / (1 - s.lambda);
    double f1 = (traj[(int)mem - 1] - 4.0) / 0.5, f4 = (traj[(int)(4 * mem) - 1] - 4.0) / 0.5;
    CHECK(f1 > 0.3 && f1 < 0.95, "lsef after 1/(1-lambda) samples: %.2f of the step (0.3-0.95)",
          f1);
    CHECK(f4 > 0.95, "lsef after 4/(1-lambda) samples: %.3f of the step (> 0.95)", f4);
    /* 354 samples are 7 memories: 0.5 exp(-7) = 5e-4 of the step may remain */
    CHECK_NEAR(r.je, 4.5, 2e-3, "lsef after the step [kg m^2]");
    /* lambda = 1: no forgetting, the step is followed only slowly */
    s.lambda = 1.0;
    cm_ident_set(id, &s);
    cm_ident_reset(id);
    rows(N, 4.0, theta, x, y);
    for (int c = 0; c < 10; c++)
        cm_ident_cycle(id, theta, x, y, &r);
    rows(N, 4.5, theta, x, y);
    cm_ident_cycle(id, theta, x, y, &r);
    double fn = (r.je - 4.0) / 0.5;
    CHECK(fn < 0.2, "lambda 1 remembers everything: %.2f of the step after a cycle", fn);
    cm_ident_free(id);
}

static void ge_convergence(const cm_engine *e)
{
    enum { N = 118 };
    double theta[N], x[N], y[N];
    cm_ident *id = cm_ident_alloc(e, N);
    cm_ident_settings s = *cm_ident_get(id);
    s.estimator = CM_EST_GE;
    s.form = CM_FORM_TORQUE;
    cm_ident_set(id, &s);
    rows(N, 5.0, theta, x, y); /* 25 % away from the engine file's J_E */
    cm_ident_result r;
    double first = NAN;
    for (int c = 0; c < 60; c++) {
        cm_ident_cycle(id, theta, x, y, &r);
        if (c == 0)
            first = r.je;
    }
    CHECK(fabs(first - 5.0) > 0.01, "ge starts away from the answer (%.3f)", first);
    CHECK_NEAR(r.je, 5.0, 0.005 * 5.0, "ge converges for its default gain [kg m^2]");
    CHECK_NEAR(r.th, hypot(50, 20), 0.02 * hypot(50, 20), "ge T_h [N m]");
    cm_ident_free(id);
}

/* a change of form is another regression (its own scale and starting point): the estimator
 * starts again, and its next cycle is that of a fresh one */
static void form_change(const cm_engine *e)
{
    enum { N = 118 };
    double theta[N], x[N], y[N];
    cm_ident *id = cm_ident_alloc(e, N), *fresh = cm_ident_alloc(e, N);
    cm_ident_settings s = *cm_ident_get(id);
    s.estimator = CM_EST_GE;
    s.form = CM_FORM_TORQUE;
    cm_ident_set(id, &s);
    rows(N, 5.0, theta, x, y);
    cm_ident_result r, rf;
    for (int c = 0; c < 20; c++)
        cm_ident_cycle(id, theta, x, y, &r);
    s.form = CM_FORM_ENERGY;
    cm_ident_set(id, &s);
    cm_ident_set(fresh, &s);
    rows(N, 4.2, theta, x, y);
    cm_ident_cycle(id, theta, x, y, &r);
    cm_ident_cycle(fresh, theta, x, y, &rf);
    CHECK(r.ok && rf.ok, "ge after a change of form: estimates");
    CHECK_NEAR(r.je, rf.je, 1e-12 * rf.je, "ge after torque -> energy form: J_E as a fresh start");
    CHECK_NEAR(r.th, rf.th, 1e-9, "ge after torque -> energy form: T_h as a fresh start [N m]");
    cm_ident_free(id);
    cm_ident_free(fresh);
}

static void ill_posed(const cm_engine *e)
{
    enum { N = 118 };
    double theta[N], x[N], y[N];
    cm_ident *id = cm_ident_alloc(e, N);
    cm_ident_settings s = *cm_ident_get(id);
    s.estimator = CM_EST_SLS;
    s.form = CM_FORM_TORQUE;
    cm_ident_set(id, &s);
    rows(N, 4.0, theta, x, y);
    cm_ident_result r;
    cm_ident_cycle(id, theta, x, y, &r);
    CHECK(r.ok && r.rcond > 0.01, "sls: well posed (rcond %.3g)", r.rcond);
    for (int k = 0; k < N; k++)
        x[k] = 0; /* the speed does not fluctuate: J_E is not observable */
    cm_ident_cycle(id, theta, x, y, &r);
    CHECK(!r.ok && isnan(r.je) && r.why, "sls: an ill-posed window is refused, not printed");
    cm_ident_free(id);
}

/* The rows of tooth intervals a cycle marks filled in (a lost tooth the reader filled) take
 * no part: invented values there give the answer of clean ones, to rounding; unmarked,
 * they spoil it. */
static void filled_rows(const cm_engine *e)
{
    enum { N = 120 };
    double theta[N], x[N], y[N];
    unsigned char f[N] = {0};
    cm_ident *id = cm_ident_alloc(e, N);
    cm_ident_settings s = *cm_ident_get(id);
    s.estimator = CM_EST_SLS;
    s.form = CM_FORM_TORQUE;
    cm_ident_set(id, &s);
    cm_ident_result clean, spoiled, unmarked;
    rows(N, 4.5, theta, x, y);
    f[17] = f[18] = 1;
    cm_ident_set_skip(id, f);
    cm_ident_cycle(id, theta, x, y, &clean);
    y[17] += 5e4, x[18] *= 3;
    cm_ident_reset(id);
    cm_ident_cycle(id, theta, x, y, &spoiled);
    cm_ident_reset(id);
    cm_ident_set_skip(id, NULL); /* the engine's pattern: none on this wheel */
    cm_ident_cycle(id, theta, x, y, &unmarked);
    CHECK_NEAR(clean.je, 4.5, 1e-9, "filled rows: J_E from the rest exact");
    CHECK_NEAR(spoiled.je, clean.je, 1e-9, "filled rows: invented values change nothing");
    CHECK(fabs(unmarked.je - 4.5) > 0.01, "filled rows: unmarked, they spoil J_E (%.4f)",
          unmarked.je);
    cm_ident_free(id);
}

/* The analysis skips what the cycle marks: marks of a 60-2 wheel's filled intervals on an
 * engine file without the pattern give the very J_E of the engine file with it (the
 * pattern's default), and a mark more (a lost tooth) changes the rows. */
static void filled_marks(const cm_engine *e4)
{
    cm_engine eg = *e4;
    eg.nmissing = 2;
    eg.missing[0] = 58;
    eg.missing[1] = 59;
    int nt = cm_engine_cycle_teeth(e4), np = cm_engine_cycle_points(e4);
    double *p = malloc((size_t)np * e4->ncyl * sizeof *p), *tq = malloc((size_t)np * sizeof *tq);
    double *w = malloc((size_t)nt * sizeof *w);
    unsigned char *f = calloc((size_t)nt, 1);
    pressures(e4, p, np);
    cm_gas_torque_table(e4, p, (size_t)np, tq);
    cm_fwd *fw = cm_fwd_alloc(e4);
    cm_fwd_params truth = {4.5, e4->b, 100, 50};
    cm_fwd_result fr;
    CHECK(cm_fwd_set_torque_table(fw, tq, (size_t)np) == 0 &&
              cm_fwd_periodic(fw, &truth, 125.66, w, &fr) == 0,
          "filled marks: forward model");
    for (int k = 0; k < nt; k++)
        f[k] = (unsigned char)cm_engine_interval_filled(&eg, k);
    double je[3];
    for (int run = 0; run < 3; run++) {
        cm_analysis *a = cm_analysis_alloc(run == 0 ? &eg : e4);
        cm_settings s = *cm_analysis_settings(a);
        s.ident.estimator = CM_EST_SLS;
        cm_analysis_set(a, &s);
        if (run == 2)
            f[20] = f[21] = 1;
        cm_result r = {0};
        cm_analysis_cycle(a, 0, w, run == 0 ? NULL : f, p, 1200, &r);
        je[run] = r.je;
        cm_analysis_free(a);
    }
    CHECK(fabs(je[1] - je[0]) <= 1e-12 * je[0],
          "filled marks: the cycle's marks skip as the pattern does (%.12g, %.12g)", je[1], je[0]);
    CHECK(je[2] != je[1] && fabs(je[2] - 4.5) < 0.02 * 4.5,
          "filled marks: a lost tooth's marks take two more rows out (J_E %.6f, %.6f)", je[2],
          je[1]);
    cm_fwd_free(fw);
    free(p);
    free(tq);
    free(w);
    free(f);
}

/* A drifting mean speed (crankmon-model(7), DERIVATIVE OF THE MEASURED SPEED): the periodic speed
 * of a known engine plus a ramp of 0.05 rad/s per cycle. A window's speed comes out as the periodic
 * one, its mean raised by the ramp's at mid-window, to rounding: the drift would otherwise reach
 * the reconstruction as a sawtooth at the wrap. A window of one cycle takes the drift from the
 * cycle before; after a reset it has none to take and keeps the ramp. */
static void drift(const cm_engine *e)
{
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e);
    double *p = malloc((size_t)np * e->ncyl * sizeof *p);
    double *w = malloc((size_t)nt * sizeof *w), *wr = malloc((size_t)nt * sizeof *wr);
    known_speed(e, 4.5, 0, 0, 125.66, p, w, "drift");
    const double slope = 0.05; /* [rad/s per cycle] */
    for (int avg = 10; avg >= 1; avg -= 9) {
        cm_analysis *a = cm_analysis_alloc(e);
        cm_settings s = *cm_analysis_settings(a);
        s.average = avg;
        CHECK(cm_analysis_set(a, &s) == 0, "drift: settings");
        cm_result r;
        double worst = 0, worst_raw = 0;
        for (int c = 0; c < 20; c++) {
            for (int k = 0; k < nt; k++)
                wr[k] = w[k] + slope * (c + (k + 0.5) / nt);
            if (cm_analysis_cycle(a, c, wr, NULL, NULL, 1200, &r) != 1 || c < 10)
                continue;
            /* the window's mid-point, cycles c - avg + 1 .. c */
            double mid = slope * (c - (avg - 1) / 2.0);
            const double *m = cm_analysis_measured_speed(a);
            for (int k = 0; k < nt; k++) {
                worst = fmax(worst, fabs(m[k] - (w[k] + mid + 0.5 * slope)));
                worst_raw = fmax(worst_raw, fabs(wr[k] - (w[k] + slope * c + 0.5 * slope)));
            }
        }
        CHECK(worst < 1e-9, "drift, windows of %d: the periodic speed, to %.2g rad/s (raw %.2g)",
              avg, worst, worst_raw);
        if (avg == 1) { /* after a reset, the first cycle has no cycle before it */
            cm_analysis_reset(a);
            for (int k = 0; k < nt; k++)
                wr[k] = w[k] + slope * (20 + (k + 0.5) / nt);
            cm_analysis_cycle(a, 20, wr, NULL, NULL, 1200, &r); /* the next cycle's number */
            const double *m = cm_analysis_measured_speed(a);
            CHECK(fabs(m[nt - 1] - m[0] - (wr[nt - 1] - wr[0])) < 1e-12,
                  "drift: after a reset, a lone cycle is taken as it is");
        }
        cm_analysis_free(a);
    }
    free(p), free(w), free(wr);
}

int main(void)
{
    gsl_set_error_handler_off();
    cm_engine e, e4;
    check_load_engine("ddc-6v92ta", &e);
    check_load_engine("inline6-4s", &e4);
    const char *en[] = {"sls", "ge", "lsef"};
    const char *fn[] = {"speed", "energy", "torque"};
    for (int est = 0; est < 3; est++)
        for (int form = 0; form < 3; form++) {
            char name[64];
            snprintf(name, sizeof name, "%s, %s form", en[est], fn[form]);
            recovery(&e, 0, est, form, 0, name);
            /* a flexible crank: its first mode at 800 Hz puts the rigid J_E 2.3 % low at
             * the firing frequency and 9 % at twice that */
            snprintf(name, sizeof name, "%s, %s form, crank mode 800 Hz", en[est], fn[form]);
            recovery(&e, 800, est, form, 0, name);
        }
    recovery(&e, 0, CM_EST_LSEF, CM_FORM_SPEED, 1, "lsef bounded-gain form");
    recovery(&e4, 0, CM_EST_LSEF, CM_FORM_SPEED, 0, "lsef, four-stroke");
    recovery(&e4, 0, CM_EST_SLS, CM_FORM_TORQUE, 0, "sls, four-stroke, torque form");
    recovery(&e4, 800, CM_EST_SLS, CM_FORM_SPEED, 0, "sls, four-stroke, crank mode 800 Hz");
    /* and the mode ignored: the rigid model's J_E on a flexible crank is too low */
    recovery2(&e, 800, 0, CM_EST_SLS, CM_FORM_SPEED, 0, "sls, crank mode 800 Hz ignored");
    lsef_memory(&e);
    ge_convergence(&e);
    ill_posed(&e);
    form_change(&e);
    filled_rows(&e);
    filled_marks(&e4);
    drift(&e);
    return check_summary("test_ident");
}
