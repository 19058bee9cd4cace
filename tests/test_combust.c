/* test_combust.c — the combustion model (crankmon-model(7)) on noise-free pressures that
 * the model itself makes (cm_comb_trace): the commissioning fit recovers every parameter it
 * was made with; the premixed share's law, from runs at other loads, recovers each run's
 * share and the least-squares slope through the commissioning point; runs at the
 * commissioning's load, and pressures no engine makes, are refused with the reason and the
 * model is left as it was. */
#include "check.h"
#include "lib/combust.h"

#define DEG (M_PI / 180)

/* a 6V-92TA at 1200 rpm / 990 N m, the cylinders a little apart in start and heat */
static cm_comb made(const cm_engine *e)
{
    cm_comb c;
    memset(&c, 0, sizeof c);
    c.ncyl = e->ncyl;
    c.n = 1.34, c.ivc = -128 * DEG, c.evo = 92 * DEG, c.bd = 18 * DEG;
    c.beta = 0.30, c.m1 = 2.0, c.d1 = 10 * DEG, c.m2 = 1.3, c.d2 = 40 * DEG;
    c.pman = 0.108e6;
    for (int i = 0; i < e->ncyl; i++) {
        c.soc[i] = (-6.0 + 0.4 * (i % 3)) * DEG;
        c.q[i] = 2600.0 * (1 + 0.01 * (i - 2.5));
    }
    return c;
}

static double mean_q(const cm_comb *c)
{
    double s = 0;
    for (int i = 0; i < c->ncyl; i++)
        s += c->q[i] / c->ncyl;
    return s;
}

/* the same engine at a load where the heat is f of the commissioning's: more premixed, a
 * shorter diffusion burn, less boost, the start later */
static cm_comb at_load(const cm_comb *c0, double f, double beta)
{
    cm_comb c = *c0;
    c.beta = beta;
    c.d2 = c0->d2 * (0.5 + 0.5 * f);
    c.pman = c0->pman * f;
    for (int i = 0; i < c.ncyl; i++) {
        c.q[i] = c0->q[i] * f;
        c.soc[i] = c0->soc[i] + 2 * (1 - f) * DEG;
    }
    return c;
}

int main(void)
{
    cm_engine e;
    check_load_engine("ddc-6v92ta", &e);
    int n = e.ncyl;
    size_t pn = (size_t)cm_engine_cycle_points(&e) * n;
    double *p[3];
    for (int k = 0; k < 3; k++)
        if (!(p[k] = malloc(pn * sizeof *p[k])))
            return 99;
    const char *why = NULL;

    /* --- the commissioning fit: every parameter back ------------------------------------- */
    cm_comb t = made(&e), c;
    memset(&c, 0, sizeof c);
    c.tq_sd = 1.0, c.rpm = 1200;
    CHECK(cm_comb_trace(&e, &t, p[0]) == 0, "cm_comb_trace");
    int rc = cm_comb_learn(&e, p[0], &c, &why);
    CHECK(rc == 0, "cm_comb_learn on the model's own pressures: %s", why ? why : "");
    CHECK_NEAR(c.fit_rsr, 0, 0.05, "RSR against the pressures [%]");
    CHECK_NEAR(c.n, t.n, 1e-3, "polytropic exponent");
    CHECK_NEAR(c.ivc / DEG, t.ivc / DEG, 0.5, "closing [deg]");
    CHECK_NEAR(c.evo / DEG, t.evo / DEG, 0.5, "opening [deg]");
    CHECK_NEAR(c.beta, t.beta, 0.01, "premixed share");
    CHECK_NEAR(c.d1 / DEG, t.d1 / DEG, 0.3, "premixed duration [deg]");
    CHECK_NEAR(c.d2 / DEG, t.d2 / DEG, 0.5, "diffusion duration [deg]");
    CHECK_NEAR(c.pman, t.pman, 1e3, "manifold [Pa]");
    for (int i = 0; i < n; i++) {
        CHECK_NEAR(c.soc[i] / DEG, t.soc[i] / DEG, 0.05, "start of combustion [deg]");
        CHECK_NEAR(c.q[i] / t.q[i], 1, 2e-3, "heat, relative");
    }
    CHECK(c.beta_q == 0, "one run: no law of the load (%g)", c.beta_q);

    /* --- the premixed share's law from two other loads ----------------------------------- */
    /* made with the commissioning's learned shape, so that what is held is exact */
    cm_comb l1 = at_load(&c, 0.65, c.beta + 0.06), l2 = at_load(&c, 0.86, c.beta + 0.03);
    CHECK(cm_comb_trace(&e, &l1, p[1]) == 0 && cm_comb_trace(&e, &l2, p[2]) == 0,
          "cm_comb_trace at other loads");
    double beta[2], qrel[2];
    int bad = 7;
    cm_comb law = c;
    rc = cm_comb_learn_law(&e, &law, 2, (const double *const *)(p + 1), beta, qrel, &bad, &why);
    CHECK(rc == 0 && bad == -1, "cm_comb_learn_law: %s", why ? why : "");
    CHECK_NEAR(beta[0], l1.beta, 2e-3, "share at 65 % of the heat");
    CHECK_NEAR(beta[1], l2.beta, 2e-3, "share at 86 % of the heat");
    double r1 = mean_q(&l1) / mean_q(&c) - 1, r2 = mean_q(&l2) / mean_q(&c) - 1;
    CHECK_NEAR(qrel[0], r1, 2e-3, "relative heat at 65 %");
    CHECK_NEAR(qrel[1], r2, 2e-3, "relative heat at 86 %");
    double slope = (0.06 * r1 + 0.03 * r2) / (r1 * r1 + r2 * r2); /* -0.177 */
    CHECK_NEAR(law.beta_q, slope, 0.01, "the law's slope per relative heat");
    /* everything else is the commissioning's */
    law.beta_q = 0;
    CHECK(memcmp(&law, &c, sizeof c) == 0, "the law changes beta_q only");

    /* --- refused: no other load, and pressures no engine makes --------------------------- */
    cm_comb same = at_load(&c, 1.01, c.beta + 0.01);
    CHECK(cm_comb_trace(&e, &same, p[1]) == 0, "cm_comb_trace at the same load");
    law = c;
    rc = cm_comb_learn_law(&e, &law, 1, (const double *const *)(p + 1), NULL, NULL, &bad, &why);
    CHECK(rc == -1 && bad == -1 && why && strstr(why, "within 5 %"),
          "one load: refused, saying so (%s)", why ? why : "");
    CHECK(memcmp(&law, &c, sizeof c) == 0, "refused: the model as it was");
    for (size_t k = 0; k < pn; k++)
        p[2][k] = 1e6; /* a flat 1 MPa */
    CHECK(cm_comb_trace(&e, &l1, p[1]) == 0, "cm_comb_trace");
    rc = cm_comb_learn_law(&e, &law, 2, (const double *const *)(p + 1), NULL, NULL, &bad, &why);
    CHECK(rc == -1 && bad == 1 && why, "flat pressures in the second run: refused, naming it");
    CHECK(memcmp(&law, &c, sizeof c) == 0, "refused: the model as it was");

    for (int k = 0; k < 3; k++)
        free(p[k]);
    return check_summary("test_combust");
}
