/* deriv.c — truncated Fourier series of a cycle's tooth speeds and of torques. */
#include <math.h>
#include <stdlib.h>

#include "deriv.h"

struct cm_deriv {
    int nt, m; /* samples per cycle, harmonics of the cycle kept */
    double orders, cyc, t0;
    double *cs, *sn; /* cos/sin(h u_k) at the tooth midpoints, h = 1..m */
    double *gain;    /* sinc correction per harmonic */
    int gnp;         /* pressure-grid tables, made on first use */
    double *gcs, *gsn;
};

double cm_deriv_default_orders(const cm_engine *e)
{
    return 2.0 * e->ncyl * 2.0 / e->strokes;
}

double cm_deriv_orders(const cm_deriv *d)
{
    return d->orders;
}

cm_deriv *cm_deriv_alloc(const cm_engine *e, double orders)
{
    int revs = e->strokes / 2;
    int nt = cm_engine_cycle_teeth(e);
    if (!(orders > 0) || !(orders * revs * 2 < nt))
        return NULL;
    int m = (int)floor(orders * revs + 1e-9); /* cycle harmonics */
    if (m < 1)
        return NULL;
    cm_deriv *d = calloc(1, sizeof *d);
    if (!d)
        return NULL;
    d->nt = nt;
    d->m = m;
    d->orders = orders;
    d->cyc = cm_engine_cycle_angle(e);
    d->t0 = e->tooth0 + M_PI / e->teeth; /* midpoint of interval 0 */
    d->gain = calloc((size_t)m + 1, sizeof *d->gain);
    d->cs = malloc((size_t)m * (size_t)nt * sizeof *d->cs);
    d->sn = malloc((size_t)m * (size_t)nt * sizeof *d->sn);
    if (!d->gain || !d->cs || !d->sn) {
        cm_deriv_free(d);
        return NULL;
    }
    for (int h = 1; h <= m; h++) {
        double x = M_PI * h / nt; /* half the phase a harmonic turns over one interval */
        d->gain[h] = x / sin(x);
        for (int k = 0; k < nt; k++) {
            d->cs[(size_t)(h - 1) * nt + k] = cos(2 * M_PI * h * k / nt);
            d->sn[(size_t)(h - 1) * nt + k] = sin(2 * M_PI * h * k / nt);
        }
    }
    return d;
}

void cm_deriv_free(cm_deriv *d)
{
    if (!d)
        return;
    free(d->gain);
    free(d->cs);
    free(d->sn);
    free(d->gcs);
    free(d->gsn);
    free(d);
}

cm_series *cm_series_alloc(const cm_deriv *d)
{
    cm_series *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->m = d->m;
    s->period = d->cyc;
    s->a = calloc((size_t)d->m + 1, sizeof *s->a);
    s->b = calloc((size_t)d->m + 1, sizeof *s->b);
    if (!s->a || !s->b) {
        cm_series_free(s);
        return NULL;
    }
    return s;
}

void cm_series_free(cm_series *s)
{
    if (!s)
        return;
    free(s->a);
    free(s->b);
    free(s);
}

void cm_series_eval(const cm_series *s, double theta, double *v, double *dv)
{
    double k = 2 * M_PI / s->period, u = k * (theta - s->t0);
    double c1 = cos(u), s1 = sin(u), c = c1, sn = s1;
    double sv = s->a0, sd = 0;
    for (int h = 1; h <= s->m; h++) {
        sv += s->a[h] * c + s->b[h] * sn;
        sd += h * k * (s->b[h] * c - s->a[h] * sn);
        double cn = c * c1 - sn * s1;
        sn = sn * c1 + c * s1;
        c = cn;
    }
    if (v)
        *v = sv;
    if (dv)
        *dv = sd;
}

