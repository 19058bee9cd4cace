/* wheel.c — the tooth wheel's pitch errors from operating points with pressures (wheel.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_multifit.h>

#include "deriv.h"
#include "geometry.h"
#include "model.h"
#include "wheel.h"

/* The forward model's tooth speeds at the flywheel, with compliance c = 1 / f1^2 [s^2]. */
static int model(const cm_engine *e, cm_fwd *f, const cm_fwd_params *prm, double c, double omega0,
                 double *w)
{
    cm_fwd_result r;
    if (cm_fwd_periodic(f, prm, omega0, w, &r) != CM_FWD_OK)
        return -1;
    return c > 0 ? cm_flywheel_teeth(e, 1 / sqrt(c), omega0, w) : 0;
}

/* Interval k of point s is filled in, not measured: the point's own marks, or the pattern. */
static int is_filled(const cm_engine *e, const unsigned char *const *filled, int s, int k)
{
    return filled && filled[s] ? filled[s][k] != 0 : cm_engine_interval_filled(e, k);
}

int cm_wheel_learn(const cm_engine *e, int S, const double *const *w, const double *const *p,
                   const unsigned char *const *filled, double *err, cm_wheel_fit *fit)
{
    memset(fit, 0, sizeof *fit);
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e), z = e->teeth;
    int ncol = 2 + 2 * S;
    size_t rows = (size_t)S * (size_t)nt;
    double f1 = e->crank_mode_hz, c = f1 > 0 ? 1 / (f1 * f1) : 0;
    /* the compliance step: 5 % of it, or that of a 3 kHz mode on a rigid crank */
    double dc = c > 0 ? 0.05 * c : 1.0 / (3000.0 * 3000.0);
    const double dje = 1e-3, dt = 10.0; /* relative J_E step; harmonic torque step [N m] */
    cm_fwd *f = cm_fwd_alloc(e);
    double *tq = malloc((size_t)np * sizeof *tq), *m = malloc(5 * (size_t)nt * sizeof *m);
    double *rho = malloc(rows * sizeof *rho);
    gsl_matrix *X = gsl_matrix_calloc(rows, (size_t)ncol), *cov = NULL;
    gsl_vector *y = gsl_vector_alloc(rows), *x = gsl_vector_alloc((size_t)ncol);
    gsl_multifit_linear_workspace *ws = gsl_multifit_linear_alloc(rows, (size_t)ncol);
    double *scale = calloc((size_t)ncol, sizeof *scale), *gm = calloc((size_t)z, sizeof *gm);
    double *cmean = calloc((size_t)z * (size_t)ncol, sizeof *cmean); /* column means a tooth */
    int *per = calloc((size_t)z, sizeof *per);
    int status = -1;
    fit->why = "out of memory";
    if (!f || !tq || !m || !rho || !X || !y || !x || !ws || !scale || !gm || !cmean || !per)
        goto out;
    cov = gsl_matrix_alloc((size_t)ncol, (size_t)ncol);
    if (!cov)
        goto out;
    fit->why = "the forward model failed on a point";
    for (int s = 0; s < S; s++) {
        double omega0 = 0;
        int nm = 0; /* the mean speed of the measured intervals only */
        for (int k = 0; k < nt; k++)
            if (!is_filled(e, filled, s, k))
                omega0 += w[s][k], nm++;
        if (nm == 0) {
            fit->why = "a point with no measured tooth interval";
            goto out;
        }
        omega0 /= nm;
        cm_gas_torque_table(e, p[s], (size_t)np, tq);
        if (cm_fwd_set_torque_table(f, tq, (size_t)np) != CM_FWD_OK)
            goto out;
        cm_fwd_params prm = cm_fwd_params_nominal(e), pj = prm, ps = prm, pc = prm;
        pj.je *= 1 + dje;
        ps.ts = dt;
        pc.tc = dt;
        double *m0 = m, *mj = m + nt, *mc = m + 2 * nt, *ma = m + 3 * nt, *mb = m + 4 * nt;
        if (model(e, f, &prm, c, omega0, m0) || model(e, f, &pj, c, omega0, mj) ||
            model(e, f, &prm, c + dc, omega0, mc) || model(e, f, &ps, c, omega0, ma) ||
            model(e, f, &pc, c, omega0, mb))
            goto out;
        for (int k = 0; k < nt; k++) {
            size_t r = (size_t)s * nt + k;
            rho[r] = w[s][k] / m0[k] - 1;
            gsl_matrix_set(X, r, 0, (mj[k] / m0[k] - 1) / dje);
            gsl_matrix_set(X, r, 1, (mc[k] / m0[k] - 1) / dc);
            gsl_matrix_set(X, r, (size_t)(2 + 2 * s), (ma[k] / m0[k] - 1) / dt);
            gsl_matrix_set(X, r, (size_t)(3 + 2 * s), (mb[k] / m0[k] - 1) / dt);
            if (is_filled(e, filled, s, k)) { /* filled in, not measured: learn nothing */
                rho[r] = 0;
                for (int q = 0; q < ncol; q++)
                    gsl_matrix_set(X, r, (size_t)q, 0);
            }
        }
    }
    /* take out each tooth's mean over the points (and over a four-stroke's two turns):
     * what is left holds no e; keep the means of rho and of each column for e after */
    for (size_t r = 0; r < rows; r++)
        if (!is_filled(e, filled, (int)(r / (size_t)nt), (int)(r % (size_t)nt)))
            per[(r % (size_t)nt) % z]++; /* measured equations per wheel tooth */
    for (size_t r = 0; r < rows; r++) {
        int j = (int)(r % (size_t)nt) % z;
        if (!per[j])
            continue;
        gm[j] += rho[r] / per[j];
        for (int q = 0; q < ncol; q++)
            cmean[(size_t)j * ncol + q] += gsl_matrix_get(X, r, (size_t)q) / per[j];
    }
    for (size_t r = 0; r < rows; r++) {
        int j = (int)(r % (size_t)nt) % z;
        if (is_filled(e, filled, (int)(r / (size_t)nt), (int)(r % (size_t)nt))) {
            gsl_vector_set(y, r, 0); /* stays a zero row */
            continue;
        }
        gsl_vector_set(y, r, rho[r] - gm[j]);
        for (int q = 0; q < ncol; q++)
            gsl_matrix_set(X, r, (size_t)q,
                           gsl_matrix_get(X, r, (size_t)q) - cmean[(size_t)j * ncol + q]);
    }
    /* columns of unit size, so that the condition number says what the points can tell */
    for (int q = 0; q < ncol; q++) {
        gsl_vector_view col = gsl_matrix_column(X, (size_t)q);
        double nrm = gsl_blas_dnrm2(&col.vector);
        scale[q] = nrm > 0 ? nrm : 1;
        gsl_vector_scale(&col.vector, 1 / scale[q]);
    }
    double chisq;
    fit->why = "least squares failed";
    if (gsl_multifit_linear(X, y, x, cov, &chisq, ws))
        goto out;
    fit->rcond = gsl_multifit_linear_rcond(ws);
    if (!(fit->rcond > 1e-4)) {
        fit->why = "the points do not tell the wheel from the engine: they must differ in "
                   "load or speed (two at least)";
        goto out;
    }
    /* e takes each tooth's mean over the points exactly: what is left is the least
     * squares' residual */
    double r0 = 0;
    for (size_t r = 0; r < rows; r++)
        r0 += rho[r] * rho[r];
    fit->rms0 = 100 * sqrt(r0 / rows);
    fit->rms1 = 100 * sqrt(chisq / rows);
    for (int q = 0; q < ncol; q++)
        gsl_vector_set(x, (size_t)q, gsl_vector_get(x, (size_t)q) / scale[q]);
    /* e_j = -(mean rho - the fitted terms' mean) */
    double emean = 0;
    for (int j = 0; j < z; j++) {
        double v = gm[j];
        for (int q = 0; q < ncol; q++)
            v -= gsl_vector_get(x, (size_t)q) * cmean[(size_t)j * ncol + q];
        gm[j] = -v;
        emean += gm[j] / z;
    }
    /* the first order of e (the wheel's eccentricity) and each point's harmonic torque move
     * the speed alike: the points cannot tell them apart, and the least squares leaves that
     * part to chance. It is left out: identification's Delta T and the drive-line
     * calibration take the first order as it is. */
    double a1 = 0, b1 = 0;
    for (int j = 0; j < z; j++) {
        double u = 2 * M_PI * (j + 0.5) / z;
        a1 += 2.0 / z * (gm[j] - emean) * cos(u);
        b1 += 2.0 / z * (gm[j] - emean) * sin(u);
    }
    for (int j = 0; j < z; j++) {
        double u = 2 * M_PI * (j + 0.5) / z;
        gm[j] -= emean + a1 * cos(u) + b1 * sin(u);
    }
    for (int k = 0; k < nt; k++)
        err[k] = per[k % z] ? gm[k % z] : 0; /* a tooth never measured: no error learned */
    fit->rms_deg = cm_wheel_rms_deg(e, err);
    /* the fluctuation goes as 1 / J_E: the linear step a (dje a time) is one of 1 / J_E */
    double a = gsl_vector_get(x, 0);
    fit->je_rel = a < 1 ? a / (1 - a) : NAN;
    double cf = c + gsl_vector_get(x, 1);
    fit->mode_hz = cf > 0 ? 1 / sqrt(cf) : 0;
    fit->why = NULL;
    status = 0;
out:
    free(per);
    free(cmean);
    cm_fwd_free(f);
    free(tq);
    free(m);
    free(rho);
    free(scale);
    free(gm);
    if (X)
        gsl_matrix_free(X);
    if (cov)
        gsl_matrix_free(cov);
    if (y)
        gsl_vector_free(y);
    if (x)
        gsl_vector_free(x);
    if (ws)
        gsl_multifit_linear_free(ws);
    return status;
}

void cm_wheel_apply(const cm_engine *e, const double *err, double *omega)
{
    int nt = cm_engine_cycle_teeth(e);
    for (int k = 0; k < nt; k++)
        omega[k] *= 1 + err[k];
}

double cm_wheel_rms_deg(const cm_engine *e, const double *err)
{
    double ss = 0;
    for (int k = 0; k < e->teeth; k++)
        ss += err[k] * err[k];
    return sqrt(ss / e->teeth) * 360.0 / e->teeth;
}
