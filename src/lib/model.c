/* model.c — periodic steady state of the rigid-crankshaft model (crankmon-model(7)). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_interp.h>
#include <gsl/gsl_odeiv2.h>

#include "geometry.h"
#include "model.h"
#include "stats.h"

/* State: x, dx/dx0, dx/dtl, q = integral dtheta/omega, dq/dx0, dq/dtl. */
#define NSTATE 6
#define SUBSTEPS 2

struct cm_fwd {
    const cm_engine *e;
    int nteeth;
    double dtooth; /* rad */
    /* torque table, periodic cubic spline over np + 1 knots: tq0 as given, ty with the
     * harmonic torque of the current parameters added */
    size_t np;
    double *ta, *ty, *tq0;
    double ts, tc; /* harmonic torque in ty */
    gsl_interp *interp;
    gsl_interp_accel *acc;
    /* J(theta) - J_E and K(theta), engine-only, on the same knots: the right-hand side then
     * costs three spline evaluations and no trigonometry */
    double *gj, *gk;
    gsl_interp *ij, *ik;
    /* the three splines again as value and slope at each knot: on the uniform grid the
     * right-hand side evaluates each as the Hermite cubic of its interval, which is the
     * spline itself, without a search or a call */
    double *dty, *dgj, *dgk, h, cyc;
    cm_torque_fn fn;
    void *ctx;
    /* ODE */
    const cm_fwd_params *p;
    double tl;
    gsl_odeiv2_system sys;
    gsl_odeiv2_step *step;
    double *qe; /* q and sensitivities at the tooth edges: 3 * (nteeth + 1) */
};

static double wrap(const cm_fwd *f, double theta)
{
    double cyc = f->ta[f->np];
    double th = fmod(theta, cyc);
    return th < 0 ? th + cyc : th;
}

/* Knot slopes of a periodic spline (n + 1 knots, the last the first again). */
static void slopes(const gsl_interp *in, const double *xa, const double *ya, size_t n,
                   gsl_interp_accel *acc, double *d)
{
    for (size_t j = 0; j < n; j++)
        d[j] = gsl_interp_eval_deriv(in, xa, ya, xa[j], acc);
    d[n] = d[0];
}

/* Hermite cubics of interval j at u in [0, 1) for three tabulated functions at once. */
static inline double hermite(const double *y, const double *d, size_t j, double u, double h)
{
    double u2 = u * u, u3 = u2 * u;
    return (2 * u3 - 3 * u2 + 1) * y[j] + (u3 - 2 * u2 + u) * h * d[j] +
           (-2 * u3 + 3 * u2) * y[j + 1] + (u3 - u2) * h * d[j + 1];
}

static double ext_torque(cm_fwd *f, double theta)
{
    if (f->fn)
        return f->fn(theta, f->ctx) + f->p->ts * sin(theta) + f->p->tc * cos(theta);
    return gsl_interp_eval(f->interp, f->ta, f->ty, wrap(f, theta), f->acc);
}

static int rhs(double theta, const double y[], double dydt[], void *params)
{
    cm_fwd *f = params;
    double x = y[0];
    if (!(x > 0.0) || !isfinite(x))
        return GSL_EBADFUNC;
    double w = sqrt(x);
    double q = theta / f->h;
    double fl = floor(q);
    double u = q - fl;
    long jj = (long)fl % (long)f->np;
    if (jj < 0)
        jj += (long)f->np;
    size_t j = (size_t)jj;
    double J = f->p->je + hermite(f->gj, f->dgj, j, u, f->h);
    double K = hermite(f->gk, f->dgk, j, u, f->h);
    double text = f->fn ? ext_torque(f, theta) : hermite(f->ty, f->dty, j, u, f->h);
    double T = text + f->tl - f->p->b * w;
    double dfdx = 2.0 * (-f->p->b / (2.0 * w) - K) / J;
    double dqdx = -0.5 / (x * w);
    dydt[0] = 2.0 * (T - K * x) / J;
    dydt[1] = dfdx * y[1];
    dydt[2] = dfdx * y[2] + 2.0 / J;
    dydt[3] = 1.0 / w;
    dydt[4] = dqdx * y[1];
    dydt[5] = dqdx * y[2];
    return GSL_SUCCESS;
}

