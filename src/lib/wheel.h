/* wheel.h — the tooth wheel's own errors, learned on a commissioning run.
 *
 * A pulse timer reads the time between tooth edges and takes every interval for 2 pi / Z;
 * a machined wheel's intervals differ by a few thousandths of a degree, so each interval k
 * reads the speed omega / (1 + e_k), e_k its relative pitch error. The pattern is fixed to
 * the wheel and the same at every operating point; at one steady operating point it cannot
 * be told from the engine's own fluctuation (both repeat every cycle; on a two-stroke they
 * share every order). Between operating points they differ: the engine's fluctuation grows
 * with load and falls as 1 / omega^2, the wheel's stays.
 *
 * So, from S >= 2 ensemble-averaged cycles with measured pressures at different loads or
 * speeds, with rho_s,k = measured / model - 1 per tooth interval (the forward model of the
 * engine file, read at the flywheel):
 *     rho_s,k = -e_k + a D_s,k + c C_s,k + t_s A_s,k + u_s B_s,k
 * where D, C, A, B are the model's relative responses to J_E, to the crank's compliance
 * 1 / f1^2 and to a harmonic torque sin / cos theta (one per point: the dynamometer's
 * coupling). Subtracting the mean over s removes e; least squares gives a, c, t, u; then e
 * follows, without its first order (the wheel's eccentricity moves the speed as the points'
 * harmonic torques do: no set of points tells them apart). a and c say how far the engine file's
 * J_E and crank mode are from what the points show. Needs S >= 2 points whose fluctuations differ
 * in size; at one point, or at points that differ only in a way the model cannot tell from e, it
 * refuses. */
#ifndef CM_WHEEL_H
#define CM_WHEEL_H

#include "engine.h"

typedef struct cm_wheel_fit {
    double je_rel;   /* J_E the points show, over the engine file's, minus 1 */
    double mode_hz;  /* the crank mode the points show (0: rigid or not found) */
    double rms_deg;  /* rms of the learned interval errors, in degrees of crank angle */
    double rcond;    /* of the least squares */
    double rms0;     /* the points' speed against the model, relative rms, before [%] */
    double rms1;     /* and after the wheel and the fitted terms [%] */
    const char *why; /* when it refuses */
} cm_wheel_fit;

/* w[s]: S mean tooth speeds [rad/s] (n_teeth of a cycle), p[s]: their mean pressures
 * (ncyl * np [Pa]); filled[s] (n_teeth, 1: interval k of point s was filled in, not
 * measured, and teaches nothing), or filled or filled[s] NULL for the engine's wheel
 * pattern. err receives e_k (n_teeth of a cycle; a four-stroke's cycle holds the wheel
 * twice: the pattern is averaged over both turns and repeated; 0 for a tooth measured
 * nowhere). 0, or -1 with fit->why. */
int cm_wheel_learn(const cm_engine *e, int S, const double *const *w, const double *const *p,
                   const unsigned char *const *filled, double *err, cm_wheel_fit *fit);

/* The rms of a wheel's interval errors err (one turn) in degrees of crank angle. */
double cm_wheel_rms_deg(const cm_engine *e, const double *err);

/* omega[k] *= 1 + err[k]: the speed the wheel's intervals hide. */
void cm_wheel_apply(const cm_engine *e, const double *err, double *omega);

#endif
