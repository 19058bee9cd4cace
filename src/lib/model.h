/* model.h — the rigid-crankshaft forward model of crankmon-model(7) in the crank-angle domain:
 *
 *     J(theta) omega' + K(theta) omega^2 = T_ext(theta) + T_l - b omega,   ' = d/dt,
 *
 * integrated for x = omega^2 with GSL gsl_odeiv2 (rk8pd, two fixed steps a tooth interval)
 * from tooth edge 0 through one cycle.
 * T_ext is the gas-pressure torque plus the harmonic torque T_s sin(theta) + T_c cos(theta).
 * cm_fwd_periodic returns the periodic steady state: the constant torque T_l that makes the
 * work over the cycle zero and the initial speed that makes the mean of the tooth-averaged
 * model speeds equal the measured mean omega0; both found together by Newton iteration on
 * analytic sensitivities. Model speeds are averaged over each tooth interval as a pulse
 * timer does: (2 pi / Z) / integral(dtheta / omega). */
#ifndef CM_MODEL_H
#define CM_MODEL_H

#include <stddef.h>

#include "engine.h"

typedef struct cm_fwd cm_fwd;

typedef struct cm_fwd_params {
    double je;     /* engine inertia [kg m^2] */
    double b;      /* viscous friction [N m s] */
    double ts, tc; /* harmonic torque T_s sin + T_c cos [N m] */
} cm_fwd_params;

typedef struct cm_fwd_result {
    double tl;      /* constant torque that closes the cycle's work [N m] (a brake: < 0) */
    double x0;      /* omega^2 at tooth edge 0 [rad^2/s^2] */
    double xend;    /* omega^2 at the end of the cycle */
    int iterations; /* Newton iterations used */
    double omega0;  /* the mean speed it was solved for [rad/s] */
} cm_fwd_result;

/* Status codes (0 = success). */
enum { CM_FWD_OK = 0, CM_FWD_EFAIL = 1, CM_FWD_ENOCONV = 2, CM_FWD_EBADARG = 3 };

typedef double (*cm_torque_fn)(double theta, void *ctx);

cm_fwd *cm_fwd_alloc(const cm_engine *e);
void cm_fwd_free(cm_fwd *f);

/* Parameters from the engine file: J_E, b, no harmonic torque. */
cm_fwd_params cm_fwd_params_nominal(const cm_engine *e);

/* External torque [N m] sampled on the pressure grid, tq[j] at theta = j * pstep,
 * j = 0 .. n-1, n = cm_engine_cycle_points(); periodic over the cycle. Copied. */
int cm_fwd_set_torque_table(cm_fwd *f, const double *tq, size_t n);
/* Or an exact external torque as a function of the crank angle [rad] (tests). */
void cm_fwd_set_torque_fn(cm_fwd *f, cm_torque_fn fn, void *ctx);

/* Integrate one cycle from tooth edge 0 with omega^2 = x0 there and constant torque tl.
 * xe (may be NULL) receives omega^2 at the n_teeth + 1 tooth edges, wbar (may be NULL)
 * the n_teeth tooth-averaged speeds [rad/s]. */
int cm_fwd_integrate(cm_fwd *f, const cm_fwd_params *p, double x0, double tl, double *xe,
                     double *wbar);

/* Periodic steady state with mean tooth speed omega0 [rad/s]; wbar as above. */
int cm_fwd_periodic(cm_fwd *f, const cm_fwd_params *p, double omega0, double *wbar,
                    cm_fwd_result *res);

/* The same, starting Newton from an earlier solution (start, or NULL): a cycle like the
 * last one then needs one or two iterations instead of four. */
int cm_fwd_periodic_from(cm_fwd *f, const cm_fwd_params *p, double omega0,
                         const cm_fwd_result *start, double *wbar, cm_fwd_result *res);

/* Gas-pressure torque on the pressure grid: p is N rows of n gauge pressures [Pa]
 * (p[i * n + j] for cylinder i at theta = j * pstep), tq receives n values [N m]. */
void cm_gas_torque_table(const cm_engine *e, const double *p, size_t n, double *tq);

#endif
