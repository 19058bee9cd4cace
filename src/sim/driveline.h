/* driveline.h — crankmon-sim's drive line in the time domain: crank (with the reciprocating
 * and rod inertia of crankmon-model(7)), flywheel and dynamometer rotor as three inertias joined by
 * torsional springs and dampers, viscous friction at the crank, and a PI speed controller
 * setting the dynamometer's brake torque. Integrated with GSL gsl_odeiv2 (rk8pd). */
#ifndef CM_SIM_DRIVELINE_H
#define CM_SIM_DRIVELINE_H

#include <gsl/gsl_odeiv2.h>

#include "lib/engine.h"

typedef struct cm_dl_params {
    double jc, jf, jd; /* crank (without the reciprocating parts), flywheel, dyno [kg m^2] */
    double k1, c1;     /* crank-flywheel stiffness [N m/rad] and damping [N m s/rad] */
    double k2, c2;     /* flywheel-dynamometer shaft */
    double kp, ki;     /* PI on dyno speed error: [N m s/rad], [N m/rad] */
    double omega_set;  /* speed set point [rad/s] */
    double t0;         /* brake torque the controller starts from [N m] */
} cm_dl_params;

/* State indexes. */
enum { DL_TC, DL_WC, DL_TF, DL_WF, DL_TD, DL_WD, DL_Z, DL_N };

typedef double (*cm_dl_torque)(double theta_c, void *ctx);

typedef struct cm_dl {
    const cm_engine *e;
    cm_dl_params p;
    cm_dl_torque gas;
    void *ctx;
    int frozen; /* controller held: constant brake torque */
    double t, y[DL_N];
    gsl_odeiv2_system sys;
    gsl_odeiv2_step *step;
    gsl_odeiv2_control *ctl;
    gsl_odeiv2_evolve *ev;
    double h, hmax;
} cm_dl;

int cm_dl_init(cm_dl *d, const cm_engine *e, const cm_dl_params *p, cm_dl_torque gas, void *ctx);
void cm_dl_free(cm_dl *d);
/* One adaptive step (at most hmax); 0 on success. */
int cm_dl_step(cm_dl *d);
/* Brake torque the dynamometer applies now [N m]. */
double cm_dl_brake(const cm_dl *d, const double *y);
/* No controller dynamics from now on: a constant brake torque [N m]. */
void cm_dl_freeze(cm_dl *d, double torque);

#endif
