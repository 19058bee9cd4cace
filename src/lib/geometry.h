/* geometry.h — crank and connecting-rod kinematics (thesis §3.1, crankmon-model(7)) and the
 * effective inertia J(theta), K(theta) = J'(theta)/2 of the rigid crankshaft.
 * Angles in radians measured from that cylinder's TDC; lambda = r / l < 1. */
#ifndef CM_GEOMETRY_H
#define CM_GEOMETRY_H

#include "engine.h"

/* Piston displacement from TDC [m]. */
double cm_piston_s(double theta, double r, double l);
/* c1 = piston velocity / (r omega); c2 = dc1/dtheta. */
double cm_c1(double theta, double lambda);
double cm_c2(double theta, double lambda);
/* c3 = rod angular velocity / omega; c4 = dc3/dtheta. */
double cm_c3(double theta, double lambda);
double cm_c4(double theta, double lambda);

/* Sums over the cylinders at crank angle theta (cylinder-1 frame): 3.14-3.17. */
typedef struct cm_coef {
    double c11, c12, c33, c34;
} cm_coef;
cm_coef cm_coef_at(const cm_engine *e, double theta);

/* J(theta) = J_E + m_p r^2 c11 - J_cr c33 and K(theta) = m_p r^2 c12 - J_cr c34, for an
 * engine inertia je [kg m^2] that may differ from e->je (identification). */
void cm_inertia_at(const cm_engine *e, double je, double theta, double *J, double *K);

/* The tables every stage reads, built by one code: the tooth-interval midpoints of a cycle,
 * tmid[k] = tooth0 + (k + 1/2) 2 pi / Z [rad], k < n; J(theta) - J_E and K(theta) at the n
 * angles theta[k]; and on the pressure grid, theta_j = j pstep, j < n (theta, if not NULL,
 * receives the angles). */
void cm_tooth_midpoints(const cm_engine *e, int n, double *tmid);
void cm_inertia_table(const cm_engine *e, int n, const double *theta, double *gJ, double *gK);
void cm_inertia_grid(const cm_engine *e, int n, double *theta, double *gJ, double *gK);

/* Gas-pressure torque [N m] at theta from the N gauge pressures p[i] [Pa] at that angle. */
double cm_gas_torque_at(const cm_engine *e, double theta, const double *p);
/* Indicated work of cylinder i over a cycle [J]: the integral of p dV, from its pressure
 * p[j] [Pa] on the pressure grid (theta = j pstep, one cycle of n points). IMEP is this
 * over cm_engine_swept_volume(). */
double cm_cylinder_work(const cm_engine *e, int i, const double *p, int n);

#endif
