/* test_wheel.c — the tooth wheel's errors learned from operating points made by the forward
 * model (exact data, read on the flexible crank's flywheel), with a known pattern of pitch
 * errors, a J_E off the engine file's and a harmonic torque of its own at each point; on a
 * two-stroke with a flexible crank and on a rigid four-stroke. */
#include <gsl/gsl_errno.h>

#include "check.h"
#include "lib/deriv.h"
#include "lib/geometry.h"
#include "lib/model.h"
#include "lib/wheel.h"

/* one point: pressures scaled by sc at omega0 [rad/s], J_E je, harmonic torque th at gam;
 * tooth speeds as a wheel with relative interval errors ew reads them */
static void point(const cm_engine *e, double sc, double omega0, double je, double th, double gam,
                  const double *ew, double *p, double *w)
{
    int np = cm_engine_cycle_points(e), nt = cm_engine_cycle_teeth(e);
    for (int i = 0; i < e->ncyl; i++)
        for (int j = 0; j < np; j++) {
            double s = sin((j * e->pstep - e->phase[i] - 0.12) / (e->strokes == 4 ? 4 : 2));
            p[(size_t)i * np + j] = sc * (11e6 / (30.25 * s * s + 1) - 0.45e6);
        }
    double *tq = malloc((size_t)np * sizeof *tq);
    cm_gas_torque_table(e, p, (size_t)np, tq);
    cm_fwd *f = cm_fwd_alloc(e);
    cm_fwd_params prm = {je, e->b, th * cos(gam), th * sin(gam)};
    cm_fwd_result r;
    CHECK(cm_fwd_set_torque_table(f, tq, (size_t)np) == 0 &&
              cm_fwd_periodic(f, &prm, omega0, w, &r) == 0 &&
              cm_flywheel_teeth(e, e->crank_mode_hz, omega0, w) == 0,
          "forward model at %.1f rad/s", omega0);
    for (int k = 0; k < nt; k++)
        w[k] /= 1 + ew[k];
    cm_fwd_free(f);
    free(tq);
}

