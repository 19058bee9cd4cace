/* fdi.c — baseline and decision. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fdi.h"

void cm_baseline_defaults(const cm_engine *e, cm_baseline *b)
{
    memset(b, 0, sizeof *b);
    b->n = e->ncyl;
    for (int i = 0; i < b->n; i++) {
        b->mu[i] = 1.0;
        b->sd[i] = e->base.sigma / e->base.mu;
    }
    b->rpm = NAN;
    b->floor = 0.01;
}

int cm_baseline_judges(const cm_baseline *b)
{
    return b->windows > 0 || b->given;
}

void cm_baseline_learn(cm_baseline *b, long n)
{
    b->learn_left = n;
    b->nl = 0;
    b->srpm = 0;
    memset(b->s1, 0, sizeof b->s1);
    memset(b->s2, 0, sizeof b->s2);
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double cm_fdi_spread(const cm_baseline *b, int i)
{
    return sqrt(b->sd[i] * b->sd[i] + b->floor * b->floor);
}

double cm_fdi_limit(const cm_baseline *b, double k, int i)
{
    return b->mu[i] - k * cm_fdi_spread(b, i);
}

void cm_fdi_relative(const double *dp, int n, double *q)
{
    double s[CM_MAX_CYL];
    memcpy(s, dp, (size_t)n * sizeof *s);
    qsort(s, (size_t)n, sizeof *s, cmp);
    double med = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
    for (int i = 0; i < n; i++)
        q[i] = dp[i] / med;
}

int cm_baseline_feed(cm_baseline *b, const double *dp, double rpm, int stat)
{
    if (b->learn_left <= 0)
        return 0;
    if (b->nl == 0)
        b->learn_stat = stat;
    else if (stat != b->learn_stat)
        return 0;
    double q[CM_MAX_CYL];
    cm_fdi_relative(dp, b->n, q);
    for (int i = 0; i < b->n; i++) {
        b->s1[i] += q[i];
        b->s2[i] += q[i] * q[i];
    }
    b->srpm += rpm;
    b->nl++;
    if (--b->learn_left > 0)
        return 0;
    long n = b->nl;
    for (int i = 0; i < b->n; i++) {
        b->mu[i] = b->s1[i] / n;
        double v = n > 1 ? (b->s2[i] - n * b->mu[i] * b->mu[i]) / (n - 1) : 0;
        b->sd[i] = sqrt(v > 0 ? v : 0);
    }
    b->windows = n;
    b->rpm = b->srpm / n;
    b->stat = b->learn_stat;
    return 1;
}

int cm_fdi_decide(const cm_baseline *b, double k, const double *dp, int stat, double *z)
{
    if (b->windows > 0 && b->stat != stat) {
        if (z)
            for (int i = 0; i < b->n; i++)
                z[i] = NAN;
        return -1;
    }
    double q[CM_MAX_CYL], zz[CM_MAX_CYL];
    cm_fdi_relative(dp, b->n, q);
    int fault = 0;
    double worst = 0;
    for (int i = 0; i < b->n; i++) {
        double sd = cm_fdi_spread(b, i);
        zz[i] = sd > 0 ? (q[i] - b->mu[i]) / sd : (q[i] < b->mu[i] ? -INFINITY : 0);
        if (z)
            z[i] = zz[i];
        if (zz[i] < -k && zz[i] < worst) {
            worst = zz[i];
            fault = i + 1;
        }
    }
    return fault == 0 && !cm_baseline_judges(b) ? CM_FDI_UNJUDGED : fault;
}
