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

/* How the combustion moves with the operating point, as a diesel's does (crankmon-sim(1)).
 * At the reference point (ref_rpm, ref_load) the defaults hold as they are; elsewhere, with
 * x = load / ref_load:
 *   start of combustion  soc = soc_ref - advance (rpm - ref_rpm) / 100 + delay (1 - x)
 *                        (injection advanced with speed; a cooler, leaner cylinder ignites
 *                        later at part load);
 *   premixed fraction    beta = beta_ref + 0.15 (1 - x) (a longer delay premixes more);
 *   diffusion duration   dur2 = dur2_ref (1 - burn + burn x) (less fuel burns in less time);
 *   trapping pressure    p_trap - p_atm = (p_trap,ref - p_atm) ((1 - boost) rpm / ref_rpm
 *                        + boost x), the same for the exhaust (a gear-driven blower that
 *                        follows speed, a turbocharger that follows load). */
typedef struct cm_cyl_point {
    double ref_rpm, ref_load; /* [rpm], [N m] */
    double advance;           /* [deg per 100 rpm] */
    double delay;             /* [deg at zero load] */
    double burn;              /* share of the diffusion duration that scales with load */
    double boost;             /* share of the boost that follows load */
} cm_cyl_point;

/* Defaults for the 6V-92TA: reference 1200 rpm, 990 N m; 0.5 deg / 100 rpm, 2 deg, 0.5, 0.6. */
void cm_cyl_point_defaults(cm_cyl_point *pt);
/* Move the reference parameters c to the operating point (rpm, load). */
void cm_cyl_at_point(const cm_cyl_point *pt, double rpm, double load, cm_cyl_params *c);
/* Crank angle after TDC [deg] at which half the heat of a cycle with start soc_deg is
 * released (CA50). */
double cm_cyl_ca50(const cm_cyl_params *c, double soc_deg);

/* Defaults for an engine (calibrated for the 6V-92TA at 1200 rpm, 990 N m: see data/README). */
void cm_cyl_defaults(const cm_engine *e, cm_cyl_params *c);

/* One cycle of one cylinder on a grid of n points over [-Theta/2, Theta/2) (step Theta/n):
 * p[n] absolute pressure [Pa], with heat q [J] and start of combustion soc [deg]. */
void cm_cyl_trace(const cm_engine *e, const cm_cyl_params *c, double q, double soc_deg, int n,
                  double *p);
/* Indicated work of a trace over its cycle [J] and IMEP = work / swept volume [Pa]. */
double cm_cyl_work(const cm_engine *e, const double *p, int n);

#endif
