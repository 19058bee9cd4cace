/* cylinder.h — crankmon-sim's cylinder: a single-zone first-law model of one working cycle.
 * Closed part (from the closing of the last port or valve to exhaust opening): polytropic
 * compression and expansion of the trapped charge with heat release from a double Wiebe
 * function scaled by the fuel delivered. Open part: exhaust blowdown to the exhaust
 * pressure, then (two-stroke) scavenging at the air-box pressure or (four-stroke) exhaust and
 * intake strokes. Angles psi are after this cylinder's firing TDC, over one cycle
 * [-Theta/2, Theta/2); pressures absolute [Pa] inside, gauge at the edges. */
#ifndef CM_SIM_CYLINDER_H
#define CM_SIM_CYLINDER_H

#include "lib/engine.h"

typedef struct cm_cyl_params {
    double close_deg;          /* trapping: exhaust valve (2-stroke) or intake valve closes, < 0 */
    double open_deg;           /* exhaust opens, > 0 */
    double p_trap;             /* pressure at trapping [Pa abs] (air box / intake manifold) */
    double p_exh;              /* exhaust back-pressure [Pa abs] */
    double blowdown_deg;       /* e-folding angle of the blowdown */
    double n;                  /* polytropic exponent of the closed part */
    double soc_deg;            /* start of combustion after TDC (negative: before) */
    double beta;               /* premixed fraction of the heat released */
    double dur1_deg, dur2_deg; /* Wiebe durations, premixed and diffusion */
    double m1, m2;             /* Wiebe shape exponents */
    double q_nom;              /* heat released with fuel factor 1 [J] */
} cm_cyl_params;

/* Defaults for an engine (calibrated for the 6V-92TA at 1200 rpm, 990 N m: see data/README). */
void cm_cyl_defaults(const cm_engine *e, cm_cyl_params *c);

/* One cycle of one cylinder on a grid of n points over [-Theta/2, Theta/2) (step Theta/n):
 * p[n] absolute pressure [Pa], with heat q [J] and start of combustion soc [deg]. */
void cm_cyl_trace(const cm_engine *e, const cm_cyl_params *c, double q, double soc_deg, int n,
                  double *p);
/* Indicated work of a trace over its cycle [J] and IMEP = work / swept volume [Pa]. */
double cm_cyl_work(const cm_engine *e, const double *p, int n);

#endif
