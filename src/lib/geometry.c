/* geometry.c — crank kinematics and inertia coefficients (thesis 3.2-3.19). */
#include <math.h>

#include "geometry.h"

static double cos_alpha(double theta, double lambda)
{
    double s = lambda * sin(theta);
    return sqrt(1.0 - s * s);
}

double cm_piston_s(double theta, double r, double l)
{
    return l + r - (r * cos(theta) + l * cos_alpha(theta, r / l));
}

double cm_c1(double theta, double lambda)
{
    return sin(theta) * (1.0 + lambda * cos(theta) / cos_alpha(theta, lambda));
}

/* Differentiated by hand: c1 = sin t + (lambda/2) sin 2t / u, u = cos alpha,
 * du/dt = -lambda^2 sin t cos t / u. Equal to thesis (3.7); the tests check both
 * against a finite difference. */
double cm_c2(double theta, double lambda)
{
    double u = cos_alpha(theta, lambda);
    double s = sin(theta), c = cos(theta);
    return c + lambda * cos(2.0 * theta) / u +
           lambda * lambda * lambda * s * s * c * c / (u * u * u);
}

double cm_c3(double theta, double lambda)
{
    return lambda * cos(theta) / cos_alpha(theta, lambda);
}

double cm_c4(double theta, double lambda)
{
    double u = cos_alpha(theta, lambda);
    double c3 = lambda * cos(theta) / u;
    return lambda * sin(theta) / u * (c3 * c3 - 1.0);
}

cm_coef cm_coef_at(const cm_engine *e, double theta)
{
    cm_coef k = {0, 0, 0, 0};
    double lambda = e->r / e->l;
    for (int i = 0; i < e->ncyl; i++) {
        double t = theta - e->phase[i];
        double c1 = cm_c1(t, lambda), c3 = cm_c3(t, lambda);
        k.c11 += c1 * c1;
        k.c12 += c1 * cm_c2(t, lambda);
        k.c33 += c3 * c3;
        k.c34 += c3 * cm_c4(t, lambda);
    }
    return k;
}

void cm_inertia_at(const cm_engine *e, double je, double theta, double *J, double *K)
{
    cm_coef k = cm_coef_at(e, theta);
    double m = e->mp * e->r * e->r;
    if (J)
        *J = je + m * k.c11 - e->jcr * k.c33;
    if (K)
        *K = m * k.c12 - e->jcr * k.c34;
}

void cm_tooth_midpoints(const cm_engine *e, int n, double *tmid)
{
    for (int k = 0; k < n; k++)
        tmid[k] = e->tooth0 + (k + 0.5) * 2 * M_PI / e->teeth;
}

void cm_inertia_table(const cm_engine *e, int n, const double *theta, double *gJ, double *gK)
{
    for (int k = 0; k < n; k++)
        cm_inertia_at(e, 0.0, theta[k], &gJ[k], &gK[k]);
}

void cm_inertia_grid(const cm_engine *e, int n, double *theta, double *gJ, double *gK)
{
    for (int j = 0; j < n; j++) {
        double th = (double)j * e->pstep;
        if (theta)
            theta[j] = th;
        cm_inertia_at(e, 0.0, th, &gJ[j], &gK[j]);
    }
}

double cm_gas_torque_at(const cm_engine *e, double theta, const double *p)
{
    double lambda = e->r / e->l, t = 0.0;
    for (int i = 0; i < e->ncyl; i++)
        t += p[i] * cm_c1(theta - e->phase[i], lambda);
    return e->ap * e->r * t;
}

double cm_cylinder_work(const cm_engine *e, int i, const double *p, int n)
{
    /* dV = A_p r c1 dtheta (c1 the piston velocity over r omega) */
    double lambda = e->r / e->l, w = 0;
    for (int j = 0; j < n; j++)
        w += p[j] * cm_c1(j * e->pstep - e->phase[i], lambda);
    return w * e->ap * e->r * e->pstep;
}