/* the wheel's pattern (period: one turn, teeth intervals) learned on engine e */
static void run(const cm_engine *ep, const char *name)
{
    cm_engine e = *ep;
    int z = e.teeth;
    int np = cm_engine_cycle_points(&e), nt = cm_engine_cycle_teeth(&e);
    double *ew = malloc((size_t)nt * sizeof *ew), *got = malloc((size_t)nt * sizeof *got);
    double *p[3], *w[3];
    /* a pattern of 1e-3 (0.003 deg a tooth), zero mean; and an eccentricity, which the
     * points cannot tell from their harmonic torques: it is to be left out */
    double mean = 0, *ecc = malloc((size_t)nt * sizeof *ecc);
    for (int k = 0; k < nt; k++) {
        ew[k] = 1e-3 * sin(2.7 * (k % z) * (k % z) + 0.3 * (k % z));
        mean += ew[k] / nt;
    }
    double a1 = 0, b1 = 0;
    for (int k = 0; k < nt; k++) {
        double u = 2 * M_PI * (k + 0.5) / z;
        ew[k] -= mean;
        a1 += 2.0 / nt * ew[k] * cos(u);
        b1 += 2.0 / nt * ew[k] * sin(u);
    }
    for (int k = 0; k < nt; k++) {
        double u = 2 * M_PI * (k + 0.5) / z;
        ew[k] -= a1 * cos(u) + b1 * sin(u); /* the pattern to learn */
        ecc[k] = ew[k] + 0.5e-3 * cos(u);   /* the wheel: with its eccentricity */
    }
    const double sc[3] = {1.0, 0.6, 0.8}, om[3] = {125.66, 157.08, 104.72};
    const double th[3] = {150, 80, 120}, gam[3] = {0.5, 2.0, 4.0};
    for (int s = 0; s < 3; s++) {
        p[s] = malloc((size_t)np * e.ncyl * sizeof *p[s]);
        w[s] = malloc((size_t)nt * sizeof *w[s]);
        point(&e, sc[s], om[s], 1.05 * e.je, th[s], gam[s], ecc, p[s], w[s]);
    }
    cm_wheel_fit fit;
    CHECK(cm_wheel_learn(&e, 3, (const double *const *)w, (const double *const *)p, NULL, got,
                         &fit) == 0,
          "%s, three points: learned (%s)", name, fit.why ? fit.why : "");
    double worst = 0;
    for (int k = 0; k < nt; k++)
        worst = fmax(worst, fabs(got[k] - ew[k]));
    CHECK(worst < 2e-5, "%s: every interval's error within 2e-5 of 1e-3 (worst %.2g)", name, worst);
    CHECK_NEAR(fit.je_rel, 0.05, 1e-3, "J_E the points show, over the file's, - 1");
    if (e.crank_mode_hz > 0)
        CHECK_NEAR(fit.mode_hz, e.crank_mode_hz, 10, "the crank mode the points show [Hz]");
    CHECK_NEAR(fit.rms_deg, 1e-3 * 0.7 * 360 / z, 1e-3 * 0.2 * 360 / z, "rms [deg]");
    /* exact points: one wheel pattern and the fitted terms leave nothing of 0.07 % */
    CHECK(fit.rms0 > 0.05 && fit.rms1 < 0.01 * fit.rms0,
          "%s: the points against the model %.4f %% rms, after the fit %.2g %%", name, fit.rms0,
          fit.rms1);
    /* the speed it gives back is the engine's, but for the eccentricity */
    cm_wheel_apply(&e, got, w[0]);
    double *w0 = malloc((size_t)nt * sizeof *w0), *zero = calloc((size_t)nt, sizeof *zero);
    for (int k = 0; k < nt; k++)
        zero[k] = 0.5e-3 * cos(2 * M_PI * (k + 0.5) / z);
    point(&e, sc[0], om[0], 1.05 * e.je, th[0], gam[0], zero, p[0], w0);
    worst = 0;
    for (int k = 0; k < nt; k++)
        worst = fmax(worst, fabs(w[0][k] - w0[k]) / w0[k]);
    CHECK(worst < 2e-5, "%s: corrected speed within 2e-5 of the engine's (worst %.2g)", name,
          worst);
    /* one point cannot tell the wheel from the engine on a two-stroke */
    if (e.strokes == 2)
        CHECK(cm_wheel_learn(&e, 1, (const double *const *)w, (const double *const *)p, NULL, got,
                             &fit) == -1 &&
                  fit.why && strstr(fit.why, "must differ in load or speed"),
              "one point is refused: %s", fit.why ? fit.why : "(accepted)");
    for (int s = 0; s < 3; s++) {
        free(p[s]);
        free(w[s]);
    }
    free(ew);
    free(ecc);
    free(got);
    free(w0);
    free(zero);
}

/* Exact data: at each point the model of the engine file itself (nominal J_E, crank mode,
 * no harmonic torque), read through a wheel whose intervals make the speed m (1 - e_k), a
 * known pattern of 1e-3 without mean and first order. The linear model rho = -e then holds
 * exactly, and the learned pattern is the known one but for what the wheel moves the mean
 * speed by (the pattern times the fluctuation, some 1e-6 of it, which the fit reads as a
 * speed change): within 5e-8, 5e-5 of the pattern. */
