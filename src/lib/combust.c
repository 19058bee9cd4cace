/* combust.c — the physical cylinder-pressure model: its fit to measured pressures at
 * commissioning, and its estimate from speed alone, window by window. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_multifit_nlinear.h>

#include "combust.h"
#include "geometry.h"

#define DEG (M_PI / 180.0)
#define WIEBE_A 6.908 /* 99.9 % burnt at the end of a duration */
#define NSHAPE 10     /* common parameters of the commissioning fit */
#define SOC_SPAN (20 * DEG)
#define SOC_STEP (0.25 * DEG)
#define MAXH 65 /* harmonics of the cycle, at most */

/* ---------------------------------------------------------------------------------------
 * The model on the cylinder's own grid psi_j = -Theta/2 + j step, j = 0 .. np-1 */

typedef struct geom {
    const cm_engine *e;
    int np;
    double cyc, step;
    double *v, *dv; /* V(psi_j) [m^3], dV/dpsi [m^3/rad] */
} geom;

static double volume(const cm_engine *e, double psi)
{
    return cm_engine_swept_volume(e) / (e->cr - 1.0) + e->ap * cm_piston_s(psi, e->r, e->l);
}

static int geom_init(geom *g, const cm_engine *e)
{
    g->e = e;
    g->np = cm_engine_cycle_points(e);
    g->cyc = cm_engine_cycle_angle(e);
    g->step = g->cyc / g->np;
    g->v = malloc((size_t)g->np * sizeof *g->v);
    g->dv = malloc((size_t)g->np * sizeof *g->dv);
    if (!g->v || !g->dv)
        return -1;
    for (int j = 0; j < g->np; j++) {
        double psi = -g->cyc / 2 + j * g->step;
        g->v[j] = volume(e, psi);
        g->dv[j] = e->ap * e->r * cm_c1(psi, e->r / e->l);
    }
    return 0;
}

static void geom_free(geom *g)
{
    free(g->v);
    free(g->dv);
    g->v = g->dv = NULL;
}

/* the model's parameters, kept inside the range where it is a pressure trace */
static void clamp_shape(const geom *g, cm_comb *c)
{
    double half = g->cyc / 2;
    c->n = fmin(fmax(c->n, 1.05), 1.6);
    c->ivc = fmin(fmax(c->ivc, -half + 5 * DEG), -30 * DEG);
    c->evo = fmin(fmax(c->evo, 30 * DEG), half - 10 * DEG);
    c->bd = fmin(fmax(c->bd, 1 * DEG), 90 * DEG);
    c->beta = fmin(fmax(c->beta, 0.0), 1.0);
    c->m1 = fmin(fmax(c->m1, 0.05), 6.0);
    c->m2 = fmin(fmax(c->m2, 0.05), 6.0);
    c->d1 = fmin(fmax(c->d1, 1 * DEG), 60 * DEG);
    c->d2 = fmin(fmax(c->d2, 4 * DEG), 160 * DEG);
}

static double burnt(const cm_comb *c, double u)
{
    if (u <= 0)
        return 0.0;
    return c->beta * (1 - exp(-WIEBE_A * pow(u / c->d1, c->m1 + 1))) +
           (1 - c->beta) * (1 - exp(-WIEBE_A * pow(u / c->d2, c->m2 + 1)));
}

double cm_comb_ca50(const cm_comb *c, double soc)
{
    double lo = 0, hi = 2 * fmax(c->d1, c->d2);
    for (int it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        if (burnt(c, mid) < 0.5)
            lo = mid;
        else
            hi = mid;
    }
    return soc + 0.5 * (lo + hi);
}

/* The three parts of the pressure on the psi grid: F (fixed), M (per Pa of p_man), C (per
 * J of heat, started at soc, the heat release's durations times sc). Any may be NULL. */
static void parts(const geom *g, const cm_comb *c, double soc, double sc, double *F, double *M,
                  double *C)
{
    int np = g->np;
    double half = g->cyc / 2, h = g->step;
    int jc = (int)ceil((c->ivc + half) / h - 1e-9), jo = (int)floor((c->evo + half) / h + 1e-9);
    double vivc = volume(g->e, c->ivc), n = c->n;
    double integ = 0, xprev = 0, psiprev = c->ivc;
    double mv = 0, fv = 0, cv = 0;
    for (int j = jc; j <= jo; j++) {
        double psi = -half + j * h, v = g->v[j];
        double x = burnt(c, (psi - soc) / sc);
        double vm = volume(g->e, 0.5 * (psi + psiprev));
        integ += pow(vm, n - 1) * (x - xprev);
        xprev = x, psiprev = psi;
        double r = pow(vivc / v, n);
        mv = r;
        fv = CM_P_ATM * (r - 1);
        cv = (n - 1) * integ * pow(v, -n);
        if (M)
            M[j] = mv;
        if (F)
            F[j] = fv;
        if (C)
            C[j] = cv;
    }
    /* exactly at evo */
    {
        double ve = volume(g->e, c->evo), x = burnt(c, (c->evo - soc) / sc);
        double vm = volume(g->e, 0.5 * (c->evo + psiprev));
        integ += pow(vm, n - 1) * (x - xprev);
        double r = pow(vivc / ve, n);
        mv = r;
        fv = CM_P_ATM * (r - 1);
        cv = (n - 1) * integ * pow(ve, -n);
    }
    /* the open part, around the cycle back to ivc */
    for (int k = 1; k < np - (jo - jc); k++) {
        int j = (jo + k) % np;
        double x = (jo + k) * h - half - c->evo; /* since opening */
        double ex = exp(-x / c->bd);
        if (M)
            M[j] = 1 + (mv - 1) * ex;
        if (F)
            F[j] = fv * ex;
        if (C)
            C[j] = cv * ex;
    }
}

