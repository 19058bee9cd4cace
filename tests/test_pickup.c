/* test_pickup.c — a missing-tooth wheel in the library: the engine file's pattern, the
 * intervals flagged as filled in, and identification taking no rows from them; the cam
 * phase from the speed's half orders. */
#include "check.h"
#include "lib/camphase.h"
#include "lib/engine.h"
#include "lib/ident.h"
#include "lib/model.h"
#include "lib/recon.h"

/* exact synthetic rows y = J x - ts sin - tc cos - c0 (torque form), n rows a cycle */
static void rows(int n, double je, double *theta, double *x, double *y)
{
    for (int k = 0; k < n; k++) {
        theta[k] = 4 * M_PI * (k + 0.5) / n;
        x[k] = 150 * sin(3 * theta[k] + 0.3) + 40 * cos(6 * theta[k]) + 20 * sin(theta[k]);
        y[k] = je * x[k] - 50 * sin(theta[k]) - 20 * cos(theta[k]) + 990;
    }
}

/* J_E of 3 cycles of rows whose intervals 57-59 of each turn (those a 60-2 wheel fills in)
 * are spoiled (y there * 3) */
static double je_spoiled(const cm_engine *e, int est)
{
    int n = cm_engine_cycle_teeth(e);
    double theta[240], x[240], y[240];
    cm_ident *id = cm_ident_alloc(e, n);
    cm_ident_settings s = *cm_ident_get(id);
    s.estimator = est;
    s.form = CM_FORM_TORQUE;
    s.window = 3;
    cm_ident_set(id, &s);
    rows(n, 3.1, theta, x, y);
    for (int k = 0; k < n; k++)
        if (k % 60 >= 57)
            y[k] *= 3;
    cm_ident_result r;
    for (int c = 0; c < (est == CM_EST_SLS ? 3 : 40); c++)
        cm_ident_cycle(id, theta, x, y, &r);
    cm_ident_free(id);
    return r.ok ? r.je : NAN;
}

/* The forward model's cycle of engine e with cylinder `weak` (or none, -1) at 80 % of the
 * template's pressure, and the same cycle begun 360 degrees later (the two turns swapped). */
static void model_cycle(const cm_engine *e, int weak, double *w, double *ws, double *p)
{
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e), z = e->teeth;
    cm_tpl t = {e->tpl.w, e->tpl.pmax, e->tpl.p0, e->tpl.peak, 0, 0, CM_MODEL_THESIS};
    for (int i = 0; i < e->ncyl; i++)
        for (int j = 0; j < np; j++)
            p[(size_t)i * np + j] =
                (i == weak ? 0.8 : 1.0) * cm_tpl_pressure(e, &t, i, t.peak, j * e->pstep);
    double *tq = malloc((size_t)np * sizeof *tq);
    cm_gas_torque_table(e, p, (size_t)np, tq);
    cm_fwd *f = cm_fwd_alloc(e);
    cm_fwd_params prm = cm_fwd_params_nominal(e);
    cm_fwd_result r;
    CHECK(cm_fwd_set_torque_table(f, tq, (size_t)np) == 0 &&
              cm_fwd_periodic(f, &prm, 125.66, w, &r) == 0,
          "cam phase: forward model");
    for (int k = 0; k < nt; k++)
        ws[k] = w[(k + z) % nt];
    cm_fwd_free(f);
    free(tq);
}

/* The pressures of p, begun 360 degrees later (what a cycle begun a revolution late holds). */
static void shift_p(const cm_engine *e, const double *p, double *q)
{
    int np = cm_engine_cycle_points(e);
    for (int i = 0; i < e->ncyl; i++)
        for (int j = 0; j < np; j++)
            q[(size_t)i * np + j] = p[(size_t)i * np + (j + np / 2) % np];
}

static int verdict(const cm_engine *e, const double *w, const double *p, cm_camphase_state *st)
{
    cm_camphase *c = cm_camphase_alloc(e);
    for (int n = 0; n < 4; n++)
        cm_camphase_add(c, w, p);
    cm_camphase_get(c, st);
    cm_camphase_free(c);
    return st->verdict;
}

