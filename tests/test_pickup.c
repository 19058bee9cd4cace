/* test_pickup.c — a missing-tooth wheel in the library: the engine file's pattern, the
 * intervals flagged as filled in, and identification taking no rows from them. */
#include "check.h"
#include "lib/engine.h"
#include "lib/ident.h"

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
    return check_summary("test_pickup");
}