/* A trace on the psi grid onto the recording's grid for a cylinder of phase phi:
 * out[k] = trace(psi = k step - phi), linear between grid points. */
static void to_theta(const geom *g, const double *tr, double phi, double *out)
{
    int np = g->np;
    double half = g->cyc / 2;
    for (int k = 0; k < np; k++) {
        double psi = k * g->step - phi;
        psi -= g->cyc * floor((psi + half) / g->cyc);
        double u = (psi + half) / g->step;
        int j = (int)floor(u);
        double f = u - j;
        j %= np;
        out[k] = tr[j] + f * (tr[(j + 1) % np] - tr[j]);
    }
}

void cm_comb_pressure(const cm_engine *e, const cm_comb *c, int i, double pman, double q,
                      double soc, double *p)
{
    geom g;
    int np = cm_engine_cycle_points(e);
    double *F = malloc((size_t)np * 4 * sizeof *F);
    if (!F || geom_init(&g, e)) {
        for (int k = 0; k < np; k++)
            p[k] = NAN;
        free(F);
        geom_free(&g);
        return;
    }
    double *M = F + np, *C = M + np, *t = C + np;
    parts(&g, c, soc, 1.0, F, M, C);
    for (int j = 0; j < np; j++)
        t[j] = F[j] + pman * M[j] + q * C[j];
    to_theta(&g, t, e->phase[i], p);
    free(F);
    geom_free(&g);
}

/* ---------------------------------------------------------------------------------------
 * Learning from measured pressures */

typedef struct learn {
    geom g;
    int n;
    double *meas; /* ncyl * np on the psi grid [MPa] */
    double *F, *M, *C;
    cm_comb base;
} learn;

static void unpack(const learn *L, const gsl_vector *x, cm_comb *c)
{
    *c = L->base;
    c->n = gsl_vector_get(x, 0);
    c->ivc = gsl_vector_get(x, 1);
    c->evo = gsl_vector_get(x, 2);
    c->bd = gsl_vector_get(x, 3);
    c->beta = gsl_vector_get(x, 4);
    c->m1 = gsl_vector_get(x, 5);
    c->d1 = gsl_vector_get(x, 6);
    c->m2 = gsl_vector_get(x, 7);
    c->d2 = gsl_vector_get(x, 8);
    c->pman = gsl_vector_get(x, 9) * 1e6;
    for (int i = 0; i < L->n; i++) {
        c->soc[i] = gsl_vector_get(x, (size_t)(NSHAPE + i));
        c->q[i] = gsl_vector_get(x, (size_t)(NSHAPE + L->n + i)) * 1e3;
    }
    clamp_shape(&L->g, c);
}

static void pack(const learn *L, const cm_comb *c, gsl_vector *x)
{
    double v[NSHAPE] = {c->n, c->ivc, c->evo, c->bd, c->beta, c->m1, c->d1, c->m2, c->d2,
                        c->pman / 1e6};
    for (int k = 0; k < NSHAPE; k++)
        gsl_vector_set(x, (size_t)k, v[k]);
    for (int i = 0; i < L->n; i++) {
        gsl_vector_set(x, (size_t)(NSHAPE + i), c->soc[i]);
        gsl_vector_set(x, (size_t)(NSHAPE + L->n + i), c->q[i] / 1e3);
    }
}

static int learn_f(const gsl_vector *x, void *params, gsl_vector *f)
{
    learn *L = params;
    cm_comb c;
    unpack(L, x, &c);
    int np = L->g.np;
    parts(&L->g, &c, 0.0, 1.0, L->F, L->M, NULL);
    for (int i = 0; i < L->n; i++) {
        parts(&L->g, &c, c.soc[i], 1.0, NULL, NULL, L->C);
        const double *pm = L->meas + (size_t)i * np;
        for (int j = 0; j < np; j++) {
            double p = L->F[j] + c.pman * L->M[j] + c.q[i] * L->C[j];
            gsl_vector_set(f, (size_t)i * np + j, p / 1e6 - pm[j]);
        }
    }
    return GSL_SUCCESS;
}

/* Heat released by cylinder i with start soc, by linear least squares on its trace; the
 * sum of squares left [MPa^2]. */
