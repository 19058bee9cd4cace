/* test_calib.c — the drive-line calibration's least squares (lib/calib.c) against known
 * answers: synthetic harmonics whose torque from speed is a known complex gain per order
 * times the pressures' torque. It links the maths library alone (no I/O library): the
 * build's proof that lib/ stands without io/ (with tests/layers.sh). */
#define CHECK_MATHS_ONLY
#include "check.h"
#include "lib/calib.h"

#define M 14

/* the drive line: gain 1 - 0.004 h, phase 0.15 h deg */
static void gain(int h, double *re, double *im)
{
    double g = 1 - 0.004 * h, ph = 0.15 * h * M_PI / 180;
    *re = g * cos(ph);
    *im = g * sin(ph);
}

/* one window: pressures' torque P_h of amplitude amp[h] at a phase of its own, the torque
 * from speed S = G P (plus a disturbance d orthogonal over the windows, if given) */
static void window(cm_calib_learn *L, const double *amp, int w, double d)
{
    double sre[CM_CAL_MAXH + 1], sim[CM_CAL_MAXH + 1], pre[CM_CAL_MAXH + 1], pim[CM_CAL_MAXH + 1];
    for (int h = 1; h <= M; h++) {
        double gr, gi, a = amp[h] * (1 + 0.3 * w), phi = 0.7 * h + 1.1 * w;
        gain(h, &gr, &gi);
        pre[h] = a * cos(phi);
        pim[h] = a * sin(phi);
        sre[h] = gr * pre[h] - gi * pim[h];
        sim[h] = gr * pim[h] + gi * pre[h];
        /* +d i P in one window, -d i P scaled to cancel in the next: the sum of S conj(P)
         * gets nothing of it */
        double s = (w % 2 ? -1 : 1) * d / ((1 + 0.3 * w) * (1 + 0.3 * w));
        sre[h] -= s * pim[h];
        sim[h] += s * pre[h];
    }
    cm_calib_learn_harmonics(L, M, sre, sim, pre, pim);
    L->nw++;
}

