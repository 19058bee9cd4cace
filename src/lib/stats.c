/* stats.c — mean, standard deviation, RMS and RSR (thesis 3.33, 3.34). */
#include <math.h>

#include "stats.h"

double cm_mean(const double *x, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += x[i];
    return n ? s / (double)n : NAN;
}

double cm_std(const double *x, size_t n)
{
    double m = cm_mean(x, n), s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += (x[i] - m) * (x[i] - m);
    return n ? sqrt(s / (double)n) : NAN;
}

double cm_rms_residual(const double *meas, const double *model, size_t n)
{
    double m = 0.0, s = 0.0;
    for (size_t i = 0; i < n; i++)
        m += meas[i] - model[i];
    if (!n)
        return NAN;
    m /= (double)n;
    for (size_t i = 0; i < n; i++) {
        double d = meas[i] - model[i] - m;
        s += d * d;
    }
    return sqrt(s / (double)n);
}

double cm_rsr(const double *meas, const double *model, size_t n)
{
    double sd = cm_std(meas, n), m = fabs(cm_mean(meas, n));
    /* a signal whose spread is rounding next to its level has no ratio to report */
    if (!(sd > 1e-12 * m) || !(sd > 0.0))
        return NAN;
    return 100.0 * cm_rms_residual(meas, model, n) / sd;
}