static double best_q(learn *L, const cm_comb *c, int i, double soc, double *q)
{
    int np = L->g.np;
    parts(&L->g, c, soc, 1.0, NULL, NULL, L->C);
    const double *pm = L->meas + (size_t)i * np;
    double scc = 0, scr = 0, srr = 0;
    for (int j = 0; j < np; j++) {
        double r = pm[j] * 1e6 - (L->F[j] + c->pman * L->M[j]), cj = L->C[j];
        scc += cj * cj, scr += cj * r, srr += r * r;
    }
    *q = scc > 0 ? scr / scc : 0;
    return (srr - (scc > 0 ? scr * scr / scc : 0)) / 1e12;
}

int cm_comb_learn(const cm_engine *e, const double *p, cm_comb *out, const char **why)
{
    learn L;
    memset(&L, 0, sizeof L);
    int n = e->ncyl, status = -1;
    *why = "out of memory";
    if (geom_init(&L.g, e))
        goto done;
    int np = L.g.np;
    double half = L.g.cyc / 2, h = L.g.step;
    L.n = n;
    L.meas = malloc((size_t)np * n * sizeof *L.meas);
    L.F = malloc((size_t)np * 3 * sizeof *L.F);
    if (!L.meas || !L.F)
        goto done;
    L.M = L.F + np, L.C = L.M + np;
    /* the measured pressures on each cylinder's own grid (psi_j = theta - phi_i) */
    for (int i = 0; i < n; i++)
        for (int j = 0; j < np; j++) {
            double theta = -half + j * h + e->phase[i];
            theta -= L.g.cyc * floor(theta / L.g.cyc);
            double u = theta / h;
            int k = (int)floor(u);
            double f = u - k;
            const double *pi = p + (size_t)i * np;
            k %= np;
            double v = pi[k] + f * (pi[(k + 1) % np] - pi[k]);
            if (!isfinite(v)) {
                *why = "the measured pressures hold a value that is not a number";
                goto done;
            }
            L.meas[(size_t)i * np + j] = v / 1e6;
        }

    /* starting values, from the traces themselves */
    cm_comb c;
    memset(&c, 0, sizeof c);
    /* the manifold: the mean pressure over the 20 degrees around the bottom dead centre
     * before compression */
    double sp = 0;
    int cnt = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < np; j++) {
            double psi = -half + j * h;
            if (fabs(psi + M_PI) <= 10 * DEG || fabs(psi - M_PI) <= 10 * DEG) {
                sp += L.meas[(size_t)i * np + j];
                cnt++;
            }
        }
    c.pman = cnt ? sp / cnt * 1e6 : 0.1e6;
    /* the compression: log p against log V between 100 and 30 degrees before TDC */
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    cnt = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < np; j++) {
            double psi = -half + j * h, pa = L.meas[(size_t)i * np + j] * 1e6 + CM_P_ATM;
            if (psi < -100 * DEG || psi > -30 * DEG || !(pa > 0))
                continue;
            double lx = log(L.g.v[j]), ly = log(pa);
            sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
            cnt++;
        }
    double den = cnt * sxx - sx * sx;
    if (cnt < 10 || !(den > 0)) {
        *why = "the pressures hold no compression stroke";
        goto done;
    }
    c.n = -(cnt * sxy - sx * sy) / den;
    double logk = (sy + c.n * sx) / cnt;
    if (!(c.n > 1.0 && c.n < 1.7) || !(c.pman + CM_P_ATM > 0)) {
        *why = "the compression in the pressures is not polytropic (exponent outside 1 to 1.7)";
        goto done;
    }
    /* trapping where the compression line meets the manifold pressure */
    double vt = exp((logk - log(c.pman + CM_P_ATM)) / c.n), lo = -M_PI, hi = -30 * DEG;
    if (e->strokes == 4)
        lo = -M_PI; /* the intake's bottom dead centre */
    for (int it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        if (volume(e, mid) > vt)
            lo = mid;
        else
            hi = mid;
    }
    c.ivc = 0.5 * (lo + hi);
    /* opening: where p V^n, flat after the burning, falls */
    double best = 0, pbest = 30 * DEG;
    c.evo = 0;
    for (int j = 0; j < np; j++) {
        double psi = -half + j * h;
        if (psi < 30 * DEG || psi > half - 10 * DEG)
            continue;
        double s = 0;
        for (int i = 0; i < n; i++)
            s += (L.meas[(size_t)i * np + j] * 1e6 + CM_P_ATM) * pow(L.g.v[j], c.n);
        if (psi <= 90 * DEG && s > best)
            best = s, pbest = psi;
        if (psi > pbest && s < 0.93 * best && c.evo == 0)
            c.evo = psi;
    }
    if (c.evo == 0)
        c.evo = 100 * DEG;
    c.bd = 15 * DEG;
    /* a generic diesel's heat release, to start from */
    c.beta = 0.2, c.m1 = 2.5, c.d1 = 8 * DEG, c.m2 = 1.0, c.d2 = 50 * DEG;
    clamp_shape(&L.g, &c);
    L.base = c;
    /* each cylinder's start and heat: a search over the start, the heat linear */
    parts(&L.g, &c, 0.0, 1.0, L.F, L.M, NULL);
    for (int i = 0; i < n; i++) {
        double bss = INFINITY;
        for (double s = -40; s <= 20; s += 1) {
            double q, ss = best_q(&L, &c, i, s * DEG, &q);
            if (ss < bss && q > 0)
                bss = ss, c.soc[i] = s * DEG, c.q[i] = q;
        }
        if (!isfinite(bss)) {
            *why = "a cylinder's pressure shows no combustion";
            goto done;
        }
    }

    /* all of it together by non-linear least squares */
    size_t npar = NSHAPE + 2 * (size_t)n, nres = (size_t)np * n;
    gsl_multifit_nlinear_fdf fdf;
    memset(&fdf, 0, sizeof fdf);
    fdf.f = learn_f;
    fdf.n = nres;
    fdf.p = npar;
    fdf.params = &L;
    gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace *w =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, nres, npar);
    gsl_vector *x = gsl_vector_alloc(npar);
    if (!w || !x) {
        if (w)
            gsl_multifit_nlinear_free(w);
        if (x)
            gsl_vector_free(x);
        goto done;
    }
    pack(&L, &c, x);
    int info, rc = gsl_multifit_nlinear_init(x, &fdf, w);
    if (!rc)
        rc = gsl_multifit_nlinear_driver(200, 1e-8, 1e-10, 1e-10, NULL, NULL, &info, w);
    cm_comb fit;
    double ss = 0, var = 0, mean = 0;
    if (!rc || rc == GSL_EMAXITER) {
        unpack(&L, gsl_multifit_nlinear_position(w), &fit);
        const gsl_vector *fs = gsl_multifit_nlinear_residual(w);
        for (size_t k = 0; k < nres; k++)
            ss += gsl_vector_get(fs, k) * gsl_vector_get(fs, k), mean += L.meas[k] / nres;
        for (size_t k = 0; k < nres; k++)
            var += (L.meas[k] - mean) * (L.meas[k] - mean);
    }
    gsl_multifit_nlinear_free(w);
    gsl_vector_free(x);
    if (rc && rc != GSL_EMAXITER) {
        *why = "the combustion model's fit to the pressures did not converge";
        goto done;
    }
    fit.fit_rsr = 100 * sqrt(ss / var);
    if (!(fit.fit_rsr < 10)) {
        *why = "the combustion model does not fit the measured pressures (RSR over 10 %)";
        goto done;
    }
    for (int i = 0; i < n; i++)
        if (!(fit.q[i] > 0)) {
            *why = "a cylinder's pressure shows no combustion";
            goto done;
        }
    fit.soc_sd = out->soc_sd > 0 ? out->soc_sd : 3 * DEG;
    fit.dur_sd = out->dur_sd > 0 ? out->dur_sd : 0.3;
    fit.pman_sd = out->pman_sd > 0 ? out->pman_sd : 0.5 * fabs(fit.pman) + 20e3;
    fit.tq_sd = out->tq_sd;
    fit.rpm = out->rpm;
    fit.ok = 1;
    fit.ncyl = n;
    *out = fit;
    status = 0;
