/* test_stats.c — RMS and RSR on signals with known answers. */
#include "check.h"
#include "lib/stats.h"

int main(void)
{
    enum { N = 1000 };
    double m[N], s[N];
    for (int k = 0; k < N; k++) {
        double t = 2 * M_PI * k / N;
        m[k] = 3.0 + 2.0 * sin(t);          /* std sqrt(2) */
        s[k] = 3.5 + 2.0 * sin(t) + cos(t); /* residual -cos t - 0.5: rms 1/sqrt(2) */
    }
    CHECK_NEAR(cm_mean(m, N), 3.0, 1e-12, "mean");
    CHECK_NEAR(cm_std(m, N), sqrt(2.0), 1e-12, "std");
    CHECK_NEAR(cm_rms_residual(m, s, N), 1 / sqrt(2.0), 1e-12, "rms (offset removed)");
    CHECK_NEAR(cm_rsr(m, s, N), 50.0, 1e-9, "rsr [%]");
    CHECK(isnan(cm_rsr(s, s, 0)), "rsr of no samples is NaN");
    double c[3] = {1, 1, 1};
    CHECK(isnan(cm_rsr(c, m, 3)), "rsr of a constant signal is NaN, not a number");
    double r[3] = {125.66, 125.66 + 1e-13, 125.66 - 1e-13};
    CHECK(isnan(cm_rsr(r, m, 3)), "rsr of a signal varying by rounding only is NaN");
    double v[3] = {125.66, 125.66 + 1e-6, 125.66 - 1e-6}, z[3] = {125.66, 125.66, 125.66};
    CHECK_NEAR(cm_rsr(v, z, 3), 100.0, 1e-6, "rsr of a small but real variation [%]");
    return check_summary("test_stats");
}