static void fit_teeth(const cm_deriv *d, const double *y, cm_series *s, int sinc)
{
    double sum = 0;
    for (int k = 0; k < d->nt; k++)
        sum += y[k];
    s->t0 = d->t0;
    s->a0 = sum / d->nt;
    for (int h = 1; h <= d->m; h++) {
        const double *c = d->cs + (size_t)(h - 1) * d->nt, *sn = d->sn + (size_t)(h - 1) * d->nt;
        double ac = 0, as = 0;
        for (int k = 0; k < d->nt; k++) {
            ac += y[k] * c[k];
            as += y[k] * sn[k];
        }
        double g = sinc ? d->gain[h] : 1.0;
        s->a[h] = 2 * ac / d->nt * g;
        s->b[h] = 2 * as / d->nt * g;
    }
}

void cm_deriv_fit_teeth(const cm_deriv *d, const double *y, cm_series *s)
{
    fit_teeth(d, y, s, 0);
}

void cm_deriv_eval_teeth(const cm_deriv *d, const cm_series *s, double *v, double *dv)
{
    double kk = 2 * M_PI / d->cyc;
    for (int k = 0; k < d->nt; k++) {
        v[k] = s->a0;
        if (dv)
            dv[k] = 0;
    }
    for (int h = 1; h <= d->m; h++) {
        const double *c = d->cs + (size_t)(h - 1) * d->nt, *sn = d->sn + (size_t)(h - 1) * d->nt;
        double a = s->a[h], b = s->b[h], da = h * kk * b, db = -h * kk * a;
        for (int k = 0; k < d->nt; k++) {
            v[k] += a * c[k] + b * sn[k];
            if (dv)
                dv[k] += da * c[k] + db * sn[k];
        }
    }
}

void cm_deriv_eval_grid(cm_deriv *d, const cm_series *s, int np, double pstep, double *v,
                        double *dv)
{
    if (d->gnp != np || !d->gcs) {
        free(d->gcs);
        free(d->gsn);
        d->gcs = malloc((size_t)d->m * (size_t)np * sizeof *d->gcs);
        d->gsn = malloc((size_t)d->m * (size_t)np * sizeof *d->gsn);
        d->gnp = np;
        if (!d->gcs || !d->gsn) {
            free(d->gcs);
            free(d->gsn);
            d->gcs = d->gsn = NULL;
            d->gnp = 0;
            for (int j = 0; j < np; j++) /* no memory for tables: the slow way */
                cm_series_eval(s, j * pstep, &v[j], dv ? &dv[j] : NULL);
            return;
        }
        for (int h = 1; h <= d->m; h++)
            for (int j = 0; j < np; j++) {
                double u = 2 * M_PI * h * (j * pstep - d->t0) / d->cyc;
                d->gcs[(size_t)(h - 1) * np + j] = cos(u);
                d->gsn[(size_t)(h - 1) * np + j] = sin(u);
            }
    }
    double kk = 2 * M_PI / d->cyc;
    for (int j = 0; j < np; j++) {
        v[j] = s->a0;
        if (dv)
            dv[j] = 0;
    }
    for (int h = 1; h <= d->m; h++) {
        const double *c = d->gcs + (size_t)(h - 1) * np, *sn = d->gsn + (size_t)(h - 1) * np;
        double a = s->a[h], b = s->b[h], da = h * kk * b, db = -h * kk * a;
        for (int j = 0; j < np; j++) {
            v[j] += a * c[j] + b * sn[j];
            if (dv)
                dv[j] += da * c[j] + db * sn[j];
        }
    }
}

void cm_deriv_fit_speed(const cm_deriv *d, const double *omega, cm_series *s)
{
    fit_teeth(d, omega, s, 1);
}