done:
    geom_free(&L.g);
    free(L.meas);
    free(L.F);
    return status;
}

/* ---------------------------------------------------------------------------------------
 * The estimate from speed: tables over the start of combustion and the duration scale of
 * the heat release, made once per model and analysis band, interpolated bicubically. */

#define SC_LO 0.5  /* duration scales tabled: SC_LO .. SC_LO + (nd - 1) SC_STEP */
#define SC_STEP 0.05
#define SC_N 23
#define PK_LO (-30 * DEG) /* where the peak is looked for [rad after TDC] */
#define PK_HI (60 * DEG)

struct cm_comb_fit {
    const cm_engine *e;
    geom g;
    int n, np, m, ns, nd, npk, jpk;
    cm_comb key; /* the model the tables were made for */
    int have;
    double soc0;       /* the table's first start [rad] */
    double *czr, *czi; /* (ns nd) * (m + 1): C's torque harmonics (cylinder phase 0) */
    double *cw;        /* ns nd: C's work [J per J] */
    double *cpk;       /* (ns nd) * npk: C around the peak */
    double *ftr, *mtr; /* F, M on the psi grid */
    double fzr[MAXH], fzi[MAXH], mzr[MAXH], mzi[MAXH];
    double fw, mw;
    double *rr, *ri; /* n * (m + 1): each cylinder's rotation e^{-i h u_phi} */
    double dca50;    /* CA50 - soc at scale 1 [rad] */
    double dur_sd;   /* the duration prior's spread in this solve */
    double *scratch; /* np */
    cm_series *tmp;
    gsl_multifit_nlinear_workspace *w;
    gsl_vector *x;
    const double *y; /* the window's rows */
    /* the last estimate */
    int have_est, prec_valid;
    cm_comb_est last;
    double *prec; /* n * np, theta grid */
};

