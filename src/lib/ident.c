/* ident.c — the three estimators of thesis chapter 4. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_multifit.h>

#include "ident.h"

#define P0 1e4 /* initial covariance of lsef, in scaled units: a vague prior */

struct cm_ident {
    const cm_engine *e;
    cm_ident_settings s;
    int nsamp;
    double scale; /* omega' column divided by this (max |omega'| of the first cycle) */
    int started;
    double p[CM_NPAR];           /* scaled parameters */
    double P[CM_NPAR * CM_NPAR]; /* lsef covariance (discrete) or information (bounded) */
    /* sls window: rows of the last `window` cycles */
    int wcap, wcount, wnext;
    double *X, *Y; /* wcap * nsamp rows */
    gsl_multifit_linear_workspace *mw;
    int mw_rows;
    double *traj;
    unsigned char *skip; /* [nsamp] 1: no row from this tooth interval (filled in) */
};

void cm_ident_defaults(cm_ident_settings *s)
{
    s->estimator = CM_EST_LSEF;
    s->lambda = 0.995; /* memory of about 200 tooth samples: under two revolutions */
    s->gain = 0.1;     /* normalised: a memory of some 40 tooth samples; 0.5 follows the noise */
    s->ge_plain = 0;
    s->lsef_bounded = 0;
    s->window = 1;
    s->form = CM_FORM_SPEED;
}

const char *cm_est_name(int est)
{
    return est == CM_EST_SLS ? "sls" : est == CM_EST_GE ? "ge" : "lsef";
}

const char *cm_form_name(int form)
{
    return form == CM_FORM_SPEED ? "speed" : form == CM_FORM_ENERGY ? "energy" : "torque";
}

int cm_est_parse(const char *name)
{
    if (strcmp(name, "sls") == 0)
        return CM_EST_SLS;
    if (strcmp(name, "ge") == 0)
        return CM_EST_GE;
    if (strcmp(name, "lsef") == 0)
        return CM_EST_LSEF;
    return -1;
}

static void lsef_init(cm_ident *id)
{
    memset(id->P, 0, sizeof id->P);
    for (int i = 0; i < CM_NPAR; i++)
        id->P[i * CM_NPAR + i] = id->s.lsef_bounded ? 1.0 / P0 : P0;
}

cm_ident *cm_ident_alloc(const cm_engine *e, int nsamp)
{
    cm_ident *id = calloc(1, sizeof *id);
    if (!id)
        return NULL;
    id->e = e;
    id->nsamp = nsamp;
    id->traj = malloc((size_t)nsamp * sizeof *id->traj);
    if (!id->traj) {
        free(id);
        return NULL;
    }
    /* rows at filled tooth intervals: the engine's pattern until a cycle says otherwise */
    id->skip = calloc((size_t)nsamp, 1);
    if (!id->skip) {
        cm_ident_free(id);
        return NULL;
    }
    cm_ident_set_skip(id, NULL);
    cm_ident_defaults(&id->s);
    cm_ident_reset(id);
    return id;
}

void cm_ident_set_skip(cm_ident *id, const unsigned char *filled)
{
    int tooth_rows = id->nsamp == cm_engine_cycle_teeth(id->e);
    for (int k = 0; k < id->nsamp; k++)
        id->skip[k] = (unsigned char)(filled ? filled[k] != 0
                                             : tooth_rows && cm_engine_interval_filled(id->e, k));
}

void cm_ident_free(cm_ident *id)
{
    if (!id)
        return;
    free(id->X);
    free(id->Y);
    free(id->traj);
    free(id->skip);
    if (id->mw)
        gsl_multifit_linear_free(id->mw);
    free(id);
}

void cm_ident_reset(cm_ident *id)
{
    id->started = 0;
    id->wcount = id->wnext = 0;
    lsef_init(id);
}

void cm_ident_set(cm_ident *id, const cm_ident_settings *s)
{
    int form_changed = s->form != id->s.form;
    int bounded_changed = s->lsef_bounded != id->s.lsef_bounded || form_changed;
    int window_changed = s->window != id->s.window;
    id->s = *s;
    if (form_changed)
        id->started = 0; /* another regression: its own scale and starting point */
    if (bounded_changed)
        lsef_init(id);
    if (window_changed)
        id->wcount = id->wnext = 0;
}

