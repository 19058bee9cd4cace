/* test_geometry.c — kinematics against finite differences and a conservation law. */
#include "check.h"
#include "lib/geometry.h"

static double fd(double (*f)(double, double), double t, double lambda)
{
    const double h = 1e-5;
    return (f(t + h, lambda) - f(t - h, lambda)) / (2 * h);
}

int main(void)
{
    cm_engine e;
    check_load_engine("ddc-6v92ta", &e);
    double lambda = e.r / e.l;
    double worst2 = 0, worst4 = 0, worst1 = 0, worstK = 0;
    for (int k = 0; k < 3600; k++) {
        double t = 2 * M_PI * k / 3600.0 + 1e-3;
        worst2 = fmax(worst2, fabs(cm_c2(t, lambda) - fd(cm_c1, t, lambda)));
        worst4 = fmax(worst4, fabs(cm_c4(t, lambda) - fd(cm_c3, t, lambda)));
        /* c1 is the piston velocity over r omega: ds/dtheta / r */
        const double h = 1e-5;
        double ds = (cm_piston_s(t + h, e.r, e.l) - cm_piston_s(t - h, e.r, e.l)) / (2 * h);
        worst1 = fmax(worst1, fabs(cm_c1(t, lambda) - ds / e.r));
        /* K = J'/2 */
        double Jp, Jm, K;
        cm_inertia_at(&e, e.je, t + h, &Jp, NULL);
        cm_inertia_at(&e, e.je, t - h, &Jm, NULL);
        cm_inertia_at(&e, e.je, t, NULL, &K);
        worstK = fmax(worstK, fabs(K - (Jp - Jm) / (4 * h)));
    }
    CHECK(worst2 <= 1e-6, "c2 vs finite difference of c1: %.3g > 1e-6", worst2);
    CHECK(worst4 <= 1e-6, "c4 vs finite difference of c3: %.3g > 1e-6", worst4);
    CHECK(worst1 <= 1e-6, "c1 vs finite difference of s / r: %.3g > 1e-6", worst1);
    CHECK(worstK <= 1e-6, "K vs J'/2: %.3g > 1e-6 kg m^2", worstK);

    /* thesis (3.7) as printed equals our c2 */
    double w37 = 0;
    for (int k = 0; k < 720; k++) {
        double t = 2 * M_PI * k / 720.0, u = sqrt(1 - lambda * lambda * sin(t) * sin(t));
        double th = (1 + lambda * cos(t) / u) *
                    (cos(t) + lambda * sin(t) * sin(t) / u * (lambda * cos(t) / u - 1));
        w37 = fmax(w37, fabs(th - cm_c2(t, lambda)));
    }
    CHECK(w37 <= 1e-12, "c2 vs thesis (3.7): %.3g > 1e-12", w37);
    /* Known values: at TDC c1 = 0, c2 = 1 + lambda; at 90 deg c1 = 1, c3 = 0. */
    CHECK_NEAR(cm_c1(0, lambda), 0, 1e-15, "c1(0)");
    CHECK_NEAR(cm_c2(0, lambda), 1 + lambda, 1e-14, "c2(0)");
    CHECK_NEAR(cm_c1(M_PI / 2, lambda), 1, 1e-14, "c1(90 deg)");
    CHECK_NEAR(cm_c3(M_PI / 2, lambda), 0, 1e-14, "c3(90 deg)");
    CHECK_NEAR(cm_c3(0, lambda), lambda, 1e-15, "c3(0)");
    CHECK_NEAR(cm_piston_s(M_PI, e.r, e.l), 2 * e.r, 1e-15, "stroke = 2 r");

    /* Work of a constant pressure over a revolution is zero: integral of T_p = 0. */
    double p[CM_MAX_CYL] = {0}, w = 0;
    p[2] = 5e6;
    int n = 7200;
    for (int k = 0; k < n; k++)
        w += cm_gas_torque_at(&e, 2 * M_PI * k / n, p) * 2 * M_PI / n;
    CHECK_NEAR(w, 0, 1e-6, "work of constant pressure over a revolution [J]");
    /* ... and over the expansion half-stroke it is P A_p 2 r. */
    w = 0;
    for (int k = 0; k < n; k++) {
        double t = e.phase[2] + M_PI * (k + 0.5) / n;
        w += cm_gas_torque_at(&e, t, p) * M_PI / n;
    }
    CHECK_NEAR(w, 5e6 * e.ap * 2 * e.r, 1e-4 * 5e6 * e.ap * 2 * e.r, "work TDC to BDC [J]");
    /* the work integral: a constant pressure does no work over a cycle; one held only from
     * TDC to BDC does p V_d (the edges fall where the piston stands still) */
    {
        int np = cm_engine_cycle_points(&e);
        double *pr = malloc((size_t)np * sizeof *pr), vd = cm_engine_swept_volume(&e);
        for (int i = 0; i < e.ncyl; i++) {
            for (int j = 0; j < np; j++)
                pr[j] = 5e6;
            CHECK(fabs(cm_cylinder_work(&e, i, pr, np)) < 1e-9 * 5e6 * vd,
                  "cylinder %d: constant pressure, no work (%.3g J)", i + 1,
                  cm_cylinder_work(&e, i, pr, np));
            for (int j = 0; j < np; j++) {
                double u = fmod(j * e.pstep - e.phase[i] + 4 * M_PI, 2 * M_PI);
                pr[j] = u < M_PI ? 5e6 : 0;
            }
            double wk = cm_cylinder_work(&e, i, pr, np);
            CHECK(fabs(wk - 5e6 * vd) < 1e-4 * 5e6 * vd,
                  "cylinder %d: 5 MPa over the down stroke: %.4f J, want p V_d %.4f J", i + 1, wk,
                  5e6 * vd);
        }
        free(pr);
    }
    /* the shared tables: midpoints half a pitch after each tooth edge, J - J_E and K at them
     * and on the pressure grid as cm_inertia_at gives them */
    int nt = cm_engine_cycle_teeth(&e), np = cm_engine_cycle_points(&e);
    double *tm = malloc((size_t)nt * sizeof *tm), *tj = malloc((size_t)nt * sizeof *tj),
           *tk = malloc((size_t)nt * sizeof *tk), *ga = malloc((size_t)np * sizeof *ga),
           *gj = malloc((size_t)np * sizeof *gj), *gk = malloc((size_t)np * sizeof *gk);
    cm_tooth_midpoints(&e, nt, tm);
    cm_inertia_table(&e, nt, tm, tj, tk);
    cm_inertia_grid(&e, np, ga, gj, gk);
    double pitch = 2 * M_PI / e.teeth, wt = 0, wg = 0;
    for (int k = 0; k < nt; k++) {
        wt = fmax(wt, fabs(tm[k] - (e.tooth0 + (k + 0.5) * pitch)));
        double J, K;
        cm_inertia_at(&e, e.je, tm[k], &J, &K);
        wt = fmax(wt, fmax(fabs(tj[k] - (J - e.je)), fabs(tk[k] - K)));
    }
    for (int j = 0; j < np; j++) {
        double J, K;
        cm_inertia_at(&e, e.je, j * e.pstep, &J, &K);
        wg = fmax(wg,
                  fmax(fabs(ga[j] - j * e.pstep), fmax(fabs(gj[j] - (J - e.je)), fabs(gk[j] - K))));
    }
    CHECK(wt <= 1e-12, "tooth-midpoint tables: off by %.3g > 1e-12", wt);
    CHECK(wg <= 1e-12, "pressure-grid tables: off by %.3g > 1e-12", wg);
    CHECK_NEAR(tm[1] - tm[0], pitch, 1e-14, "midpoints one pitch apart [rad]");
    free(tm);
    free(tj);
    free(tk);
    free(ga);
    free(gj);
    free(gk);
    return check_summary("test_geometry");
}
