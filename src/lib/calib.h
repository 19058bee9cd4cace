/* calib.h — the drive-line calibration's least squares, learned from a commissioning run
 * with pressures (crankmon-model(7), "Drive-line calibration").
 *
 * For each harmonic h of the cycle, the complex gain from the pressures' torque P_h to the
 * torque from speed S_h: G_h = sum S_h conj(P_h) / sum |P_h|^2 over the windows, the least
 * squares of S = G P. A gain can be measured only where the pressures put torque: the
 * harmonics with at least 3 % of the largest one's amplitude (on a healthy six, the
 * multiples of the bank and firing frequencies). The others take the gain interpolated
 * linearly between their measured neighbours, the drive line's response being smooth in
 * frequency; below the first measured one and above the last, its value.
 *
 * And the IMEP gain: the symmetric template holds less work than a diesel's pressure trace,
 * whose expansion side is fuller than its compression side; a run measures the ratio of the
 * measured IMEP to the calibrated template's. Nothing here reads a file or prints. */
#ifndef CM_CALIB_H
#define CM_CALIB_H

#include "analysis.h"
#include "engine.h"
#include "recon.h"

/* a harmonic is measured when |P_h| >= CM_CALIB_MEASURED times the largest |P_h| */
#define CM_CALIB_MEASURED 0.03

typedef struct cm_calib_learn {
    int ncyl, np;
    /* sums over the windows, h = 1..m: S conj(P) and |P|^2 */
    double nre[CM_CAL_MAXH + 1], nim[CM_CAL_MAXH + 1], den[CM_CAL_MAXH + 1];
    int m;
    double *psum;               /* ncyl * np: the windows' pressures summed [Pa] */
    long nw, nrec;              /* windows; of them with a load recorded */
    double rpm, load, tp, pr;   /* sums of speed [rpm], load [N m], torque and pressure RSR [%] */
    double imep_meas, imep_tpl; /* sums over windows and cylinders [Pa] */
    long ncyc;                  /* cycles with pressures */
    double rows, imep_err;      /* combustion model from speed: sums over the windows of the
                                 * torque residual per row [N m] and of the cylinders' mean
                                 * relative IMEP error against the measured pressures' */
} cm_calib_learn;

/* Empty sums for engine e (the pressure sum allocated): 0, or -1 out of memory. */
int cm_calib_learn_init(cm_calib_learn *L, const cm_engine *e);
void cm_calib_learn_free(cm_calib_learn *L);

/* One window's harmonics, h = 1..m (m <= CM_CAL_MAXH): torque from speed s and from the
 * pressures p, real and imaginary parts. */
void cm_calib_learn_harmonics(cm_calib_learn *L, int m, const double *sre, const double *sim,
                              const double *pre, const double *pim);

/* One analysed window of analysis a with its result r: its harmonics, pressures, IMEP (the
 * measured against the template's), speed, load and RSRs. Windows without an estimate or a
 * reconstruction are left out. 1 if it was taken, else 0. */
int cm_calib_learn_window(cm_calib_learn *L, const cm_engine *e, cm_analysis *a,
                          const cm_result *r);

/* The gains of the sums into cal (m, re, im; with rpm, load_Nm, windows, imep_gain 0), and
 * how many harmonics were measured into *nmeas. 0, or -1 with *why: no window, or no torque
 * in the pressures. */
int cm_calib_gains(const cm_calib_learn *L, cm_calib *cal, int *nmeas, const char **why);

/* The mean pressures of the windows (ncyl * np [Pa]) into mean. */
void cm_calib_mean_pressure(const cm_calib_learn *L, double *mean);

/* The IMEP gain of a run whose sums are L: measured over template, or 0 if it has none. */
double cm_calib_imep_gain(const cm_calib_learn *L);

#endif
