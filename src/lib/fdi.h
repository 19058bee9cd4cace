/* fdi.h — fault detection and isolation from the template pressures (crankmon-model(7), thesis
 * 5.11, and beyond it). Each window's dP_i is taken relative to the median of the window's
 * cylinders, q_i = dP_i / median(dP), so that a change of operating point, which moves all
 * cylinders together, does not read as a fault; q_i is compared with that cylinder's own
 * healthy baseline (mean mu_i, spread sd_i), since the template fits the cylinders of a V
 * engine's two banks differently. A cylinder is faulty when q_i < mu_i - k s_i; the fault
 * is the one furthest below; with none below, the engine is healthy.
 *
 * s_i = sqrt(sd_i^2 + floor^2): the spread learned over the windows of one run misses how
 * the pattern moves between operating points (measured on crankmon-sim from 1000 to 1800
 * rpm with a baseline and calibration learned at 1200: up to 1.2 %), so a floor (default
 * 1 %, `baseline floor`) is added. A baseline learned over a run that spans the operating
 * range learns that spread itself.
 *
 * Without a baseline (only the engine file's thesis figures, neither learned, loaded nor set
 * by hand) the engine is never called healthy: the thesis's spread of the template's dP
 * holds for no engine in particular, and a cylinder 10 % down sits inside it. A cylinder
 * beyond the engine file's limits (a misfire, a fuel cut of a third or more) is still
 * flagged; every other window is not judged (CM_FDI_UNJUDGED). */
#ifndef CM_FDI_H
#define CM_FDI_H

#include "engine.h"

/* The decision's statistic: each cylinder's IMEP (combustion model) or its template
 * amplitude dP (thesis model), relative to the window's median. */
enum { CM_STAT_DP, CM_STAT_IMEP };

typedef struct cm_baseline {
    int n;
    int stat;     /* CM_STAT_* it was learned on (the defaults serve either) */
    long windows; /* learned from this many windows; 0: engine-file defaults */
    int given;    /* set by hand (baseline set): the technician's limits */
    double mu[CM_MAX_CYL], sd[CM_MAX_CYL];
    double rpm;   /* mean speed where it was learned */
    double floor; /* added to the spread (relative) */
    /* learning in progress */
    long learn_left, nl;
    int learn_stat;
    double s1[CM_MAX_CYL], s2[CM_MAX_CYL], srpm;
} cm_baseline;

/* The engine file's baseline: mu = 1, sd = sigma / mu of its [baseline]. */
void cm_baseline_defaults(const cm_engine *e, cm_baseline *b);
/* 1 when the decision has a baseline of this engine's own: learned (or loaded) or set by
 * hand; 0 for the engine file's figures. */
int cm_baseline_judges(const cm_baseline *b);
/* Learn from the next n windows (replacing the baseline when done). */
void cm_baseline_learn(cm_baseline *b, long n);
/* Feed one window's statistic v (CM_STAT_*) during learning; returns 1 when learning
 * just finished. A window of another statistic than the first one's is not learned from. */
int cm_baseline_feed(cm_baseline *b, const double *v, double rpm, int stat);

/* The spread cylinder i is judged by, s_i = sqrt(sd_i^2 + floor^2), and its fault limit
 * in relative pressure, mu_i - k s_i: a cylinder is faulty when q_i is below it. */
double cm_fdi_spread(const cm_baseline *b, int i);
double cm_fdi_limit(const cm_baseline *b, double k, int i);

/* Relative pressures q[n] of one window. */
void cm_fdi_relative(const double *dp, int n, double *q);
/* The decision on statistic v (CM_STAT_*): 0 healthy, else the firing index (1-based) of
 * the faulty cylinder, -1 when the baseline was learned on another statistic (no
 * decision), CM_FDI_UNJUDGED without a baseline (cm_baseline_judges) when no cylinder is
 * beyond the engine file's limits; z[i] (may be NULL) gets (q_i - mu_i) / sd_i. */
#define CM_FDI_UNJUDGED (-2)
int cm_fdi_decide(const cm_baseline *b, double k, const double *v, int stat, double *z);

#endif