cm_fwd *cm_fwd_alloc(const cm_engine *e)
{
    cm_fwd *f = calloc(1, sizeof *f);
    if (!f)
        return NULL;
    f->e = e;
    f->nteeth = cm_engine_cycle_teeth(e);
    f->dtooth = 2.0 * M_PI / e->teeth;
    f->np = (size_t)cm_engine_cycle_points(e);
    f->ta = malloc((f->np + 1) * sizeof *f->ta);
    f->ty = calloc(f->np + 1, sizeof *f->ty);
    f->tq0 = calloc(f->np + 1, sizeof *f->tq0);
    f->gj = malloc((f->np + 1) * sizeof *f->gj);
    f->gk = malloc((f->np + 1) * sizeof *f->gk);
    f->dty = calloc(f->np + 1, sizeof *f->dty);
    f->dgj = malloc((f->np + 1) * sizeof *f->dgj);
    f->dgk = malloc((f->np + 1) * sizeof *f->dgk);
    f->qe = malloc(3 * ((size_t)f->nteeth + 1) * sizeof *f->qe);
    f->interp = gsl_interp_alloc(gsl_interp_cspline_periodic, f->np + 1);
    f->ij = gsl_interp_alloc(gsl_interp_cspline_periodic, f->np + 1);
    f->ik = gsl_interp_alloc(gsl_interp_cspline_periodic, f->np + 1);
    f->acc = gsl_interp_accel_alloc();
    f->sys = (gsl_odeiv2_system){rhs, NULL, NSTATE, f};
    f->step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, NSTATE);
    if (!f->step || !f->ta || !f->ty || !f->tq0 || !f->gj || !f->gk || !f->dty || !f->dgj ||
        !f->dgk || !f->qe || !f->interp || !f->ij || !f->ik || !f->acc) {
        cm_fwd_free(f);
        return NULL;
    }
    cm_inertia_grid(e, (int)f->np + 1, f->ta, f->gj, f->gk);
    f->ta[f->np] = cm_engine_cycle_angle(e);
    f->gj[f->np] = f->gj[0];
    f->gk[f->np] = f->gk[0];
    if (gsl_interp_init(f->interp, f->ta, f->ty, f->np + 1) != GSL_SUCCESS ||
        gsl_interp_init(f->ij, f->ta, f->gj, f->np + 1) != GSL_SUCCESS ||
        gsl_interp_init(f->ik, f->ta, f->gk, f->np + 1) != GSL_SUCCESS) {
        cm_fwd_free(f);
        return NULL;
    }
    f->cyc = cm_engine_cycle_angle(e);
    f->h = f->cyc / (double)f->np;
    slopes(f->ij, f->ta, f->gj, f->np, f->acc, f->dgj);
    slopes(f->ik, f->ta, f->gk, f->np, f->acc, f->dgk);
    return f;
}

void cm_fwd_free(cm_fwd *f)
{
    if (!f)
        return;
    if (f->step)
        gsl_odeiv2_step_free(f->step);
    if (f->interp)
        gsl_interp_free(f->interp);
    if (f->ij)
        gsl_interp_free(f->ij);
    if (f->ik)
        gsl_interp_free(f->ik);
    free(f->tq0);
    free(f->gj);
    free(f->gk);
    free(f->dty);
    free(f->dgj);
    free(f->dgk);
    if (f->acc)
        gsl_interp_accel_free(f->acc);
    free(f->ta);
    free(f->ty);
    free(f->qe);
    free(f);
}

cm_fwd_params cm_fwd_params_nominal(const cm_engine *e)
{
    return (cm_fwd_params){e->je, e->b, 0.0, 0.0};
}