const cm_ident_settings *cm_ident_get(const cm_ident *id)
{
    return &id->s;
}

static void row(const cm_ident *id, double theta, double x, double *phi)
{
    phi[0] = x / id->scale;
    if (id->s.form == CM_FORM_TORQUE) {
        phi[1] = -sin(theta);
        phi[2] = -cos(theta);
        phi[3] = -1.0;
    } else if (id->s.form == CM_FORM_SPEED) {
        phi[1] = cos(theta);
        phi[2] = sin(theta);
        phi[3] = 1.0;
    } else {
        phi[1] = cos(theta);
        phi[2] = -sin(theta);
        phi[3] = 1.0;
    }
}

static double dot(const double *a, const double *b)
{
    double s = 0;
    for (int i = 0; i < CM_NPAR; i++)
        s += a[i] * b[i];
    return s;
}

/* J_E from the first parameter, whatever the form */
static double je_of(const cm_ident *id, const double *p)
{
    return id->s.form == CM_FORM_SPEED ? id->scale / p[0] : p[0] / id->scale;
}

static void finish(const cm_ident *id, const double *p, cm_ident_result *r)
{
    r->je = je_of(id, p);
    if (id->s.form == CM_FORM_SPEED) {
        r->ts = -p[1] * r->je;
        r->tc = p[2] * r->je;
        r->c0 = -p[3] * r->je;
    } else {
        r->ts = p[1];
        r->tc = p[2];
        r->c0 = p[3];
    }
    r->th = hypot(r->ts, r->tc);
    double g = atan2(r->tc, r->ts) * 180 / M_PI;
    r->gamma_deg = g < 0 ? g + 360 : g;
    r->ok = isfinite(r->je) && isfinite(r->th) && isfinite(r->c0) && r->je > 0;
    if (!r->ok && !r->why)
        r->why = "the estimate diverged";
}

static void traj_stats(const double *t, int n, double *mean, double *sd)
{
    double m = 0, s = 0;
    for (int k = 0; k < n; k++)
        m += t[k];
    m /= n;
    for (int k = 0; k < n; k++)
        s += (t[k] - m) * (t[k] - m);
    *mean = m;
    *sd = sqrt(s / n);
}

static void sls(cm_ident *id, const double *theta, const double *wdot, const double *y,
                cm_ident_result *r)
{
    int n = id->nsamp;
    if (id->wcap != id->s.window) {
        free(id->X);
        free(id->Y);
        id->wcap = id->s.window;
        id->X = malloc((size_t)id->wcap * (size_t)n * CM_NPAR * sizeof *id->X);
        id->Y = malloc((size_t)id->wcap * (size_t)n * sizeof *id->Y);
        id->wcount = id->wnext = 0;
        if (!id->X || !id->Y) {
            id->wcap = 0;
            r->why = cm_oom;
            return;
        }
    }
    double *X = id->X + (size_t)id->wnext * (size_t)n * CM_NPAR, *Y = id->Y + (size_t)id->wnext * n;
    for (int k = 0; k < n; k++) {
        row(id, theta[k], wdot[k], X + (size_t)k * CM_NPAR);
        Y[k] = y[k];
        if (id->skip[k]) /* a zero row: no part in the solution */
            memset(X + (size_t)k * CM_NPAR, 0, CM_NPAR * sizeof *X), Y[k] = 0;
    }
    id->wnext = (id->wnext + 1) % id->wcap;
    if (id->wcount < id->wcap)
        id->wcount++;
    int rows = id->wcount * n;
    if (!id->mw || id->mw_rows != rows) {
        if (id->mw)
            gsl_multifit_linear_free(id->mw);
        id->mw = gsl_multifit_linear_alloc((size_t)rows, CM_NPAR);
        id->mw_rows = rows;
    }
    gsl_matrix_view Xv = gsl_matrix_view_array(id->X, (size_t)rows, CM_NPAR);
    gsl_vector_view Yv = gsl_vector_view_array(id->Y, (size_t)rows);
    double c[CM_NPAR], cov[CM_NPAR * CM_NPAR], chisq;
    gsl_vector_view cv = gsl_vector_view_array(c, CM_NPAR);
    gsl_matrix_view covv = gsl_matrix_view_array(cov, CM_NPAR, CM_NPAR);
    if (!id->mw ||
        gsl_multifit_linear(&Xv.matrix, &Yv.vector, &cv.vector, &covv.matrix, &chisq, id->mw)) {
        r->why = "least squares failed";
        return;
    }
    r->rcond = gsl_multifit_linear_rcond(id->mw);
    if (!(r->rcond > 1e-8)) {
        r->why = "ill-posed window: the speed does not excite J_E (condition number too large)";
        return;
    }
    memcpy(id->p, c, sizeof c);
    finish(id, c, r);
    r->je_mean = r->je;
    /* standard error of the estimate (speed form: of 1/a, to first order) */
    r->je_std = id->s.form == CM_FORM_SPEED ? sqrt(cov[0]) * r->je * r->je / id->scale
                                            : sqrt(cov[0]) / id->scale;
}

