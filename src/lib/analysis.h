/* analysis.h — what crankmon computes for one cycle, with the workspaces it needs allocated
 * once per engine. No I/O: the caller hands in the measured tooth speeds and, where the test
 * cell has them, the cylinder pressures. */
#ifndef CM_ANALYSIS_H
#define CM_ANALYSIS_H

#include "engine.h"
#include "model.h"

/* One row of results (FORMATS.md §3). NAN marks a value not computed for this cycle. */
typedef struct cm_result {
    long cycle;     /* last cycle of the window */
    double rpm;     /* mean speed [rpm] */
    double dw_rms;  /* forward-model velocity residual [rad/s] */
    double dw_rsr;  /* [%] */
    double load_Nm; /* brake torque that closes the model's work over the cycle [N m] */
} cm_result;

typedef struct cm_analysis cm_analysis;

cm_analysis *cm_analysis_alloc(const cm_engine *e);
void cm_analysis_free(cm_analysis *a);

/* Status of cm_analysis_cycle. */
enum { CM_AN_OK = 0, CM_AN_NOFWD = 1 /* forward model failed: dw_* are NAN */ };

/* Analyse one cycle: omega [nteeth] tooth-averaged speeds [rad/s] (interval k starts at
 * tooth edge k); p [ncyl * np] gauge pressures [Pa] or NULL. rpm is the cycle's mean speed.
 * Fills res (cycle number is the caller's). */
int cm_analysis_cycle(cm_analysis *a, const double *omega, const double *p, double rpm,
                      cm_result *res);

/* The model's tooth speeds of the last analysed cycle with pressures [rad/s] (nteeth). */
const double *cm_analysis_model_speed(const cm_analysis *a);

#endif