int main(void)
{
    cm_engine e;
    memset(&e, 0, sizeof e);
    e.ncyl = 6;
    e.strokes = 2;
    e.pstep = M_PI / 180;
    e.r = 0.0635;
    e.ap = M_PI * 0.1232 * 0.1232 / 4;
    cm_calib_learn L;
    cm_calib cal;
    int nmeas;
    const char *why;

    /* every order carries torque: each gain recovered exactly */
    double amp[M + 1];
    for (int h = 1; h <= M; h++)
        amp[h] = 400.0 / h;
    CHECK(cm_calib_learn_init(&L, &e) == 0, "sums allocated");
    for (int w = 0; w < 4; w++)
        window(&L, amp, w, 0.0);
    CHECK(cm_calib_gains(&L, &cal, &nmeas, &why) == 0, "gains learned");
    CHECK(cal.m == M && nmeas == M, "all %d orders measured (got m %d, %d measured)", M, cal.m,
          nmeas);
    for (int h = 1; h <= M; h++) {
        double gr, gi;
        gain(h, &gr, &gi);
        CHECK_NEAR(cal.re[h], gr, 1e-12, "Re G_h, every order carried");
        CHECK_NEAR(cal.im[h], gi, 1e-12, "Im G_h, every order carried");
    }
    CHECK(cal.windows == 4, "windows %ld, want 4", cal.windows);
    cm_calib_learn_free(&L);

    /* a disturbance that cancels over the windows leaves the least squares exact */
    cm_calib_learn_init(&L, &e);
    for (int w = 0; w < 2; w++)
        window(&L, amp, w, 0.2);
    CHECK(cm_calib_gains(&L, &cal, &nmeas, &why) == 0, "gains with a disturbance");
    for (int h = 1; h <= M; h++) {
        double gr, gi;
        gain(h, &gr, &gi);
        CHECK_NEAR(hypot(cal.re[h] - gr, cal.im[h] - gi), 0, 1e-12,
                   "|G_h - gain|, disturbance orthogonal over the windows");
    }
    cm_calib_learn_free(&L);

    /* torque at orders 3, 6, 9, 12 only, and at order 7 just above 3 % and order 8 just
     * below of the largest: the measured take their gain, the others interpolate between
     * the measured neighbours (linear in h), and keep the end values outside them */
    double sparse[M + 1] = {0};
    sparse[3] = 1000;
    sparse[6] = 600;
    sparse[9] = 300;
    sparse[12] = 200;
    sparse[7] = 1000 * 0.031;
    sparse[8] = 1000 * 0.029;
    cm_calib_learn_init(&L, &e);
    for (int w = 0; w < 3; w++)
        window(&L, sparse, w, 0.0);
    CHECK(cm_calib_gains(&L, &cal, &nmeas, &why) == 0, "sparse gains learned");
    CHECK(nmeas == 5, "measured orders 3, 6, 7, 9, 12: got %d", nmeas);
    double g[M + 1][2];
    for (int h = 1; h <= M; h++)
        gain(h, &g[h][0], &g[h][1]);
    static const int meas[] = {3, 6, 7, 9, 12};
    for (int i = 0; i < 5; i++) {
        CHECK_NEAR(cal.re[meas[i]], g[meas[i]][0], 1e-12, "Re G of a measured order");
        CHECK_NEAR(cal.im[meas[i]], g[meas[i]][1], 1e-12, "Im G of a measured order");
    }
    for (int h = 1; h <= 2; h++)
        CHECK_NEAR(cal.re[h], g[3][0], 1e-12, "below the first measured: its gain");
    for (int h = 4; h <= 5; h++) {
        double f = (h - 3) / 3.0;
        CHECK_NEAR(cal.re[h], (1 - f) * g[3][0] + f * g[6][0], 1e-12, "Re G interpolated 3..6");
        CHECK_NEAR(cal.im[h], (1 - f) * g[3][1] + f * g[6][1], 1e-12, "Im G interpolated 3..6");
    }
    CHECK_NEAR(cal.re[8], 0.5 * (g[7][0] + g[9][0]), 1e-12, "order 8 (2.9 %) interpolated 7..9");
    for (int h = 10; h <= 11; h++) {
        double f = (h - 9) / 3.0;
        CHECK_NEAR(cal.im[h], (1 - f) * g[9][1] + f * g[12][1], 1e-12, "Im G interpolated 9..12");
    }
    for (int h = 13; h <= M; h++)
        CHECK_NEAR(cal.im[h], g[12][1], 1e-12, "above the last measured: its gain");
    cm_calib_learn_free(&L);

    /* no torque, no window: refused, with the reason */
    double none[M + 1] = {0};
    cm_calib_learn_init(&L, &e);
    CHECK(cm_calib_gains(&L, &cal, &nmeas, &why) == -1 && why && strstr(why, "no window"),
          "no window refused: %s", why ? why : "(accepted)");
    window(&L, none, 0, 0.0);
    CHECK(cm_calib_gains(&L, &cal, &nmeas, &why) == -1 && why && strstr(why, "no torque"),
          "no torque refused: %s", why ? why : "(accepted)");

    /* the mean pressure and the IMEP gain of the sums */
    L.nw = 4;
    for (int j = 0; j < 360 * 6; j++)
        L.psum[j] = 4.0 * j;
    double *mean = malloc(360 * 6 * sizeof *mean);
    cm_calib_mean_pressure(&L, mean);
    CHECK_NEAR(mean[1234], 1234.0, 1e-12, "mean pressure over 4 windows [Pa]");
    CHECK(cm_calib_imep_gain(&L) == 0, "no IMEP summed: no gain");
    L.imep_meas = 4 * 6 * 0.795e6;
    L.imep_tpl = 4 * 6 * 0.664e6;
    CHECK_NEAR(cm_calib_imep_gain(&L), 0.795 / 0.664, 1e-12, "IMEP gain: measured over template");
    free(mean);
    cm_calib_learn_free(&L);
    return check_summary("test_calib");
}