void cm_deriv_fit_grid(const cm_deriv *d, const double *y, int n, double theta0, cm_series *s)
{
    s->t0 = theta0;
    double sum = 0;
    for (int h = 1; h <= d->m; h++)
        s->a[h] = s->b[h] = 0;
    /* cos, sin of u_j = 2 pi j / n by rotation from j - 1, made exact again every 64 */
    double cd = cos(2 * M_PI / n), sd = sin(2 * M_PI / n), c1 = 1, s1 = 0;
    for (int j = 0; j < n; j++) {
        if (j % 64 == 0) {
            c1 = cos(2 * M_PI * j / n);
            s1 = sin(2 * M_PI * j / n);
        } else {
            double cn = c1 * cd - s1 * sd;
            s1 = s1 * cd + c1 * sd;
            c1 = cn;
        }
        double c = c1, sn = s1;
        sum += y[j];
        for (int h = 1; h <= d->m; h++) {
            s->a[h] += y[j] * c;
            s->b[h] += y[j] * sn;
            double cn = c * c1 - sn * s1;
            sn = sn * c1 + c * s1;
            c = cn;
        }
    }
    s->a0 = sum / n;
    for (int h = 1; h <= d->m; h++) {
        s->a[h] *= 2.0 / n;
        s->b[h] *= 2.0 / n;
    }
}

void cm_series_diff(const cm_series *s, cm_series *d)
{
    double k = 2 * M_PI / s->period;
    d->m = s->m, d->period = s->period, d->t0 = s->t0;
    d->a0 = 0;
    for (int h = 1; h <= s->m; h++) {
        double a = s->a[h], b = s->b[h];
        d->a[h] = b * h * k;
        d->b[h] = -a * h * k;
    }
}

/* Harmonic h of a cycle of s->period radians passes at h w0 2 pi / period rad/s: its ratio
 * to the mode's 2 pi f1 is h times this. */
static double ratio1(const cm_series *s, double w0, double f1)
{
    return fabs(w0) / s->period / f1;
}

/* The flywheel's gain over the rigid model's at frequency ratio r (dir -1: its inverse). */
static double flywheel_gain(double r, int dir)
{
    return dir > 0 ? 1 / (1 - r * r) : 1 - r * r;
}

int cm_series_below_mode(const cm_series *s, double w0, double f1)
{
    return !(f1 > 0) || s->m * ratio1(s, w0, f1) < 0.9;
}

int cm_series_flywheel(cm_series *s, double w0, double f1, int dir)
{
    if (!(f1 > 0))
        return 0;
    if (!cm_series_below_mode(s, w0, f1))
        return -1;
    double r1 = ratio1(s, w0, f1);
    for (int h = 1; h <= s->m; h++) {
        double g = flywheel_gain(h * r1, dir);
        s->a[h] *= g;
        s->b[h] *= g;
    }
    return 0;
}

int cm_deriv_flywheel_teeth(const cm_deriv *d, double *w, double f1)
{
    if (!(f1 > 0))
        return 0;
    cm_series *s = cm_series_alloc(d);
    double *v = malloc((size_t)d->nt * sizeof *v);
    int rc = -1;
    if (s && v) {
        cm_deriv_fit_teeth(d, w, s);
        if (cm_series_below_mode(s, s->a0, f1)) {
            /* what the drive line adds: each harmonic times (gain - 1), added to w */
            double r1 = ratio1(s, s->a0, f1);
            s->a0 = 0;
            for (int h = 1; h <= s->m; h++) {
                double g1 = flywheel_gain(h * r1, +1) - 1;
                s->a[h] *= g1;
                s->b[h] *= g1;
            }
            cm_deriv_eval_teeth(d, s, v, NULL);
            for (int k = 0; k < d->nt; k++)
                w[k] += v[k];
            rc = 0;
        }
    }
    free(v);
    cm_series_free(s);
    return rc;
}

int cm_flywheel_teeth(const cm_engine *e, double f1, double omega0, double *w)
{
    if (!(f1 > 0))
        return 0;
    double orders = fmin(e->teeth / 2 - 1, floor(0.85 * f1 / (omega0 / (2 * M_PI))));
    cm_deriv *d = orders >= 1 ? cm_deriv_alloc(e, orders) : NULL;
    int rc = d ? cm_deriv_flywheel_teeth(d, w, f1) : -1;
    cm_deriv_free(d);
    return rc;
}

void cm_series_integrate(cm_series *s)
{
    double k = 2 * M_PI / s->period;
    s->a0 = 0;
    for (int h = 1; h <= s->m; h++) {
        double a = s->a[h], b = s->b[h];
        s->a[h] = -b / (h * k);
        s->b[h] = a / (h * k);
    }
}