cm_comb_fit *cm_comb_fit_alloc(const cm_engine *e)
{
    cm_comb_fit *f = calloc(1, sizeof *f);
    if (!f)
        return NULL;
    f->e = e;
    f->n = e->ncyl;
    if (geom_init(&f->g, e)) {
        cm_comb_fit_free(f);
        return NULL;
    }
    f->np = f->g.np;
    double half = f->g.cyc / 2;
    f->jpk = (int)ceil((half + PK_LO) / f->g.step);
    f->npk = (int)floor((half + PK_HI) / f->g.step) - f->jpk + 1;
    f->scratch = malloc((size_t)f->np * sizeof *f->scratch);
    f->prec = malloc((size_t)f->np * f->n * sizeof *f->prec);
    f->ftr = malloc((size_t)f->np * 2 * sizeof *f->ftr);
    if (!f->scratch || !f->prec || !f->ftr) {
        cm_comb_fit_free(f);
        return NULL;
    }
    f->mtr = f->ftr + f->np;
    return f;
}

static void drop_tables(cm_comb_fit *f)
{
    free(f->czr);
    free(f->czi);
    free(f->cw);
    free(f->cpk);
    free(f->rr);
    free(f->ri);
    f->czr = f->czi = f->cw = f->cpk = f->rr = f->ri = NULL;
    cm_series_free(f->tmp);
    f->tmp = NULL;
    if (f->w)
        gsl_multifit_nlinear_free(f->w);
    if (f->x)
        gsl_vector_free(f->x);
    f->w = NULL;
    f->x = NULL;
    f->have = 0;
}

void cm_comb_fit_free(cm_comb_fit *f)
{
    if (!f)
        return;
    drop_tables(f);
    geom_free(&f->g);
    free(f->scratch);
    free(f->prec);
    free(f->ftr);
    free(f);
}

void cm_comb_fit_reset(cm_comb_fit *f)
{
    f->have_est = 0;
    f->prec_valid = 0;
}

/* the torque harmonics of one cylinder of phase 0 whose psi-grid pressure is tr */
static void torque_harmonics(cm_comb_fit *f, const cm_deriv *d, const double *tr, double *zr,
                             double *zi)
{
    const cm_engine *e = f->e;
    double apr = e->ap * e->r, lambda = e->r / e->l;
    to_theta(&f->g, tr, 0.0, f->scratch);
    for (int k = 0; k < f->np; k++)
        f->scratch[k] *= apr * cm_c1(k * f->g.step, lambda);
    cm_deriv_fit_grid(d, f->scratch, f->np, 0.0, f->tmp);
    for (int h = 1; h <= f->m; h++) {
        zr[h] = f->tmp->a[h];
        zi[h] = -f->tmp->b[h];
    }
}

static double work_of(const cm_comb_fit *f, const double *tr)
{
    double w = 0;
    for (int j = 0; j < f->np; j++)
        w += tr[j] * f->g.dv[j] * f->g.step;
    return w;
}

static int build_tables(cm_comb_fit *f, const cm_deriv *d, const cm_comb *c, int m)
{
    drop_tables(f);
    int n = f->n, np = f->np;
    f->m = m;
    if (m + 1 > MAXH)
        return -1;
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < n; i++)
        lo = fmin(lo, c->soc[i]), hi = fmax(hi, c->soc[i]);
    f->soc0 = lo - SOC_SPAN;
    f->ns = (int)ceil((hi + SOC_SPAN - f->soc0) / SOC_STEP) + 1;
    f->nd = SC_N;
    size_t ne = (size_t)f->ns * f->nd, mh = (size_t)m + 1;
    f->czr = calloc(ne * mh, sizeof *f->czr);
    f->czi = calloc(ne * mh, sizeof *f->czi);
    f->cw = malloc(ne * sizeof *f->cw);
    f->cpk = malloc(ne * f->npk * sizeof *f->cpk);
    f->rr = malloc((size_t)n * mh * sizeof *f->rr);
    f->ri = malloc((size_t)n * mh * sizeof *f->ri);
    f->tmp = cm_series_alloc(d);
    size_t nres = 2 * (size_t)m + n + 2, npar = 2 * (size_t)n + 2;
    gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
    par.solver = gsl_multifit_nlinear_solver_cholesky;
    f->w = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, nres, npar);
    f->x = gsl_vector_alloc(npar);
    if (!f->czr || !f->czi || !f->cw || !f->cpk || !f->rr || !f->ri || !f->tmp || !f->w || !f->x ||
        f->tmp->m != m)
        return -1;
    parts(&f->g, c, 0.0, 1.0, f->ftr, f->mtr, NULL);
    torque_harmonics(f, d, f->ftr, f->fzr, f->fzi);
    torque_harmonics(f, d, f->mtr, f->mzr, f->mzi);
    f->fw = work_of(f, f->ftr);
    f->mw = work_of(f, f->mtr);
    double *tr = malloc((size_t)np * sizeof *tr);
    if (!tr)
        return -1;
    for (int k = 0; k < f->ns; k++)
        for (int l = 0; l < f->nd; l++) {
            size_t e = (size_t)k * f->nd + l;
            parts(&f->g, c, f->soc0 + k * SOC_STEP, SC_LO + l * SC_STEP, NULL, NULL, tr);
            torque_harmonics(f, d, tr, f->czr + e * mh, f->czi + e * mh);
            f->cw[e] = work_of(f, tr);
            memcpy(f->cpk + e * f->npk, tr + f->jpk, (size_t)f->npk * sizeof *tr);
        }
    free(tr);
    double cyc = f->g.cyc;
    for (int i = 0; i < n; i++)
        for (int h = 1; h <= m; h++) {
            double a = -h * 2 * M_PI * f->e->phase[i] / cyc;
            f->rr[(size_t)i * mh + h] = cos(a);
            f->ri[(size_t)i * mh + h] = sin(a);
        }
    f->dca50 = cm_comb_ca50(c, 0.0);
    f->key = *c;
    f->have = 1;
    f->have_est = 0;
    return 0;
}

