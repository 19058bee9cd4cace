/* deriv.h — the one smooth periodic derivative of measured speed (crankmon-model(7)), used by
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
/* d = ds / dtheta (d of the same size; d may be s). */
void cm_series_diff(const cm_series *s, cm_series *d);

/* The flexible crank (engine key crank_mode_Hz). Crank and flywheel are two inertias on a
 * spring of free-free natural frequency f1; gas torque acts on the crank, the speed is
 * measured on the flywheel. Below f1 the flywheel's speed fluctuation at angular frequency
 * W is the rigid model's times 1 / (1 - (W / (2 pi f1))^2). dir = +1 turns a rigid-model
 * speed series s at mean speed w0 [rad/s] into the flywheel's, in place; dir = -1 turns a
 * measured flywheel series into the speed a rigid engine of the same torque would have.
 * 0 on success; -1, s unchanged, when a harmonic lies at or above 0.9 f1, where a single
 * spring is no model. f1 <= 0: rigid, nothing to do. */
int cm_series_flywheel(cm_series *s, double w0, double f1, int dir);
/* 1 when every harmonic of s at mean speed w0 [rad/s] lies below 0.9 f1 (or f1 <= 0). */
int cm_series_below_mode(const cm_series *s, double w0, double f1);
/* A rigid model's tooth speeds w[n_teeth] as the flywheel reads them, in place: the
 * harmonics up to d's cut-off take the gain above (tooth averaging and the drive line are
 * both linear in theta, so they commute), those above stay. 0, or -1 with w unchanged when
 * the cut-off reaches 0.9 f1 (or out of memory). */
int cm_deriv_flywheel_teeth(const cm_deriv *d, double *w, double f1);
/* The same to the highest order the one-spring model holds for at mean speed omega0
 * [rad/s] (harmonics below 0.85 f1, at most half the teeth): for data and for learning
 * from them. 0, or -1 with w unchanged. */
int cm_flywheel_teeth(const cm_engine *e, double f1, double omega0, double *w);

/* From one cycle's tooth speeds omega[nteeth] [rad/s] (interval k from edge k). */
void cm_deriv_fit_speed(const cm_deriv *d, const double *omega, cm_series *s);
/* From n point samples y[j] at theta0 + j Theta / n. */
void cm_deriv_fit_grid(const cm_deriv *d, const double *y, int n, double theta0, cm_series *s);

#endif
