/* analysis.c — the per-cycle pipeline: forward model against the measured speed. */
#include <math.h>
#include <stdlib.h>

#include "analysis.h"
#include "stats.h"

struct cm_analysis {
    const cm_engine *e;
    int nteeth, np;
    cm_fwd *fwd;
    double *tq, *wmodel;
};

cm_analysis *cm_analysis_alloc(const cm_engine *e)
{
    cm_analysis *a = calloc(1, sizeof *a);
    if (!a)
        return NULL;
    a->e = e;
    a->nteeth = cm_engine_cycle_teeth(e);
    a->np = cm_engine_cycle_points(e);
    a->fwd = cm_fwd_alloc(e);
    a->tq = malloc((size_t)a->np * sizeof *a->tq);
    a->wmodel = malloc((size_t)a->nteeth * sizeof *a->wmodel);
    if (!a->fwd || !a->tq || !a->wmodel) {
        cm_analysis_free(a);
        return NULL;
    }
    return a;
}

void cm_analysis_free(cm_analysis *a)
{
    if (!a)
        return;
    cm_fwd_free(a->fwd);
    free(a->tq);
    free(a->wmodel);
    free(a);
}

int cm_analysis_cycle(cm_analysis *a, const double *omega, const double *p, double rpm,
                      cm_result *res)
{
    res->rpm = rpm;
    res->dw_rms = res->dw_rsr = res->load_Nm = NAN;
    if (!p)
        return CM_AN_OK;
    cm_gas_torque_table(a->e, p, (size_t)a->np, a->tq);
    cm_fwd_params prm = cm_fwd_params_nominal(a->e);
    cm_fwd_result fr;
    double omega0 = cm_mean(omega, (size_t)a->nteeth);
    if (cm_fwd_set_torque_table(a->fwd, a->tq, (size_t)a->np) != CM_FWD_OK ||
        cm_fwd_periodic(a->fwd, &prm, omega0, a->wmodel, &fr) != CM_FWD_OK)
        return CM_AN_NOFWD;
    res->dw_rms = cm_rms_residual(omega, a->wmodel, (size_t)a->nteeth);
    res->dw_rsr = cm_rsr(omega, a->wmodel, (size_t)a->nteeth);
    res->load_Nm = -fr.tl;
    return CM_AN_OK;
}

const double *cm_analysis_model_speed(const cm_analysis *a)
{
    return a->wmodel;
}