/* Where (soc, sc) falls in the tables: the cell's lower corner (k, l), clamped so that its
 * 4 x 4 neighbourhood exists, and the fractions (t, u). */
static void cell(const cm_comb_fit *f, double soc, double sc, int *k, int *l, double *t, double *u)
{
    double a = (soc - f->soc0) / SOC_STEP, b = (sc - SC_LO) / SC_STEP;
    *k = (int)floor(a);
    *l = (int)floor(b);
    if (*k < 1)
        *k = 1;
    if (*k > f->ns - 3)
        *k = f->ns - 3;
    if (*l < 1)
        *l = 1;
    if (*l > f->nd - 3)
        *l = f->nd - 3;
    *t = a - *k;
    *u = b - *l;
}

/* Catmull-Rom weights at t and their derivatives */
static void cr_weights(double t, double *w, double *dw)
{
    double t2 = t * t, t3 = t2 * t;
    w[0] = 0.5 * (-t + 2 * t2 - t3);
    w[1] = 0.5 * (2 - 5 * t2 + 3 * t3);
    w[2] = 0.5 * (t + 4 * t2 - 3 * t3);
    w[3] = 0.5 * (-t2 + t3);
    dw[0] = 0.5 * (-1 + 4 * t - 3 * t2);
    dw[1] = 0.5 * (-10 * t + 9 * t2);
    dw[2] = 0.5 * (1 + 8 * t - 9 * t2);
    dw[3] = 0.5 * (-2 * t + 3 * t2);
}

/* Bicubic value of table v (entry e at v[e * st + off]) at (soc, sc) and its derivatives
 * d/dsoc [per rad] and d/dsc (either may be NULL). */
static double interp2(const cm_comb_fit *f, const double *v, size_t st, size_t off, double soc,
                      double sc, double *ds, double *dd)
{
    int k, l;
    double t, u, wa[4], dwa[4], wb[4], dwb[4];
    cell(f, soc, sc, &k, &l, &t, &u);
    cr_weights(t, wa, dwa);
    cr_weights(u, wb, dwb);
    double val = 0, vs = 0, vd = 0;
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) {
            double p = v[((size_t)(k - 1 + a) * f->nd + (size_t)(l - 1 + b)) * st + off];
            val += wa[a] * wb[b] * p;
            vs += dwa[a] * wb[b] * p;
            vd += wa[a] * dwb[b] * p;
        }
    if (ds)
        *ds = vs / SOC_STEP;
    if (dd)
        *dd = vd / SC_STEP;
    return val;
}

/* parameters: x = [p_man / 1e5 Pa, duration scale, Q_i / 1e3 J, soc_i / deg] */
#define XP 1e5
#define XQ 1e3
#define XS DEG

static double clamp_soc(const cm_comb_fit *f, double soc)
{
    return fmin(fmax(soc, f->soc0 + SOC_STEP), f->soc0 + (f->ns - 2) * SOC_STEP);
}

static double clamp_sc(const cm_comb_fit *f, double sc)
{
    return fmin(fmax(sc, SC_LO + SC_STEP), SC_LO + (f->nd - 2) * SC_STEP);
}

