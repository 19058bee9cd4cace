/* test_model.c — the forward model against exact answers: conservation of energy with no
 * torque, the energy integral with omega-independent torque, the periodic steady state. */
#include <gsl/gsl_errno.h>

#include "check.h"
#include "lib/geometry.h"
#include "lib/model.h"
#include "lib/stats.h"

static double zero_torque(double theta, void *ctx)
{
    (void)theta;
    (void)ctx;
    return 0.0;
}

/* T = A sin 3t + B cos t + C, with an exact integral. */
static const double A = 800, B = -300, C = 150;
static double harm_torque(double t, void *ctx)
{
    (void)ctx;
    return A * sin(3 * t) + B * cos(t) + C;
}
static double harm_integral(double t0, double t1)
{
    return -A / 3 * (cos(3 * t1) - cos(3 * t0)) + B * (sin(t1) - sin(t0)) + C * (t1 - t0);
}

/* A gas-like torque: each cylinder a peaked pulse after its TDC. */
static const cm_engine *g_e;
static double pulse_torque(double t, void *ctx)
{
    (void)ctx;
    double p[CM_MAX_CYL];
    for (int i = 0; i < g_e->ncyl; i++) {
        double psi = t - g_e->phase[i] - 0.12;
        double s = sin(psi / (g_e->strokes == 4 ? 4 : 2));
        p[i] = 11e6 / (30.25 * s * s + 1) - 0.45e6;
    }
    return cm_gas_torque_at(g_e, t, p);
}

static void energy_tests(const cm_engine *e)
{
    cm_fwd *f = cm_fwd_alloc(e);
    int nt = cm_engine_cycle_teeth(e);
    double *xe = malloc((size_t)(nt + 1) * sizeof *xe);
    cm_fwd_params p = cm_fwd_params_nominal(e);
    p.b = 0;
    double x0 = 125.7 * 125.7, dt = 2 * M_PI / e->teeth;

    /* no torque at all: E = J x / 2 constant */
    cm_fwd_set_torque_fn(f, zero_torque, NULL);
    CHECK(cm_fwd_integrate(f, &p, x0, 0.0, xe, NULL) == 0, "integrate (zero torque)");
    double J0, worst = 0;
    cm_inertia_at(e, p.je, e->tooth0, &J0, NULL);
    for (int k = 0; k <= nt; k++) {
        double J;
        cm_inertia_at(e, p.je, e->tooth0 + k * dt, &J, NULL);
        worst = fmax(worst, fabs(J * xe[k] - J0 * x0) / (J0 * x0));
    }
    CHECK(worst <= 1e-9, "energy with zero torque varies by %.3g > 1e-9 (relative)", worst);

    /* omega-independent torque: E(theta) = E(0) + integral of T */
    cm_fwd_set_torque_fn(f, harm_torque, NULL);
    double tl = -C;
    CHECK(cm_fwd_integrate(f, &p, x0, tl, xe, NULL) == 0, "integrate (harmonic torque)");
    worst = 0;
    for (int k = 0; k <= nt; k++) {
        double J, t = e->tooth0 + k * dt;
        cm_inertia_at(e, p.je, t, &J, NULL);
        double E = 0.5 * J0 * x0 + harm_integral(e->tooth0, t) + tl * (t - e->tooth0);
        worst = fmax(worst, fabs(0.5 * J * xe[k] - E) / E);
    }
    CHECK(worst <= 1e-8, "ODE vs energy integral: %.3g > 1e-8 (relative)", worst);
    free(xe);
    cm_fwd_free(f);
}

static void periodic_tests(const cm_engine *e, const char *name)
{
    g_e = e;
    cm_fwd *f = cm_fwd_alloc(e);
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e);
    double *w = malloc((size_t)nt * sizeof *w), *w2 = malloc((size_t)nt * sizeof *w2);
    double *xe = malloc((size_t)(nt + 1) * sizeof *xe);
    double *tq = malloc((size_t)np * sizeof *tq);
    cm_fwd_params p = cm_fwd_params_nominal(e);
    p.ts = 60 * cos(210 * M_PI / 180);
    p.tc = 60 * sin(210 * M_PI / 180);
    cm_fwd_result r;
    double w0 = 125.66;
    char what[128];

    cm_fwd_set_torque_fn(f, pulse_torque, NULL);
    int rc = cm_fwd_periodic(f, &p, w0, w, &r);
    CHECK(rc == 0, "%s: periodic solution, status %d", name, rc);
    snprintf(what, sizeof what, "%s: periodicity x(end) - x(0) [rad^2/s^2]", name);
    CHECK_NEAR(r.xend, r.x0, 1e-9 * r.x0, what);
    snprintf(what, sizeof what, "%s: mean tooth speed [rad/s]", name);
    CHECK_NEAR(cm_mean(w, (size_t)nt), w0, 1e-9 * w0, what);
    CHECK(r.iterations <= 8, "%s: %d Newton iterations > 8", name, r.iterations);
    /* the load closes the work: mean torque minus friction at about omega0 */
    double mean = 0;
    for (int j = 0; j < 3600; j++)
        mean += pulse_torque(e->tooth0 + cm_engine_cycle_angle(e) * j / 3600, NULL) / 3600;
    snprintf(what, sizeof what, "%s: load = mean gas torque - b omega0 [N m]", name);
    CHECK_NEAR(-r.tl, mean - p.b * w0, 0.5, what);
    CHECK(cm_std(w, (size_t)nt) > 0.01, "%s: the speed fluctuates (std %.3g)", name,
          cm_std(w, (size_t)nt));

    /* re-integrating from the solution gives the same speeds */
    CHECK(cm_fwd_integrate(f, &p, r.x0, r.tl, xe, w2) == 0, "%s: re-integrate", name);
    double worst = 0;
    for (int k = 0; k < nt; k++)
        worst = fmax(worst, fabs(w2[k] - w[k]));
    CHECK(worst <= 1e-9, "%s: re-integration differs by %.3g rad/s", name, worst);

    /* the tabulated torque on the 0.5-degree grid gives the same answer as the function */
    for (int j = 0; j < np; j++)
        tq[j] = pulse_torque(j * e->pstep, NULL);
    CHECK(cm_fwd_set_torque_table(f, tq, (size_t)np) == 0, "%s: torque table", name);
    CHECK(cm_fwd_periodic(f, &p, w0, w2, &r) == 0, "%s: periodic from table", name);
    worst = 0;
    for (int k = 0; k < nt; k++)
        worst = fmax(worst, fabs(w2[k] - w[k]));
    CHECK(worst <= 1e-4, "%s: table vs exact torque: %.3g rad/s > 1e-4", name, worst);
    CHECK(cm_fwd_set_torque_table(f, tq, (size_t)np - 1) != 0, "%s: wrong table size refused",
          name);

    /* friction makes no difference to periodicity, and a bad speed is refused */
    CHECK(cm_fwd_periodic(f, &p, -1.0, w2, &r) != 0, "%s: negative speed refused", name);
    CHECK(cm_fwd_periodic(f, &p, NAN, w2, &r) != 0, "%s: NaN speed refused", name);
    free(w);
    free(w2);
    free(xe);
    free(tq);
    cm_fwd_free(f);
}

int main(void)
{
    gsl_set_error_handler_off();
    cm_engine e, e4;
    check_load_engine("ddc-6v92ta", &e);
    check_load_engine("inline6-4s", &e4);
    energy_tests(&e);
    energy_tests(&e4);
    periodic_tests(&e, "6V-92TA");
    periodic_tests(&e4, "inline-six four-stroke");
    return check_summary("test_model");
}
