/* camphase.c — a four-stroke's cam phase from the odd cycle harmonics of its speed
 * (camphase.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "camphase.h"
#include "deriv.h"
#include "model.h"
#include "recon.h"

/* The evidence a choice needs: over this many cycles at the least, a correlation this far
 * from 0 and this many of its standard errors under no relation (1 / sqrt(K), K the odd
 * harmonics' coefficients taken: a, b of each harmonic of each cycle), from a model whose odd
 * harmonics are more than rounding (a symmetric engine's template has none). */
#define MIN_CYCLES 4
#define MIN_CORR 0.2
#define MIN_Z 3.0
#define MIN_ODD 1e-6

struct cm_camphase {
    const cm_engine *e;
    int nt, np, symmetric;
    cm_deriv *d;
    cm_fwd *f;
    cm_series *sw, *sm;
    double *tq, *wm, *ptpl;
    double tpl_omega0;     /* the template model was solved at this mean speed (0: not yet) */
    double *tpl_a, *tpl_b; /* its harmonics, per rad/s of fluctuation at tpl_omega0 */
    /* sums over the cycles taken */
    long n, np_cycles, ncoef; /* cycles taken, with pressures; odd coefficients in the sums */
    double sxy, sxx, syy;     /* measured x model, measured^2, model^2 over the odd harmonics */
    double sall_m, sall_w;    /* model^2, measured^2 over every harmonic of the band */
    struct cm_camphase_sums {
        long n, np_cycles, ncoef;
        double sxy, sxx, syy, sall_m, sall_w;
    } mark; /* the sums at cm_camphase_mark */
};

int cm_camphase_symmetric(const cm_engine *e, int *sigma)
{
    if (e->strokes != 4)
        return 0;
    for (int i = 0; i < e->ncyl; i++) {
        int found = -1;
        for (int j = 0; j < e->ncyl && found < 0; j++) {
            double d = fmod(e->phase[j] - e->phase[i] - 2 * M_PI, 4 * M_PI);
            if (d < 0)
                d += 4 * M_PI;
            if (fmin(d, 4 * M_PI - d) < 0.01 * M_PI / 180)
                found = j;
        }
        if (found < 0)
            return 0;
        if (sigma)
            sigma[i] = found;
    }
    return 1;
}

void cm_camphase_free(cm_camphase *c)
{
    if (!c)
        return;
    cm_series_free(c->sw);
    cm_series_free(c->sm);
    cm_deriv_free(c->d);
    cm_fwd_free(c->f);
    free(c->tq);
    free(c->wm);
    free(c->ptpl);
    free(c->tpl_a);
    free(c->tpl_b);
    free(c);
}

cm_camphase *cm_camphase_alloc(const cm_engine *e)
{
    if (e->strokes != 4)
        return NULL;
    cm_camphase *c = calloc(1, sizeof *c);
    if (!c)
        return NULL;
    c->e = e;
    c->nt = cm_engine_cycle_teeth(e);
    c->np = cm_engine_cycle_points(e);
    c->symmetric = cm_camphase_symmetric(e, NULL);
    c->d = cm_deriv_alloc(e, cm_deriv_default_orders(e));
    c->f = cm_fwd_alloc(e);
    c->sw = c->d ? cm_series_alloc(c->d) : NULL;
    c->sm = c->d ? cm_series_alloc(c->d) : NULL;
    c->tq = malloc((size_t)c->np * sizeof *c->tq);
    c->wm = malloc((size_t)c->nt * sizeof *c->wm);
    c->ptpl = malloc((size_t)c->np * (size_t)e->ncyl * sizeof *c->ptpl);
    int m = c->sw ? c->sw->m : 0;
    c->tpl_a = calloc((size_t)m + 1, sizeof *c->tpl_a);
    c->tpl_b = calloc((size_t)m + 1, sizeof *c->tpl_b);
    if (!c->d || !c->f || !c->sw || !c->sm || !c->tq || !c->wm || !c->ptpl || !c->tpl_a ||
        !c->tpl_b) {
        cm_camphase_free(c);
        return NULL;
    }
    /* the template with every cylinder alike, at the engine file's peak */
    cm_tpl t = {e->tpl.w, e->tpl.pmax, e->tpl.p0, e->tpl.peak, 0, 0, CM_MODEL_THESIS};
    for (int i = 0; i < e->ncyl; i++)
        for (int j = 0; j < c->np; j++)
            c->ptpl[(size_t)i * c->np + j] = cm_tpl_pressure(e, &t, i, t.peak, j * e->pstep);
    return c;
}

void cm_camphase_reset(cm_camphase *c)
{
    c->n = c->np_cycles = c->ncoef = 0;
    c->sxy = c->sxx = c->syy = c->sall_m = c->sall_w = 0;
    memset(&c->mark, 0, sizeof c->mark);
}