static void exact(const cm_engine *e, const char *name)
{
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e), z = e->teeth;
    double *ew = malloc((size_t)nt * sizeof *ew), *x = malloc((size_t)nt * sizeof *x);
    double *got = malloc((size_t)nt * sizeof *got), *p[2], *w[2];
    for (int k = 0; k < nt; k++) {
        int j = k % z;
        double u = 2 * M_PI * (j + 0.5) / z;
        /* orders 2 to 5 of the turn, and a tooth 7 off by 3e-3 (its mean spread over all) */
        ew[k] = 0.4e-3 * cos(2 * u + 0.2) + 0.3e-3 * sin(3 * u) + 0.2e-3 * cos(5 * u + 1.0) +
                (j == 7 ? 3e-3 : 0) - 3e-3 / z;
    }
    /* tooth 7's spike has a first order too: take it out, as the wheel cannot hold it */
    double a1 = 0, b1 = 0;
    for (int j = 0; j < z; j++) {
        double u = 2 * M_PI * (j + 0.5) / z;
        a1 += 2.0 / z * ew[j] * cos(u);
        b1 += 2.0 / z * ew[j] * sin(u);
    }
    for (int k = 0; k < nt; k++) {
        double u = 2 * M_PI * (k % z + 0.5) / z;
        ew[k] -= a1 * cos(u) + b1 * sin(u);
        x[k] = ew[k] / (1 - ew[k]); /* omega / (1 + x) = omega (1 - e) */
    }
    const double sc[2] = {1.0, 0.55}, om[2] = {125.66, 157.08};
    for (int s = 0; s < 2; s++) {
        p[s] = malloc((size_t)np * e->ncyl * sizeof *p[s]);
        w[s] = malloc((size_t)nt * sizeof *w[s]);
        point(e, sc[s], om[s], e->je, 0, 0, x, p[s], w[s]);
    }
    cm_wheel_fit fit;
    CHECK(cm_wheel_learn(e, 2, (const double *const *)w, (const double *const *)p, NULL, got,
                         &fit) == 0,
          "%s, exact data: learned (%s)", name, fit.why ? fit.why : "");
    double worst = 0;
    for (int k = 0; k < nt; k++)
        worst = fmax(worst, fabs(got[k] - ew[k]));
    CHECK(worst < 5e-8, "%s, exact data: every interval's error within 5e-8 (worst %.2g)", name,
          worst);
    CHECK_NEAR(fit.je_rel, 0, 1e-6, "exact data: the engine file's J_E");
    CHECK(fit.rms1 < 1e-4, "%s, exact data: nothing left after the fit (%.2g %%)", name, fit.rms1);
    for (int s = 0; s < 2; s++) {
        free(p[s]);
        free(w[s]);
    }
    free(ew);
    free(x);
    free(got);
}

/* A 60-2 wheel: the intervals filled in across its gap teach the wheel nothing. Spoiled
 * speeds there learn the same pattern as clean ones, and it is 0 there. */
static void gap_wheel(const cm_engine *ep)
{
    cm_engine e = *ep;
    e.nmissing = 2;
    e.missing[0] = 58;
    e.missing[1] = 59;
    int np = cm_engine_cycle_points(&e), nt = cm_engine_cycle_teeth(&e);
    double *ew = calloc((size_t)nt, sizeof *ew), *got[2], *p[3], *w[3];
    for (int k = 0; k < nt; k++)
        ew[k] = 1e-3 * sin(2.7 * (k % 60) * (k % 60));
    const double sc[3] = {1.0, 0.6, 0.8}, om[3] = {125.66, 157.08, 104.72};
    for (int s = 0; s < 3; s++) {
        p[s] = malloc((size_t)np * e.ncyl * sizeof *p[s]);
        w[s] = malloc((size_t)nt * sizeof *w[s]);
        point(&e, sc[s], om[s], e.je, 100, s, ew, p[s], w[s]);
    }
    cm_wheel_fit fit;
    for (int pass = 0; pass < 2; pass++) {
        got[pass] = malloc((size_t)nt * sizeof *got[pass]);
        if (pass == 1) /* the filled intervals spoiled by 2 % */
            for (int s = 0; s < 3; s++)
                for (int k = 0; k < nt; k++)
                    if (cm_engine_interval_filled(&e, k))
                        w[s][k] *= 1.02;
        CHECK(cm_wheel_learn(&e, 3, (const double *const *)w, (const double *const *)p, NULL,
                             got[pass], &fit) == 0,
              "60-2 wheel: learned (%s)", fit.why ? fit.why : "");
    }
    double diff = 0, filled = 0;
    for (int k = 0; k < nt; k++) {
        diff = fmax(diff, fabs(got[1][k] - got[0][k]));
        if (cm_engine_interval_filled(&e, k))
            filled = fmax(filled, fabs(got[0][k]));
    }
    CHECK(diff < 1e-12, "60-2 wheel: spoiled filled intervals change nothing (%.2g)", diff);
    CHECK(filled == 0, "60-2 wheel: no error learned for a filled interval (%.2g)", filled);
    for (int s = 0; s < 3; s++) {
        free(p[s]);
        free(w[s]);
    }
    free(got[0]);
    free(got[1]);
    free(ew);
}

/* A lost tooth the reader filled in, in one point only: the point's own marks keep it out.
 * Spoiled there by 5 %, the wheel learned with the marks is the one learned from clean data
 * with the same marks; that tooth is still learned from the other points (and both turns),
 * and without the marks the spoiled interval moves the answer. */