static void ge(cm_ident *id, const double *theta, const double *wdot, const double *y,
               cm_ident_result *r)
{
    double h = 2 * M_PI / id->e->teeth;
    for (int k = 0; k < id->nsamp; k++) {
        double phi[CM_NPAR];
        if (id->skip[k]) {
            id->traj[k] = je_of(id, id->p);
            continue;
        }
        row(id, theta[k], wdot[k], phi);
        double e = y[k] - dot(phi, id->p);
        double g = id->s.ge_plain ? id->s.gain * h : id->s.gain / (1.0 + dot(phi, phi));
        for (int i = 0; i < CM_NPAR; i++)
            id->p[i] += g * phi[i] * e;
        id->traj[k] = je_of(id, id->p);
    }
    finish(id, id->p, r);
    traj_stats(id->traj, id->nsamp, &r->je_mean, &r->je_std);
}

/* Discrete recursive least squares with forgetting factor lambda. */
static void lsef_discrete(cm_ident *id, const double *phi, double e)
{
    double Pphi[CM_NPAR], lam = id->s.lambda;
    for (int i = 0; i < CM_NPAR; i++)
        Pphi[i] = dot(id->P + i * CM_NPAR, phi);
    double den = lam + dot(phi, Pphi);
    for (int i = 0; i < CM_NPAR; i++)
        id->p[i] += Pphi[i] / den * e;
    for (int i = 0; i < CM_NPAR; i++)
        for (int j = 0; j < CM_NPAR; j++)
            id->P[i * CM_NPAR + j] = (id->P[i * CM_NPAR + j] - Pphi[i] * Pphi[j] / den) / lam;
}

/* Bounded-gain continuous form (Slotine & Li; thesis 4.13-4.15 with the forgetting term's
 * sign corrected): d Psi/d theta = lambda(theta) Psi - Psi phi phi' Psi, lambda = lambda0
 * (1 - |Psi| / k0). It is integrated in the information form R = Psi^-1, dR/dtheta =
 * -lambda R + phi phi', by implicit steps of one tooth pitch (stable for any excitation),
 * and dp/dtheta = Psi phi e solved with a Cholesky factor of R, never an inverse. lambda0
 * is the rate of the discrete factor, -ln(lambda) per pitch; k0 = 2 P0 bounds the gain. */
