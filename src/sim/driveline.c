/* driveline.c — three-inertia drive line with a PI dynamometer. */
#include <math.h>

#include <gsl/gsl_errno.h>

#include "lib/geometry.h"
#include "sim/driveline.h"

double cm_dl_brake(const cm_dl *d, const double *y)
{
    if (d->frozen)
        return d->p.t0 + d->p.ki * y[DL_Z];
    return d->p.t0 + d->p.kp * (y[DL_WD] - d->p.omega_set) + d->p.ki * y[DL_Z];
}

static int rhs(double t, const double y[], double dy[], void *params)
{
    (void)t;
    cm_dl *d = params;
    const cm_dl_params *p = &d->p;
    double J, K;
    cm_inertia_at(d->e, p->jc, y[DL_TC], &J, &K);
    double t1 = p->k1 * (y[DL_TC] - y[DL_TF]) + p->c1 * (y[DL_WC] - y[DL_WF]);
    double t2 = p->k2 * (y[DL_TF] - y[DL_TD]) + p->c2 * (y[DL_WF] - y[DL_WD]);
    double tp = d->gas(y[DL_TC], d->ctx);
    dy[DL_TC] = y[DL_WC];
    dy[DL_WC] = (tp - d->e->b * y[DL_WC] - t1 - K * y[DL_WC] * y[DL_WC]) / J;
    dy[DL_TF] = y[DL_WF];
    dy[DL_WF] = (t1 - t2) / p->jf;
    dy[DL_TD] = y[DL_WD];
    dy[DL_WD] = (t2 - cm_dl_brake(d, y)) / p->jd;
    dy[DL_Z] = d->frozen ? 0.0 : y[DL_WD] - p->omega_set;
    return isfinite(dy[DL_WC]) ? GSL_SUCCESS : GSL_EBADFUNC;
}

int cm_dl_init(cm_dl *d, const cm_engine *e, const cm_dl_params *p, cm_dl_torque gas, void *ctx)
{
    d->e = e;
    d->p = *p;
    d->gas = gas;
    d->ctx = ctx;
    d->frozen = 0;
    d->t = 0.0;
    /* start at the static twist of the starting brake torque */
    double w = p->omega_set;
    d->y[DL_TC] = 0.0;
    d->y[DL_TF] = -p->t0 / p->k1;
    d->y[DL_TD] = d->y[DL_TF] - p->t0 / p->k2;
    d->y[DL_WC] = d->y[DL_WF] = d->y[DL_WD] = w;
    d->y[DL_Z] = 0.0;
    d->sys = (gsl_odeiv2_system){rhs, NULL, DL_N, d};
    d->step = gsl_odeiv2_step_alloc(gsl_odeiv2_step_rk8pd, DL_N);
    d->ctl = gsl_odeiv2_control_y_new(1e-11, 1e-11);
    d->ev = gsl_odeiv2_evolve_alloc(DL_N);
    /* a quarter of a tooth interval at most, so that tooth edges interpolate well */
    d->hmax = 2.0 * M_PI / e->teeth / w / 4.0;
    d->h = d->hmax / 10;
    return d->step && d->ctl && d->ev ? 0 : -1;
}

void cm_dl_free(cm_dl *d)
{
    if (d->ev)
        gsl_odeiv2_evolve_free(d->ev);
    if (d->ctl)
        gsl_odeiv2_control_free(d->ctl);
    if (d->step)
        gsl_odeiv2_step_free(d->step);
}

int cm_dl_step(cm_dl *d)
{
    if (d->h > d->hmax)
        d->h = d->hmax;
    return gsl_odeiv2_evolve_apply(d->ev, d->ctl, d->step, &d->sys, &d->t, d->t + d->hmax, &d->h,
                                   d->y) == GSL_SUCCESS
               ? 0
               : -1;
}

void cm_dl_freeze(cm_dl *d, double torque)
{
    d->p.t0 = torque;
    d->y[DL_Z] = 0.0;
    d->frozen = 1;
}
