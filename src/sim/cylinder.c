/* cylinder.c — single-zone cylinder pressure for crankmon-sim. */
#include <math.h>

#include "lib/geometry.h"
#include "sim/cylinder.h"

#define DEG (M_PI / 180.0)

void cm_cyl_defaults(const cm_engine *e, cm_cyl_params *c)
{
    if (e->strokes == 2) {
        /* Detroit Diesel two-stroke, uniflow: intake ports in the liner, exhaust valves in
         * the head; the exhaust valves close after the ports and trap the charge. */
        c->close_deg = -128.0;
        c->open_deg = 92.0;
        c->p_trap = 0.21e6; /* blower and turbocharger at 75 % load */
        c->p_exh = 0.21e6;
    } else {
        c->close_deg = -145.0; /* intake valve closes 35 deg after BDC */
        c->open_deg = 125.0;
        c->p_trap = 0.24e6;
        c->p_exh = 0.20e6;
    }
    c->blowdown_deg = 18.0;
    c->n = 1.34;
    c->soc_deg = -6.0;
    c->beta = 0.30;
    c->dur1_deg = 10.0;
    c->dur2_deg = 40.0;
    c->m1 = 2.0;
    c->m2 = 1.3;
    c->q_nom = 2600.0; /* replaced by the calibration to the load in crankmon-sim */
}

void cm_cyl_point_defaults(cm_cyl_point *pt)
{
    pt->ref_rpm = 1200.0;
    pt->ref_load = 990.0;
    pt->advance = 0.5;
    pt->delay = 2.0;
    pt->burn = 0.5;
    pt->boost = 0.6;
}

void cm_cyl_at_point(const cm_cyl_point *pt, double rpm, double load, cm_cyl_params *c)
{
    const double p_atm = 101325.0;
    double x = load / pt->ref_load, s = rpm / pt->ref_rpm;
    c->soc_deg += -pt->advance * (rpm - pt->ref_rpm) / 100.0 + pt->delay * (1.0 - x);
    c->beta = fmin(fmax(c->beta + 0.15 * (1.0 - x), 0.0), 1.0);
    c->dur2_deg *= fmax(1.0 - pt->burn + pt->burn * x, 0.2);
    double f = fmax((1.0 - pt->boost) * s + pt->boost * x, 0.0);
    c->p_trap = p_atm + (c->p_trap - p_atm) * f;
    c->p_exh = p_atm + (c->p_exh - p_atm) * f;
}

/* burnt fraction of the double Wiebe function x after the start [rad] */
static double wiebe_burnt(const cm_cyl_params *c, double x)
{
    const double a = 6.908;
    if (x <= 0)
        return 0.0;
    double u1 = x / (c->dur1_deg * DEG), u2 = x / (c->dur2_deg * DEG);
    return c->beta * (1 - exp(-a * pow(u1, c->m1 + 1))) +
           (1 - c->beta) * (1 - exp(-a * pow(u2, c->m2 + 1)));
}

double cm_cyl_ca50(const cm_cyl_params *c, double soc_deg)
{
    double lo = 0, hi = fmax(c->dur1_deg, c->dur2_deg) * 2 * DEG;
    for (int it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        if (wiebe_burnt(c, mid) < 0.5)
            lo = mid;
        else
            hi = mid;
    }
    return soc_deg + 0.5 * (lo + hi) / DEG;
}

static double volume(const cm_engine *e, double psi)
{
    double vd = cm_engine_swept_volume(e);
    return vd / (e->cr - 1.0) + e->ap * cm_piston_s(psi, e->r, e->l);
}

/* dV/dpsi = A_p r c1 */
static double dvolume(const cm_engine *e, double psi)
{
    return e->ap * e->r * cm_c1(psi, e->r / e->l);
}

/* heat-release rate dQ/dpsi [J/rad] of the double Wiebe function */
static double wiebe_rate(const cm_cyl_params *c, double q, double soc, double psi)
{
    const double a = 6.908; /* 99.9 % burnt at the end of each duration */
    double x = (psi - soc * DEG), r = 0.0;
    if (x <= 0 || q <= 0)
        return 0.0;
    double d1 = c->dur1_deg * DEG, d2 = c->dur2_deg * DEG;
    double u1 = x / d1, u2 = x / d2;
    r += c->beta * a * (c->m1 + 1) / d1 * pow(u1, c->m1) * exp(-a * pow(u1, c->m1 + 1));
    r += (1 - c->beta) * a * (c->m2 + 1) / d2 * pow(u2, c->m2) * exp(-a * pow(u2, c->m2 + 1));
    return q * r;
}

static double dpdpsi(const cm_engine *e, const cm_cyl_params *c, double q, double soc, double psi,
                     double p)
{
    double V = volume(e, psi);
    return ((c->n - 1.0) * wiebe_rate(c, q, soc, psi) - c->n * p * dvolume(e, psi)) / V;
}

void cm_cyl_trace(const cm_engine *e, const cm_cyl_params *c, double q, double soc_deg, int n,
                  double *p)
{
    double cyc = cm_engine_cycle_angle(e), h = cyc / n;
    double psi0 = -cyc / 2;
    int jc = (int)ceil((c->close_deg * DEG - psi0) / h);
    int jo = (int)floor((c->open_deg * DEG - psi0) / h);
    /* closed part: RK4 on the grid, from trapping at p_trap */
    double pp = c->p_trap;
    double psi = c->close_deg * DEG;
    for (int j = jc; j <= jo; j++) {
        double target = psi0 + j * h;
        int sub = 8; /* eight RK4 steps per grid step (1/16 deg at a 0.5-degree grid) */
        double hs = (target - psi) / sub;
        for (int s = 0; s < sub; s++) {
            double k1 = dpdpsi(e, c, q, soc_deg, psi, pp);
            double k2 = dpdpsi(e, c, q, soc_deg, psi + hs / 2, pp + hs / 2 * k1);
            double k3 = dpdpsi(e, c, q, soc_deg, psi + hs / 2, pp + hs / 2 * k2);
            double k4 = dpdpsi(e, c, q, soc_deg, psi + hs, pp + hs * k3);
            pp += hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
            psi += hs;
        }
        p[j] = pp;
    }
    /* open part: blowdown from the opening pressure towards the exhaust pressure, then the
     * gas-exchange pressure, reaching p_trap at trapping (continuous around the cycle) */
    double p_open = pp, bd = c->blowdown_deg * DEG;
    double span = cyc - (c->open_deg - c->close_deg) * DEG;
    for (int k = 1; k < n - (jo - jc); k++) {
        int j = (jo + k) % n;
        double x = (jo + k) * h + psi0 - c->open_deg * DEG; /* angle since opening */
        double base = c->p_exh + (c->p_trap - c->p_exh) * (x / span) * (x / span);
        p[j] = base + (p_open - c->p_exh) * exp(-x / bd) * (1 - x / span);
    }
}

double cm_cyl_work(const cm_engine *e, const double *p, int n)
{
    double cyc = cm_engine_cycle_angle(e), h = cyc / n, w = 0.0;
    for (int j = 0; j < n; j++)
        w += p[j] * dvolume(e, -cyc / 2 + j * h) * h;
    return w;
}