static void lsef_bounded(cm_ident *id, const double *phi, double e)
{
    double h = 2 * M_PI / id->e->teeth;
    double lam0 = -log(id->s.lambda) / h, k0 = 2 * P0;
    double *R = id->P;
    /* |Psi| = 1 / smallest eigenvalue of R; Gershgorin's lower bound on that eigenvalue
     * bounds |Psi| from above, so forgetting eases off early rather than late. */
    double lmin = INFINITY;
    for (int i = 0; i < CM_NPAR; i++) {
        double off = 0;
        for (int j = 0; j < CM_NPAR; j++)
            if (j != i)
                off += fabs(R[i * CM_NPAR + j]);
        double g = R[i * CM_NPAR + i] - off;
        if (g < lmin)
            lmin = g;
    }
    double psi_norm = lmin > 0 ? 1.0 / lmin : k0;
    double lam = lam0 * (1.0 - psi_norm / k0);
    if (lam < 0)
        lam = 0;
    for (int i = 0; i < CM_NPAR; i++)
        for (int j = 0; j < CM_NPAR; j++)
            R[i * CM_NPAR + j] = (R[i * CM_NPAR + j] + h * phi[i] * phi[j]) / (1 + h * lam);
    double L[CM_NPAR * CM_NPAR], x[CM_NPAR];
    memcpy(L, R, sizeof L);
    gsl_matrix_view Lv = gsl_matrix_view_array(L, CM_NPAR, CM_NPAR);
    gsl_vector_view xv = gsl_vector_view_array(x, CM_NPAR);
    gsl_vector_const_view bv = gsl_vector_const_view_array(phi, CM_NPAR);
    if (gsl_linalg_cholesky_decomp1(&Lv.matrix) ||
        gsl_linalg_cholesky_solve(&Lv.matrix, &bv.vector, &xv.vector))
        return;
    for (int i = 0; i < CM_NPAR; i++)
        id->p[i] += h * x[i] * e;
}

static void lsef(cm_ident *id, const double *theta, const double *wdot, const double *y,
                 cm_ident_result *r)
{
    for (int k = 0; k < id->nsamp; k++) {
        double phi[CM_NPAR];
        if (id->skip[k]) {
            id->traj[k] = je_of(id, id->p);
            continue;
        }
        row(id, theta[k], wdot[k], phi);
        double e = y[k] - dot(phi, id->p);
        if (id->s.lsef_bounded)
            lsef_bounded(id, phi, e);
        else
            lsef_discrete(id, phi, e);
        id->traj[k] = je_of(id, id->p);
    }
    finish(id, id->p, r);
    traj_stats(id->traj, id->nsamp, &r->je_mean, &r->je_std);
}

void cm_ident_cycle(cm_ident *id, const double *theta, const double *x, const double *y,
                    cm_ident_result *r)
{
    memset(r, 0, sizeof *r);
    r->je = r->ts = r->tc = r->c0 = r->th = r->gamma_deg = NAN;
    r->je_mean = r->je_std = r->rcond = NAN;
    int n = id->nsamp;
    if (!id->started) {
        double mx = 0, mw = 0, my = 0;
        for (int k = 0; k < n; k++) {
            mx = fmax(mx, fabs(x[k]));
            mw += x[k] / n;
            my += y[k] / n;
        }
        if (!(mx > 0) || !isfinite(mx)) {
            r->why = "no excitation: the speed does not fluctuate";
            return;
        }
        /* start from the engine file's J_E, no harmonic torque, and the constant that
         * closes the mean of the first cycle */
        id->scale = mx;
        id->p[1] = id->p[2] = 0;
        if (id->s.form == CM_FORM_SPEED) {
            id->p[0] = mx / id->e->je;
            id->p[3] = my - mw / id->e->je;
        } else {
            id->p[0] = id->e->je * mx;
            id->p[3] = id->s.form == CM_FORM_TORQUE ? id->e->je * mw - my : my - id->e->je * mw;
        }
        id->started = 1;
    }
    if (id->s.estimator == CM_EST_SLS)
        sls(id, theta, x, y, r);
    else if (id->s.estimator == CM_EST_GE)
        ge(id, theta, x, y, r);
    else
        lsef(id, theta, x, y, r);
    if (!r->ok) {
        /* never print a diverged estimate; start again from the engine file next cycle */
        if (id->s.estimator != CM_EST_SLS)
            cm_ident_reset(id);
        r->je = r->ts = r->tc = r->c0 = r->th = r->gamma_deg = NAN;
        r->je_mean = r->je_std = NAN;
    }
}

const double *cm_ident_trajectory(const cm_ident *id)
{
    return id->traj;
}