/* residuals (J NULL) or the Jacobian (r NULL) at x */
static void comb_eval(cm_comb_fit *f, const gsl_vector *x, gsl_vector *r, gsl_matrix *J)
{
    int n = f->n, m = f->m;
    size_t mh = (size_t)m + 1;
    double pman = gsl_vector_get(x, 0) * XP, sc = clamp_sc(f, gsl_vector_get(x, 1));
    if (J)
        gsl_matrix_set_zero(J);
    for (int h = 1; h <= m; h++) {
        size_t ra = (size_t)(2 * (h - 1)), rb = ra + 1;
        double zr = 0, zi = 0, pr = 0, pi = 0, dr = 0, di = 0;
        for (int i = 0; i < n; i++) {
            double q = gsl_vector_get(x, (size_t)(2 + i)) * XQ;
            double soc = clamp_soc(f, gsl_vector_get(x, (size_t)(2 + n + i)) * XS);
            double dcr, dci, ecr, eci;
            double cr = interp2(f, f->czr, mh, (size_t)h, soc, sc, J ? &dcr : NULL, J ? &ecr : NULL);
            double ci = interp2(f, f->czi, mh, (size_t)h, soc, sc, J ? &dci : NULL, J ? &eci : NULL);
            double gr = f->rr[(size_t)i * mh + h], gi = f->ri[(size_t)i * mh + h];
            if (r) {
                double ar = f->fzr[h] + pman * f->mzr[h] + q * cr;
                double ai = f->fzi[h] + pman * f->mzi[h] + q * ci;
                zr += ar * gr - ai * gi;
                zi += ar * gi + ai * gr;
                continue;
            }
            pr += f->mzr[h] * gr - f->mzi[h] * gi;
            pi += f->mzr[h] * gi + f->mzi[h] * gr;
            dr += q * (ecr * gr - eci * gi);
            di += q * (ecr * gi + eci * gr);
            gsl_matrix_set(J, ra, (size_t)(2 + i), XQ * (cr * gr - ci * gi) / M_SQRT2);
            gsl_matrix_set(J, rb, (size_t)(2 + i), -XQ * (cr * gi + ci * gr) / M_SQRT2);
            gsl_matrix_set(J, ra, (size_t)(2 + n + i), XS * q * (dcr * gr - dci * gi) / M_SQRT2);
            gsl_matrix_set(J, rb, (size_t)(2 + n + i), -XS * q * (dcr * gi + dci * gr) / M_SQRT2);
        }
        if (r) {
            gsl_vector_set(r, ra, zr / M_SQRT2 - f->y[ra]);
            gsl_vector_set(r, rb, -zi / M_SQRT2 - f->y[rb]);
        } else {
            gsl_matrix_set(J, ra, 0, XP * pr / M_SQRT2);
            gsl_matrix_set(J, rb, 0, -XP * pi / M_SQRT2);
            gsl_matrix_set(J, ra, 1, dr / M_SQRT2);
            gsl_matrix_set(J, rb, 1, -di / M_SQRT2);
        }
    }
    /* the priors, weighed against one torque row's noise at commissioning */
    const cm_comb *c = &f->key;
    double wt = c->tq_sd;
    size_t p0 = 2 * (size_t)m;
    for (int i = 0; i < n; i++) {
        if (r) {
            double soc = gsl_vector_get(x, (size_t)(2 + n + i)) * XS;
            gsl_vector_set(r, p0 + i, wt * (soc - c->soc[i]) / c->soc_sd);
        } else
            gsl_matrix_set(J, p0 + i, (size_t)(2 + n + i), wt * XS / c->soc_sd);
    }
    if (r) {
        gsl_vector_set(r, p0 + n, wt * (pman - c->pman) / c->pman_sd);
        gsl_vector_set(r, p0 + n + 1, wt * (gsl_vector_get(x, 1) - 1) / f->dur_sd);
    } else {
        gsl_matrix_set(J, p0 + n, 0, wt * XP / c->pman_sd);
        gsl_matrix_set(J, p0 + n + 1, 1, wt / f->dur_sd);
    }
}

static int comb_f(const gsl_vector *x, void *params, gsl_vector *r)
{
    comb_eval(params, x, r, NULL);
    return GSL_SUCCESS;
}

static int comb_df(const gsl_vector *x, void *params, gsl_matrix *J)
{
    comb_eval(params, x, NULL, J);
    return GSL_SUCCESS;
}

/* One non-linear least squares from start l (NULL: the commissioning), the duration's
 * prior of spread dsd. 1 when it converged inside the tables, with e filled. */
static int solve(cm_comb_fit *f, const cm_comb *c, const cm_comb_est *l, double dsd, cm_comb_est *e)
{
    int n = f->n, m = f->m;
    f->dur_sd = dsd;
    gsl_vector_set(f->x, 0, (l ? l->pman : c->pman) / XP);
    gsl_vector_set(f->x, 1, l ? l->scale : 1.0);
    for (int i = 0; i < n; i++) {
        gsl_vector_set(f->x, (size_t)(2 + i), (l ? l->q[i] : c->q[i]) / XQ);
        gsl_vector_set(f->x, (size_t)(2 + n + i), (l ? l->soc[i] : c->soc[i]) / XS);
    }
    gsl_multifit_nlinear_fdf fdf;
    memset(&fdf, 0, sizeof fdf);
    fdf.f = comb_f;
    fdf.df = comb_df;
    fdf.n = 2 * (size_t)m + n + 2;
    fdf.p = 2 * (size_t)n + 2;
    fdf.params = f;
    int info, rc = gsl_multifit_nlinear_init(f->x, &fdf, f->w);
    if (!rc)
        rc = gsl_multifit_nlinear_driver(50, 1e-6, 1e-10, 1e-10, NULL, NULL, &info, f->w);
    const gsl_vector *xs = gsl_multifit_nlinear_position(f->w);
    memset(e, 0, sizeof *e);
    e->pman = gsl_vector_get(xs, 0) * XP;
    e->scale = gsl_vector_get(xs, 1);
    if (rc || !isfinite(e->pman) || clamp_sc(f, e->scale) != e->scale)
        return 0;
    for (int i = 0; i < n; i++) {
        e->q[i] = gsl_vector_get(xs, (size_t)(2 + i)) * XQ;
        e->soc[i] = gsl_vector_get(xs, (size_t)(2 + n + i)) * XS;
        if (!isfinite(e->q[i]) || clamp_soc(f, e->soc[i]) != e->soc[i])
            return 0;
    }
    return 1;
}

