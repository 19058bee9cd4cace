/* calib.c — the drive-line calibration's least squares and the IMEP gain (calib.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "calib.h"
#include "geometry.h"

int cm_calib_learn_init(cm_calib_learn *L, const cm_engine *e)
{
    memset(L, 0, sizeof *L);
    L->ncyl = e->ncyl;
    L->np = cm_engine_cycle_points(e);
    L->psum = calloc((size_t)L->np * (size_t)L->ncyl, sizeof *L->psum);
    return L->psum ? 0 : -1;
}

void cm_calib_learn_free(cm_calib_learn *L)
{
    free(L->psum);
    L->psum = NULL;
}

void cm_calib_learn_harmonics(cm_calib_learn *L, int m, const double *sre, const double *sim,
                              const double *pre, const double *pim)
{
    L->m = m;
    for (int h = 1; h <= m; h++) {
        /* S conj(P) and |P|^2 */
        L->nre[h] += sre[h] * pre[h] + sim[h] * pim[h];
        L->nim[h] += sim[h] * pre[h] - sre[h] * pim[h];
        L->den[h] += pre[h] * pre[h] + pim[h] * pim[h];
    }
}

int cm_calib_learn_window(cm_calib_learn *L, const cm_engine *e, cm_analysis *a, const cm_result *r)
{
    if (r->estimator < 0 || !r->recon_ok)
        return 0;
    double sre[CM_CAL_MAXH + 1], sim[CM_CAL_MAXH + 1], pre[CM_CAL_MAXH + 1], pim[CM_CAL_MAXH + 1];
    int m = cm_recon_harmonics(cm_analysis_recon(a), sre, sim, pre, pim);
    if (m == 0)
        return 0;
    cm_calib_learn_harmonics(L, m, sre, sim, pre, pim);
    size_t pn = (size_t)L->np * (size_t)L->ncyl;
    const double *p = cm_analysis_window_pressure(a);
    for (size_t j = 0; j < pn; j++)
        L->psum[j] += p[j];
    double vd = cm_engine_swept_volume(e);
    for (int i = 0; i < L->ncyl; i++) {
        L->imep_meas += cm_cylinder_work(e, i, p + (size_t)i * L->np, L->np) / vd;
        L->imep_tpl += r->imep[i];
    }
    L->nw++;
    L->rpm += r->rpm;
    if (isfinite(r->load_Nm)) {
        L->load += r->load_Nm;
        L->nrec++;
    }
    L->tp += r->tp_rsr;
    L->pr += r->p_rsr;
    L->ncyc += cm_analysis_settings(a)->average;
    if (r->model == CM_MODEL_COMBUSTION) {
        L->rows += cm_recon_rows_rms(cm_analysis_recon(a));
        for (int i = 0; i < L->ncyl; i++) {
            double meas = cm_cylinder_work(e, i, p + (size_t)i * L->np, L->np) / vd;
            L->imep_err += fabs(r->imep[i] / meas - 1) / L->ncyl;
        }
    }
    return 1;
}

int cm_calib_gains(const cm_calib_learn *L, cm_calib *cal, int *nmeas, const char **why)
{
    memset(cal, 0, sizeof *cal);
    *nmeas = 0;
    *why = NULL;
    if (L->nw == 0 || L->m == 0) {
        *why = "no window with pressures: a calibration needs them";
        return -1;
    }
    cal->m = L->m;
    double pmaxh = 0;
    int measured[CM_CAL_MAXH + 1];
    for (int h = 1; h <= L->m; h++)
        pmaxh = fmax(pmaxh, L->den[h]);
    for (int h = 1; h <= L->m; h++) {
        measured[h] = L->den[h] >= CM_CALIB_MEASURED * CM_CALIB_MEASURED * pmaxh && L->den[h] > 0;
        if (measured[h]) {
            cal->re[h] = L->nre[h] / L->den[h];
            cal->im[h] = L->nim[h] / L->den[h];
            ++*nmeas;
        }
    }
    if (*nmeas == 0) {
        *why = "no torque in the pressures";
        return -1;
    }
    for (int h = 1; h <= L->m; h++) {
        if (measured[h])
            continue;
        int lo = h - 1, hi = h + 1;
        while (lo >= 1 && !measured[lo])
            lo--;
        while (hi <= L->m && !measured[hi])
            hi++;
        if (lo < 1)
            lo = hi;
        if (hi > L->m)
            hi = lo;
        double f = hi == lo ? 0 : (double)(h - lo) / (hi - lo);
        cal->re[h] = (1 - f) * cal->re[lo] + f * cal->re[hi];
        cal->im[h] = (1 - f) * cal->im[lo] + f * cal->im[hi];
    }
    cal->rpm = L->rpm / L->nw;
    cal->load_Nm = L->nrec ? L->load / L->nrec : NAN;
    cal->windows = L->nw;
    return 0;
}

void cm_calib_mean_pressure(const cm_calib_learn *L, double *mean)
{
    size_t pn = (size_t)L->np * (size_t)L->ncyl;
    for (size_t j = 0; j < pn; j++)
        mean[j] = L->nw ? L->psum[j] / L->nw : 0;
}

double cm_calib_imep_gain(const cm_calib_learn *L)
{
    if (L->nw && L->imep_tpl > 0 && L->imep_meas > 0)
        return L->imep_meas / L->imep_tpl;
    return 0;
}