/* Build the spline of the tabulated torque plus the harmonic torque ts sin + tc cos. */
static int build_torque(cm_fwd *f, double ts, double tc)
{
    for (size_t j = 0; j < f->np; j++)
        f->ty[j] = f->tq0[j] + ts * sin(f->ta[j]) + tc * cos(f->ta[j]);
    f->ty[f->np] = f->ty[0];
    f->ts = ts;
    f->tc = tc;
    gsl_interp_accel_reset(f->acc);
    if (gsl_interp_init(f->interp, f->ta, f->ty, f->np + 1) != GSL_SUCCESS)
        return CM_FWD_EFAIL;
    slopes(f->interp, f->ta, f->ty, f->np, f->acc, f->dty);
    return CM_FWD_OK;
}

int cm_fwd_set_torque_table(cm_fwd *f, const double *tq, size_t n)
{
    if (n != f->np)
        return CM_FWD_EBADARG;
    for (size_t j = 0; j < n; j++) {
        if (!isfinite(tq[j]))
            return CM_FWD_EBADARG;
        f->tq0[j] = tq[j];
    }
    f->fn = NULL;
    return build_torque(f, 0.0, 0.0);
}

void cm_fwd_set_torque_fn(cm_fwd *f, cm_torque_fn fn, void *ctx)
{
    f->fn = fn;
    f->ctx = ctx;
}

/* Integrates and keeps x at the edges in xe and q, dq/dx0, dq/dtl in f->qe; y returns the
 * final state. */
static int integrate(cm_fwd *f, const cm_fwd_params *p, double x0, double tl, double *xe,
                     double y[NSTATE])
{
    if (!(x0 > 0.0) || !isfinite(x0) || !isfinite(tl) || !(p->je > 0.0) || !isfinite(p->ts) ||
        !isfinite(p->tc))
        return CM_FWD_EBADARG;
    if (!f->fn && (p->ts != f->ts || p->tc != f->tc) && build_torque(f, p->ts, p->tc))
        return CM_FWD_EFAIL;
    f->p = p;
    f->tl = tl;
    double theta = f->e->tooth0;
    y[0] = x0;
    y[1] = 1.0;
    for (int i = 2; i < NSTATE; i++)
        y[i] = 0.0;
    gsl_odeiv2_step_reset(f->step);
    for (int k = 0; k <= f->nteeth; k++) {
        if (k > 0) {
            double target = f->e->tooth0 + k * f->dtooth;
            /* fixed rk8pd steps, two a tooth (1.5 deg on 118 teeth): an adaptive step chases
             * the transducer noise in a measured torque (30 times the work, for nothing the
             * model can use); four a tooth moved dw_rms on the bundled data by 1e-5 rad/s */
            double hs = (target - theta) / SUBSTEPS, yerr[NSTATE];
            for (int sub = 0; sub < SUBSTEPS; sub++) {
                if (gsl_odeiv2_step_apply(f->step, theta, hs, y, yerr, NULL, NULL, &f->sys) !=
                    GSL_SUCCESS)
                    return CM_FWD_EFAIL;
                theta += hs;
            }
            theta = target;
        }
        if (xe)
            xe[k] = y[0];
        f->qe[3 * k] = y[3];
        f->qe[3 * k + 1] = y[4];
        f->qe[3 * k + 2] = y[5];
    }
    return CM_FWD_OK;
}

int cm_fwd_integrate(cm_fwd *f, const cm_fwd_params *p, double x0, double tl, double *xe,
                     double *wbar)
{
    double y[NSTATE];
    int rc = integrate(f, p, x0, tl, xe, y);
    if (rc == CM_FWD_OK && wbar)
        for (int k = 0; k < f->nteeth; k++)
            wbar[k] = f->dtooth / (f->qe[3 * (k + 1)] - f->qe[3 * k]);
    return rc;
}

/* Mean of the work over the cycle closes when T_l = -(mean external torque) + friction at
 * omega0, neglecting second-order terms: Newton's starting point. */