int cm_comb_fit_window(cm_comb_fit *f, const cm_deriv *d, const cm_comb *c, const double *y,
                       int m, cm_comb_est *est, const char **why)
{
    int n = f->n;
    *why = NULL;
    if (!c || !c->ok) {
        *why = "the combustion model is not commissioned (calibrate save)";
        return -1;
    }
    if (2 * m < 2 * n + 2) {
        *why = "too few orders in the analysis band for the combustion model";
        return -1;
    }
    if (!f->have || f->m != m || memcmp(&f->key, c, sizeof *c) != 0) {
        if (build_tables(f, d, c, m)) {
            drop_tables(f);
            *why = "the combustion model does not fit the analysis band";
            return -1;
        }
    }
    f->y = y;
    cm_comb_est e;
    /* from the last good estimate, else from the commissioning; where that fails (a
     * misfire can draw the duration scale out of its range), once more from the
     * commissioning with the duration held at it */
    int good = solve(f, c, f->have_est ? &f->last : NULL, c->dur_sd, &e);
    if (!good)
        good = solve(f, c, NULL, 0.02 * c->dur_sd, &e);
    if (!good) {
        *why = "the combustion timing fit did not converge";
        if (!f->have_est)
            return -1;
        *est = f->last;
        est->converged = 0;
        return 1;
    }
    /* what the estimate says of each cylinder */
    const gsl_vector *fs = gsl_multifit_nlinear_residual(f->w);
    double ss = 0, yy = 0;
    for (int k = 0; k < 2 * m; k++) {
        double v = gsl_vector_get(fs, (size_t)k);
        ss += v * v;
        yy += y[k] * y[k];
    }
    e.rows_rms = sqrt(ss / (2 * m));
    e.fit_rsr = yy > 0 ? 100 * sqrt(ss / yy) : NAN;
    double vd = cm_engine_swept_volume(f->e), half = f->g.cyc / 2;
    for (int i = 0; i < n; i++) {
        double cw = interp2(f, f->cw, 1, 0, e.soc[i], e.scale, NULL, NULL);
        e.imep[i] = (f->fw + e.pman * f->mw + e.q[i] * cw) / vd;
        e.ca50[i] = e.soc[i] + e.scale * f->dca50;
        /* the peak between PK_LO and PK_HI, with a parabola through the best three */
        double *pk = f->scratch;
        for (int j = 0; j < f->npk; j++)
            pk[j] = f->ftr[f->jpk + j] + e.pman * f->mtr[f->jpk + j] +
                    e.q[i] * interp2(f, f->cpk, (size_t)f->npk, (size_t)j, e.soc[i], e.scale,
                                     NULL, NULL);
        int jm = 0;
        for (int j = 1; j < f->npk; j++)
            if (pk[j] > pk[jm])
                jm = j;
        double top = pk[jm], at = -half + (f->jpk + jm) * f->g.step;
        if (jm > 0 && jm < f->npk - 1) {
            double a = pk[jm - 1], b = pk[jm], cc = pk[jm + 1], den = a - 2 * b + cc;
            if (den < 0) {
                double dx = 0.5 * (a - cc) / den;
                top = b - 0.25 * (a - cc) * dx;
                at += dx * f->g.step;
            }
        }
        e.pmax[i] = top;
        e.thpk[i] = at;
    }
    e.converged = 1;
    f->last = e;
    f->have_est = 1;
    f->prec_valid = 0;
    *est = e;
    return 0;
}

const double *cm_comb_fit_pressure(cm_comb_fit *f)
{
    if (!f->have_est) {
        for (size_t k = 0; k < (size_t)f->np * f->n; k++)
            f->prec[k] = NAN;
        return f->prec;
    }
    if (!f->prec_valid) {
        /* exactly, not from the tables: made only when asked for */
        for (int i = 0; i < f->n; i++) {
            double *C = f->prec + (size_t)i * f->np; /* scratch before it is the pressure */
            parts(&f->g, &f->key, f->last.soc[i], f->last.scale, NULL, NULL, C);
            for (int j = 0; j < f->np; j++)
                f->scratch[j] = f->ftr[j] + f->last.pman * f->mtr[j] + f->last.q[i] * C[j];
            to_theta(&f->g, f->scratch, f->e->phase[i], C);
        }
        f->prec_valid = 1;
    }
    return f->prec;
}
