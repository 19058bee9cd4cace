/* stats.h — the figures of merit of crankmon-model(7). */
#ifndef CM_STATS_H
#define CM_STATS_H

#include <stddef.h>

double cm_mean(const double *x, size_t n);
/* Population standard deviation of x (the RMS of its zero-mean part). */
double cm_std(const double *x, size_t n);
/* RMS of the zero-mean residual meas - model, in the units of the signal. */
double cm_rms_residual(const double *meas, const double *model, size_t n);
/* RSR = RMS(residual) / std(meas) * 100 [%]; NAN when meas does not vary (its spread is
 * below 1e-12 of its level). */
double cm_rsr(const double *meas, const double *model, size_t n);

#endif