static void cam_phase(const cm_engine *e6)
{
    int sigma[CM_MAX_CYL];
    CHECK(
        cm_camphase_symmetric(e6, sigma) && sigma[0] == 3 && sigma[1] == 4 && sigma[2] == 5 &&
            sigma[3] == 0 && sigma[5] == 2,
        "inline six: 360 degrees maps firing index 1 to 4, 2 to 5, 3 to 6 (labels 1/6, 5/2, 3/4)");
    cm_engine e5 = *e6;
    e5.ncyl = 5;
    for (int i = 0; i < 5; i++)
        e5.phase[i] = i * 144 * M_PI / 180;
    CHECK(!cm_camphase_symmetric(&e5, NULL), "inline five: not mapped onto itself");
    int nt = cm_engine_cycle_teeth(e6), np = cm_engine_cycle_points(e6);
    double *w = malloc((size_t)nt * sizeof *w), *ws = malloc((size_t)nt * sizeof *ws);
    double *p = malloc((size_t)np * CM_MAX_CYL * sizeof *p),
           *q = malloc((size_t)np * CM_MAX_CYL * sizeof *q);
    cm_camphase_state st;
    /* the five, cylinders alike: from speed alone, either way */
    model_cycle(&e5, -1, w, ws, p);
    CHECK(verdict(&e5, w, NULL, &st) == CM_CAM_AS_READ && st.corr > 0.99,
          "inline five, speed alone: as read (correlation %+.3f)", st.corr);
    CHECK(verdict(&e5, ws, NULL, &st) == CM_CAM_SHIFTED && st.corr < -0.99,
          "inline five, speed alone, begun a revolution late: shifted (%+.3f)", st.corr);
    /* the six, cylinders alike: undecidable from speed alone; with pressures, the model has
     * no half orders either */
    model_cycle(e6, -1, w, ws, p);
    CHECK(verdict(e6, ws, NULL, &st) == CM_CAM_UNDECIDABLE, "inline six, speed alone: undecidable");
    CHECK(verdict(e6, w, p, &st) == CM_CAM_UNDECIDED && st.odd_model < 1e-6,
          "inline six, cylinders alike, with pressures: no half orders to tell (%.2g)",
          st.odd_model);
    /* one cylinder weak, its pressures measured: either way */
    model_cycle(e6, 2, w, ws, p);
    shift_p(e6, p, q);
    CHECK(verdict(e6, w, p, &st) == CM_CAM_AS_READ && st.corr > 0.99,
          "inline six, cylinder 3 weak, with pressures: as read (%+.3f)", st.corr);
    CHECK(verdict(e6, ws, p, &st) == CM_CAM_SHIFTED && st.corr < -0.99,
          "inline six, cylinder 3 weak, begun a revolution late: shifted (%+.3f)", st.corr);
    CHECK(verdict(e6, ws, q, &st) == CM_CAM_AS_READ,
          "... and with the pressures begun as late: as read (%+.3f)", st.corr);
    free(w);
    free(ws);
    free(p);
    free(q);
}

int main(void)
{
    cm_engine e;
    check_load_engine("inline6-4s", &e);
    CHECK(e.nmissing == 0, "the bundled inline six has an even wheel (%d missing)", e.nmissing);
    CHECK(!cm_engine_interval_filled(&e, 57), "no interval filled on an even wheel");
    /* the 60-2 wheel: positions 58 and 59 missing, intervals 57, 58, 59 of each turn filled */
    e.nmissing = 2;
    e.missing[0] = 58;
    e.missing[1] = 59;
    int nf = 0;
    for (int k = 0; k < cm_engine_cycle_teeth(&e); k++)
        nf += cm_engine_interval_filled(&e, k);
    CHECK(nf == 6, "60-2 on a four-stroke: 6 intervals a cycle filled (%d)", nf);
    CHECK(cm_engine_interval_filled(&e, 57) && cm_engine_interval_filled(&e, 59) &&
              cm_engine_interval_filled(&e, 117) && !cm_engine_interval_filled(&e, 56) &&
              !cm_engine_interval_filled(&e, 60) && !cm_engine_interval_filled(&e, 0),
          "filled: 57-59 and 117-119, not 56, 60 or 0");
    CHECK(cm_engine_tooth_missing(&e, -1) && cm_engine_tooth_missing(&e, 118) &&
              !cm_engine_tooth_missing(&e, 120),
          "positions taken modulo Z");
    /* identification learns nothing from the filled intervals: spoiled rows there leave
     * J_E exact (the rows are exact elsewhere) */
    CHECK_NEAR(je_spoiled(&e, CM_EST_SLS), 3.1, 1e-9, "sls J_E with the filled rows spoiled");
    CHECK_NEAR(je_spoiled(&e, CM_EST_LSEF), 3.1, 1e-6, "lsef J_E with the filled rows spoiled");
    CHECK_NEAR(je_spoiled(&e, CM_EST_GE), 3.1, 1e-3, "ge J_E with the filled rows spoiled");
    /* the same rows on an even wheel are used: there the spoiled rows move J_E */
    e.nmissing = 0;
    double je = je_spoiled(&e, CM_EST_SLS);
    CHECK(fabs(je - 3.1) > 0.01, "sls J_E %.4f from the spoiled rows (not 3.1) on an even wheel",
          je);
    check_load_engine("inline6-4s", &e);
    cam_phase(&e);
    return check_summary("test_pickup");
}
