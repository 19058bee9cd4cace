/* recon.h — cylinder pressure from flywheel speed (thesis ch. 5, crankmon-model(7)).
 *
 * The gas-pressure torque comes from the measured speed by inverse dynamics,
 *     T_p = J(theta) omega' + K(theta) omega^2 + b omega - T_l - Delta T,
 * within the analysis band (orders up to the derivative's cut-off; the mean is not
 * observable from speed). A drive-line calibration, learned from a run with pressures,
 * may correct each order's gain and phase. Its orders are fitted by one pressure template
 * per cylinder,
 *     P_i(psi) = Pmax / (w^2 z^2 + 1) - P0,  psi = theta - phi_i - theta_pk,
 *     z = sin(psi / 2) (two-stroke) or 2 sin(psi / 4) (four-stroke: one pulse in 720 deg,
 *         the same shape near the peak),
 * so that T_p = sum_i dP_i A_p r P_i(theta) c1(theta - phi_i), by least squares over the
 * harmonics (GSL SVD, with standard errors). theta_pk is estimated from the data, one for
 * the engine, by minimising the fit's residual. Reconstructed pressure: dP_i P_i(theta).
 * Optionally (template refine on) w and theta_pk are then refined per cylinder with GSL
 * gsl_multifit_nlinear, and the refinement is kept only where it improves the fit by more
 * than its 2 N extra parameters can (Akaike's criterion over the 2 M harmonic rows). */
#ifndef CM_RECON_H
#define CM_RECON_H

#include "combust.h"
#include "deriv.h"
#include "engine.h"

typedef struct cm_tpl {
    double w, pmax, p0; /* [-], [Pa], [Pa] */
    double peak;        /* theta_pk [rad]: the starting value when estimated */
    int estimate_peak;  /* search theta_pk in the data */
    int refine;         /* refine w and theta_pk per cylinder by non-linear least squares */
    int model;          /* CM_MODEL_*: the pressure model of the reconstruction */
} cm_tpl;

/* The pressure models: the thesis's symmetric template (5.5), or the physical model of
 * combust.h (the default; it needs a commissioning: without one the template serves). */
enum { CM_MODEL_THESIS, CM_MODEL_COMBUSTION };

/* Complex gain per cycle harmonic of the drive line: torque from speed = G_h x torque
 * from pressures. m = 0: no calibration. */
#define CM_CAL_MAXH 64
typedef struct cm_calib {
    int m;
    double re[CM_CAL_MAXH + 1], im[CM_CAL_MAXH + 1];
    double rpm, load_Nm; /* where it was learned */
    long windows;
    double imep_gain; /* measured IMEP over the template's on that run (0: none) */
    cm_comb comb;     /* the combustion model learned on that run (comb.ok = 0: none) */
} cm_calib;

typedef struct cm_recon_result {
    int ok;
    const char *why;
    double dp[CM_MAX_CYL], dp_se[CM_MAX_CYL];
    double pmax[CM_MAX_CYL]; /* peak of the reconstructed pressure [Pa] */
    double thpk[CM_MAX_CYL]; /* its angle after that cylinder's TDC [rad] */
    double imep[CM_MAX_CYL]; /* [Pa] */
    double peak;             /* theta_pk used [rad] */
    double fit_rsr;          /* template fit residual over the speed torque, in band [%] */
    double tp_rms, tp_rsr;   /* against the measured pressures' torque [N m, %] */
    double p_rms, p_rsr;     /* pressure, mean over the cylinders [Pa, %] */
    double p_rsr_max;        /* the worst cylinder [%] */
    int refined;             /* the per-cylinder refinement was kept */
    double w[CM_MAX_CYL];    /* the width each cylinder was fitted with */
    int model;               /* CM_MODEL_* that made these figures */
    double ca50[CM_MAX_CYL]; /* combustion model: 50 % of the heat released [rad after TDC] */
    double pman;             /* combustion model: manifold pressure, gauge [Pa] */
    int timing_flag;         /* combustion model: 1 when the timing fit did not converge and
                              * the last good estimate is held; 0 when it did; -1 n/a */
} cm_recon_result;

typedef struct cm_recon cm_recon;

cm_recon *cm_recon_alloc(const cm_engine *e);
void cm_recon_free(cm_recon *r);
/* Forget the last window: no pressures to give, and the combustion model's next timing
 * fit starts from the commissioning values, not from another recording's estimate. */
void cm_recon_reset(cm_recon *r);

/* The window's tooth speeds omega[nteeth] (ensemble average) [rad/s]; load [N m] where
 * known (else NAN: only the fluctuation is used); ts, tc a harmonic torque to remove [N m];
 * cal or NULL; p (measured pressures, ncyl * np [Pa]) or NULL, used only for the errors. */
int cm_recon_window(cm_recon *r, const cm_deriv *d, const cm_tpl *tpl, const double *omega,
                    double load, const cm_calib *cal, const double *p, cm_recon_result *res);

/* The speed torque's and the pressures' torque's complex harmonics of the last window with
 * pressures (for learning a calibration): h = 1..m; returns m, 0 if none. */
int cm_recon_harmonics(const cm_recon *r, double *s_re, double *s_im, double *p_re, double *p_im);

/* The template of cylinder i at crank angle theta [Pa]: its peak at phi_i + peak. */
double cm_tpl_pressure(const cm_engine *e, const cm_tpl *t, int i, double peak, double theta);
/* Fit the template's w, Pmax, P0 and peak to measured pressures p (ncyl * np [Pa], one
 * cycle or an average) by least squares over all cylinders: a grid over w and the peak
 * angle, Pmax and P0 linear at each point. Returns the RSR of the fit [%]. */
double cm_tpl_fit(const cm_engine *e, const double *p, cm_tpl *t);

/* The combustion model's torque residual per row of the last window [N m] (NAN: none). */
double cm_recon_rows_rms(const cm_recon *r);

/* Reconstructed pressures of the last window: ncyl * np gauge [Pa], as the recording's. */
const double *cm_recon_pressure(cm_recon *r);

#endif
