/* test_recon.c — pressure from speed on noise-free data made by the forward model from
 * template pressures: the template fit recovers each cylinder's scale exactly, the peak
 * angle search finds the peak, and the per-cylinder refinement recovers widths and angles
 * that differ between cylinders (and is kept only then). The speed is read on the flywheel
 * of the engine file's flexible crank (crank_mode_Hz), to the orders analysed; once more on
 * a rigid crank. */
#include <gsl/gsl_errno.h>

#include "check.h"
#include "lib/analysis.h"
#include "lib/deriv.h"
#include "lib/model.h"
#include "lib/recon.h"

static void make(const cm_engine *e, const cm_deriv *d, const double *scale, const double *w,
                 const double *pk, double *p, double *omega)
{
    int np = cm_engine_cycle_points(e), nt = cm_engine_cycle_teeth(e);
    cm_tpl t = {0, e->tpl.pmax, e->tpl.p0, 0, 0, 0, CM_MODEL_THESIS};
    for (int i = 0; i < e->ncyl; i++) {
        t.w = w[i];
        for (int j = 0; j < np; j++)
            p[(size_t)i * np + j] = scale[i] * cm_tpl_pressure(e, &t, i, pk[i], j * e->pstep);
    }
    double *tq = malloc((size_t)np * sizeof *tq);
    cm_gas_torque_table(e, p, (size_t)np, tq);
    cm_fwd *f = cm_fwd_alloc(e);
    cm_fwd_params prm = cm_fwd_params_nominal(e);
    cm_fwd_result r;
    if (cm_fwd_set_torque_table(f, tq, (size_t)np) || cm_fwd_periodic(f, &prm, 125.66, omega, &r))
        exit(99);
    (void)nt;
    if (cm_deriv_flywheel_teeth(d, omega, e->crank_mode_hz))
        exit(99);
    cm_fwd_free(f);
    free(tq);
}

int main(void)
{
    gsl_set_error_handler_off();
    cm_engine e;
    check_load_engine("ddc-6v92ta", &e);
    int np = cm_engine_cycle_points(&e), nt = cm_engine_cycle_teeth(&e);
    double *p = malloc((size_t)np * e.ncyl * sizeof *p),
           *omega = malloc((size_t)nt * sizeof *omega);
    cm_deriv *d = cm_deriv_alloc(&e, 29); /* noise-free: many orders */
    cm_recon *rc = cm_recon_alloc(&e);
    cm_recon_result res;
    const double deg = M_PI / 180;

    /* one template for all, cylinder 3 at 0.9: exact scales and the peak angle found */
    double sc[6] = {1, 1, 0.9, 1, 1, 1}, w[6], pk[6];
    for (int i = 0; i < 6; i++)
        w[i] = 5.5, pk[i] = 9.0 * deg;
    make(&e, d, sc, w, pk, p, omega);
    cm_tpl t = {5.5, e.tpl.pmax, e.tpl.p0, 6.5 * deg, 1, 0, CM_MODEL_THESIS};
    CHECK(cm_recon_window(rc, d, &t, omega, NAN, NULL, p, &res) == 0, "reconstruction");
    CHECK_NEAR(res.peak / deg, 9.0, 0.1, "peak angle found [deg]");
    for (int i = 0; i < 6; i++) {
        char what[64];
        snprintf(what, sizeof what, "dP of cylinder %d", i + 1);
        CHECK_NEAR(res.dp[i], sc[i], 0.01, what);
    }
    CHECK(res.p_rsr < 2.0, "pressure RSR %.2f %% < 2 %%", res.p_rsr);
    CHECK(res.tp_rsr < 2.0, "torque RSR %.2f %% < 2 %%", res.tp_rsr);

    /* widths and angles that differ between cylinders: refinement is worth it */
    double w2[6] = {4.8, 6.2, 5.0, 6.0, 5.3, 5.8}, pk2[6] = {7, 10, 8, 11, 9, 7.5};
    for (int i = 0; i < 6; i++)
        pk2[i] *= deg;
    make(&e, d, sc, w2, pk2, p, omega);
    t.refine = 0;
    cm_recon_window(rc, d, &t, omega, NAN, NULL, p, &res);
    double rsr_lin = res.p_rsr;
    t.refine = 1;
    CHECK(cm_recon_window(rc, d, &t, omega, NAN, NULL, p, &res) == 0, "refined reconstruction");
    CHECK(res.refined, "the refinement is kept where cylinders differ");
    double worst_w = 0, worst_pk = 0, worst_dp = 0;
    for (int i = 0; i < 6; i++) {
        worst_w = fmax(worst_w, fabs(res.w[i] - w2[i]));
        worst_pk = fmax(worst_pk, fabs(res.thpk[i] - pk2[i]) / deg);
        worst_dp = fmax(worst_dp, fabs(res.dp[i] - sc[i]));
    }
    CHECK(worst_w < 0.05, "per-cylinder w within 0.05 (worst %.3f)", worst_w);
    CHECK(worst_pk < 0.1, "per-cylinder peak within 0.1 deg (worst %.3f)", worst_pk);
    CHECK(worst_dp < 0.005, "per-cylinder dP within 0.005 (worst %.4f)", worst_dp);
    CHECK(res.p_rsr < 0.5 * rsr_lin, "refined pressure RSR %.2f %% below half the linear %.2f %%",
          res.p_rsr, rsr_lin);

    /* one template for all again: whether or not the refinement is kept (on exact data both
     * residuals are rounding), it must not move the cylinders apart */
    make(&e, d, sc, w, pk, p, omega);
    cm_recon_window(rc, d, &t, omega, NAN, NULL, p, &res);
    worst_w = worst_pk = 0;
    for (int i = 0; i < 6; i++) {
        worst_w = fmax(worst_w, fabs(res.w[i] - 5.5));
        worst_pk = fmax(worst_pk, fabs(res.thpk[i] / deg - 9.0));
    }
    CHECK(worst_w < 0.05 && worst_pk < 0.1, "one template: refinement stays put (w %.3f, %.3f deg)",
          worst_w, worst_pk);
    cm_recon_free(rc);

    /* a rigid crank, as the thesis's model */
    cm_engine er = e;
    er.crank_mode_hz = 0;
    rc = cm_recon_alloc(&er);
    make(&er, d, sc, w, pk, p, omega);
    t.refine = 0;
    CHECK(cm_recon_window(rc, d, &t, omega, NAN, NULL, p, &res) == 0, "rigid: reconstruction");
    for (int i = 0; i < 6; i++)
        CHECK(fabs(res.dp[i] - sc[i]) < 0.01, "rigid: dP of cylinder %d %.4f, want %.2f", i + 1,
              res.dp[i], sc[i]);
    /* and the flexible crank's speed read as if rigid: the gain at the firing orders (2-9 %)
     * moves every dP; relative to each other they stay */
    make(&e, d, sc, w, pk, p, omega);
    CHECK(cm_recon_window(rc, d, &t, omega, NAN, NULL, p, &res) == 0, "rigid on flexible");
    CHECK(res.dp[0] > 1.02, "rigid on flexible: dP of cylinder 1 %.3f is too high", res.dp[0]);
    cm_recon_free(rc);
    cm_deriv_free(d);
    free(p);
    free(omega);
    return check_summary("test_recon");
}