static void own_marks(const cm_engine *ep)
{
    cm_engine e = *ep;
    e.nmissing = 2;
    e.missing[0] = 58;
    e.missing[1] = 59;
    int np = cm_engine_cycle_points(&e), nt = cm_engine_cycle_teeth(&e);
    double *ew = calloc((size_t)nt, sizeof *ew), *got[3], *p[3], *w[3];
    unsigned char *f[3];
    for (int k = 0; k < nt; k++)
        ew[k] = cm_engine_interval_filled(&e, k) ? 0 : 1e-3 * sin(2.7 * (k % 60) * (k % 60));
    const double sc[3] = {1.0, 0.6, 0.8}, om[3] = {125.66, 157.08, 104.72};
    for (int s = 0; s < 3; s++) {
        p[s] = malloc((size_t)np * e.ncyl * sizeof *p[s]);
        w[s] = malloc((size_t)nt * sizeof *w[s]);
        f[s] = malloc((size_t)nt);
        point(&e, sc[s], om[s], e.je, 100, s, ew, p[s], w[s]);
        for (int k = 0; k < nt; k++)
            f[s][k] = (unsigned char)cm_engine_interval_filled(&e, k);
    }
    f[1][20] = f[1][21] = 1; /* point 1: tooth 21 of the first turn lost and filled in */
    cm_wheel_fit fit;
    /* pass 0: clean, marked; 1: spoiled, marked; 2: spoiled, the pattern's marks only;
     * 3: clean, the pattern's marks only */
    double *got3 = malloc((size_t)nt * sizeof *got3);
    CHECK(cm_wheel_learn(&e, 3, (const double *const *)w, (const double *const *)p, NULL, got3,
                         &fit) == 0,
          "lost tooth, clean: learned (%s)", fit.why ? fit.why : "");
    for (int pass = 0; pass < 3; pass++) {
        got[pass] = malloc((size_t)nt * sizeof *got[pass]);
        if (pass == 1)
            w[1][20] *= 1.05, w[1][21] *= 0.95;
        CHECK(cm_wheel_learn(&e, 3, (const double *const *)w, (const double *const *)p,
                             pass < 2 ? (const unsigned char *const *)f : NULL, got[pass],
                             &fit) == 0,
              "lost tooth, pass %d: learned (%s)", pass, fit.why ? fit.why : "");
    }
    double diff = 0, moved = 0;
    for (int k = 0; k < nt; k++) {
        diff = fmax(diff, fabs(got[1][k] - got[0][k]));
        moved = fmax(moved, fabs(got[2][k] - got[0][k]));
    }
    CHECK(diff < 1e-12, "lost tooth: the spoiled, marked intervals change nothing (%.2g)", diff);
    CHECK(moved > 1e-4, "lost tooth: unmarked, they move the wheel learned (%.2g)", moved);
    /* (point 1's mean speed, over its measured intervals, moves a little with the marks: the
     * whole pattern moves by some 1e-4) */
    CHECK(fabs(got[0][20] - got3[20]) < 2.5e-4 && fabs(got[0][20]) > 3e-4,
          "lost tooth: interval 20 still learned from the rest (%.3g; from all rows %.3g)",
          got[0][20], got3[20]);
    free(got3);
    CHECK(got[0][58] == 0 && got[0][118] == 0, "lost tooth: none learned across the gap");
    for (int s = 0; s < 3; s++) {
        free(p[s]);
        free(w[s]);
        free(f[s]);
    }
    for (int pass = 0; pass < 3; pass++)
        free(got[pass]);
    free(ew);
}

int main(void)
{
    gsl_set_error_handler_off();
    cm_engine e, e4;
    check_load_engine("ddc-6v92ta", &e);
    check_load_engine("inline6-4s", &e4);
    run(&e, "two-stroke V6, crank mode 670 Hz");
    /* a four-stroke's cycle holds the wheel twice; a rigid crank */
    run(&e4, "four-stroke inline six, rigid");
    exact(&e, "two-stroke V6, crank mode 670 Hz");
    exact(&e4, "four-stroke inline six, rigid");
    gap_wheel(&e4);
    own_marks(&e4);
    return check_summary("test_wheel");
}
