/* deriv.h — the one smooth periodic derivative of measured speed (MODEL.md §7), used by
 * every estimator. A cycle's tooth speeds are interval averages; their discrete Fourier
 * series up to a cut-off order, corrected for the averaging over a tooth (each harmonic is
 * divided by its sinc), gives omega(theta) and d omega / d theta anywhere in the cycle.
 * Orders above the cut-off, where tooth-pitch errors and timer quantisation dominate and
 * differentiation would amplify them, are dropped. The same truncation serves the torque
 * side of a regression (cm_deriv_fit_grid), so that both sides hold the same orders. */
#ifndef CM_DERIV_H
#define CM_DERIV_H

#include "engine.h"

typedef struct cm_deriv cm_deriv;

/* A truncated Fourier series over the cycle: v(theta) = a0 + sum a_h cos(h u) + b_h sin(h u),
 * u = 2 pi (theta - t0) / period. */
typedef struct cm_series {
    int m;
    double period, t0;
    double a0, *a, *b; /* a[1..m], b[1..m] */
} cm_series;

/* orders: cut-off in engine orders (harmonics per revolution), > 0 and below half the
 * teeth per revolution. NULL when it does not fit. */
cm_deriv *cm_deriv_alloc(const cm_engine *e, double orders);
void cm_deriv_free(cm_deriv *d);
/* The default cut-off: twice the firing frequency, in orders (12 for a two-stroke six). */
double cm_deriv_default_orders(const cm_engine *e);
double cm_deriv_orders(const cm_deriv *d);

cm_series *cm_series_alloc(const cm_deriv *d);
void cm_series_free(cm_series *s);
/* Value and derivative d/dtheta at crank angle theta [rad]. */
void cm_series_eval(const cm_series *s, double theta, double *v, double *dv);

/* Values and derivatives d/dtheta of a series fitted by cm_deriv_fit_speed (or by
 * cm_deriv_fit_teeth) at the n_teeth tooth midpoints, from tables: no trigonometry. */
void cm_deriv_eval_teeth(const cm_deriv *d, const cm_series *s, double *v, double *dv);
/* The same at the np points of the pressure grid (theta = j pstep), from tables made on
 * first use. */
void cm_deriv_eval_grid(cm_deriv *d, const cm_series *s, int np, double pstep, double *v,
                        double *dv);

/* From point samples y[k] at the tooth midpoints (no tooth-average correction). */
void cm_deriv_fit_teeth(const cm_deriv *d, const double *y, cm_series *s);

/* Replace s by its zero-mean antiderivative in theta. */
void cm_series_integrate(cm_series *s);

/* From one cycle's tooth speeds omega[nteeth] [rad/s] (interval k from edge k). */
void cm_deriv_fit_speed(const cm_deriv *d, const double *omega, cm_series *s);
/* From n point samples y[j] at theta0 + j Theta / n. */
void cm_deriv_fit_grid(const cm_deriv *d, const double *y, int n, double theta0, cm_series *s);

#endif