static double tl_guess(cm_fwd *f, const cm_fwd_params *p, double omega0)
{
    double s = 0.0;
    int n = 720;
    double cyc = cm_engine_cycle_angle(f->e);
    f->p = p; /* the harmonic torque has no mean over a cycle */
    for (int j = 0; j < n; j++)
        s += ext_torque(f, f->e->tooth0 + cyc * j / n);
    return -s / n + p->b * omega0;
}

int cm_fwd_periodic(cm_fwd *f, const cm_fwd_params *p, double omega0, double *wbar,
                    cm_fwd_result *res)
{
    return cm_fwd_periodic_from(f, p, omega0, NULL, wbar, res);
}

int cm_fwd_periodic_from(cm_fwd *f, const cm_fwd_params *p, double omega0,
                         const cm_fwd_result *start, double *wbar, cm_fwd_result *res)
{
    if (!(omega0 > 0.0) || !isfinite(omega0))
        return CM_FWD_EBADARG;
    double x0 = omega0 * omega0;
    double tl = tl_guess(f, p, omega0);
    if (start && start->iterations > 0 && isfinite(start->tl) && start->x0 > 0 &&
        isfinite(start->omega0) && start->omega0 > 0) {
        /* the last cycle's solution, scaled to this cycle's speed: one or two Newton steps */
        x0 = start->x0 * (omega0 / start->omega0) * (omega0 / start->omega0);
        tl = start->tl;
    }
    double y[NSTATE];
    int nt = f->nteeth;
    for (int it = 1; it <= 30; it++) {
        int rc = integrate(f, p, x0, tl, NULL, y);
        if (rc != CM_FWD_OK)
            return rc;
        /* residuals and Jacobian */
        double m = 0.0, m1 = 0.0, m2 = 0.0;
        for (int k = 0; k < nt; k++) {
            double dq = f->qe[3 * (k + 1)] - f->qe[3 * k];
            double dq1 = f->qe[3 * (k + 1) + 1] - f->qe[3 * k + 1];
            double dq2 = f->qe[3 * (k + 1) + 2] - f->qe[3 * k + 2];
            double wb = f->dtooth / dq;
            if (wbar)
                wbar[k] = wb;
            m += wb;
            m1 += -wb / dq * dq1;
            m2 += -wb / dq * dq2;
        }
        m /= nt;
        m1 /= nt;
        m2 /= nt;
        double F1 = y[0] - x0, F2 = m - omega0;
        double a = y[1] - 1.0, b = y[2], c = m1, d = m2;
        if (res) {
            res->tl = tl;
            res->x0 = x0;
            res->xend = y[0];
            res->iterations = it;
            res->omega0 = omega0;
        }
        /* Newton converges quadratically to about 1e-10, where the ODE's own error (1e-12 a
         * step) takes over; 1e-9 of omega0 is 1e-7 rad/s, far below any measurement. */
        if (fabs(F1) <= 1e-9 * x0 && fabs(F2) <= 1e-9 * omega0)
            return CM_FWD_OK;
        double det = a * d - b * c;
        if (det == 0.0 || !isfinite(det))
            return CM_FWD_ENOCONV;
        double dx0 = (d * F1 - b * F2) / det;
        double dtl = (-c * F1 + a * F2) / det;
        /* keep x positive: never move it by more than half */
        if (dx0 < -0.5 * x0)
            dx0 = -0.5 * x0;
        if (dx0 > 0.5 * x0)
            dx0 = 0.5 * x0;
        x0 -= dx0;
        tl -= dtl;
    }
    return CM_FWD_ENOCONV;
}

void cm_gas_torque_table(const cm_engine *e, const double *p, size_t n, double *tq)
{
    double pi[CM_MAX_CYL];
    for (size_t j = 0; j < n; j++) {
        for (int i = 0; i < e->ncyl; i++)
            pi[i] = p[(size_t)i * n + j];
        tq[j] = cm_gas_torque_at(e, (double)j * e->pstep, pi);
    }
}