/* The forward model's tooth speeds for the gas torque of pressures p at mean speed omega0,
 * as a series in c->sm. 0, or -1. */
static int model_series(cm_camphase *c, const double *p, double omega0)
{
    cm_gas_torque_table(c->e, p, (size_t)c->np, c->tq);
    cm_fwd_params prm = cm_fwd_params_nominal(c->e);
    cm_fwd_result r;
    if (cm_fwd_set_torque_table(c->f, c->tq, (size_t)c->np) != CM_FWD_OK ||
        cm_fwd_periodic(c->f, &prm, omega0, c->wm, &r) != CM_FWD_OK)
        return -1;
    cm_deriv_fit_speed(c->d, c->wm, c->sm);
    return 0;
}

int cm_camphase_add(cm_camphase *c, const double *omega, const double *p)
{
    if (c->symmetric && !p) { /* the template has nothing to say */
        c->n++;
        return 0;
    }
    double omega0 = 0;
    for (int k = 0; k < c->nt; k++)
        omega0 += omega[k] / c->nt;
    cm_deriv_fit_speed(c->d, omega, c->sw);
    int m = c->sw->m;
    if (p) {
        if (model_series(c, p, omega0))
            return -1;
    } else {
        /* the template's model changes with the mean speed only as 1 / omega0^2 near one
         * operating point: solved again when the speed has moved by 10 % */
        if (!(c->tpl_omega0 > 0) || fabs(omega0 / c->tpl_omega0 - 1) > 0.1) {
            if (model_series(c, c->ptpl, omega0))
                return -1;
            c->tpl_omega0 = omega0;
            for (int h = 1; h <= m; h++)
                c->tpl_a[h] = c->sm->a[h], c->tpl_b[h] = c->sm->b[h];
        }
        double s = c->tpl_omega0 * c->tpl_omega0 / (omega0 * omega0);
        for (int h = 1; h <= m; h++)
            c->sm->a[h] = s * c->tpl_a[h], c->sm->b[h] = s * c->tpl_b[h];
    }
    for (int h = 1; h <= m; h++) {
        double wa = c->sw->a[h], wb = c->sw->b[h], ma = c->sm->a[h], mb = c->sm->b[h];
        c->sall_w += wa * wa + wb * wb;
        c->sall_m += ma * ma + mb * mb;
        if (h % 2 == 0 || h < 3)
            continue;
        c->sxy += wa * ma + wb * mb;
        c->sxx += wa * wa + wb * wb;
        c->syy += ma * ma + mb * mb;
        c->ncoef += 2;
    }
    c->n++;
    c->np_cycles += p != NULL;
    return 0;
}

/* The state from sums (the ones at the mark taken away when since is given). */
static void state(const cm_camphase *c, const struct cm_camphase_sums *since, cm_camphase_state *st)
{
    struct cm_camphase_sums z = {0}, *m = since ? (struct cm_camphase_sums *)since : &z;
    long n = c->n - m->n, np = c->np_cycles - m->np_cycles, ncoef = c->ncoef - m->ncoef;
    double sxy = c->sxy - m->sxy, sxx = c->sxx - m->sxx, syy = c->syy - m->syy;
    double sall_m = c->sall_m - m->sall_m, sall_w = c->sall_w - m->sall_w;
    memset(st, 0, sizeof *st);
    st->cycles = n;
    st->with_p = np;
    st->corr = sxx > 0 && syy > 0 ? sxy / sqrt(sxx * syy) : 0;
    st->odd_model = sall_m > 0 ? sqrt(syy / sall_m) : 0;
    st->odd_meas = sall_w > 0 ? sqrt(sxx / sall_w) : 0;
    st->z = st->corr * sqrt((double)ncoef);
    if (n == 0)
        st->verdict = CM_CAM_UNDECIDED;
    else if (c->symmetric && np == 0)
        st->verdict = CM_CAM_UNDECIDABLE;
    else if (n < MIN_CYCLES || st->odd_model < MIN_ODD || fabs(st->corr) < MIN_CORR ||
             fabs(st->z) < MIN_Z)
        st->verdict = CM_CAM_UNDECIDED;
    else
        st->verdict = st->corr > 0 ? CM_CAM_AS_READ : CM_CAM_SHIFTED;
}

void cm_camphase_get(const cm_camphase *c, cm_camphase_state *st)
{
    state(c, NULL, st);
}

void cm_camphase_mark(cm_camphase *c)
{
    c->mark = (struct cm_camphase_sums){c->n,   c->np_cycles, c->ncoef,  c->sxy,
                                        c->sxx, c->syy,       c->sall_m, c->sall_w};
}

void cm_camphase_get_since_mark(const cm_camphase *c, cm_camphase_state *st)
{
    state(c, &c->mark, st);
}
