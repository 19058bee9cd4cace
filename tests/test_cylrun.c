/* test_cylrun.c — each cylinder over a run (lib/cylrun.c) against hand-computed answers:
 * the COV of IMEP over the last windows, the IMEP against the engine's mean, the states and
 * the faulty windows; linked with the maths library alone. */
#define CHECK_MATHS_ONLY
#include "check.h"
#include "lib/cylrun.h"

/* A window's result as the analysis gives it: imep [Pa], fault, judgement, z. */
static void feed(cm_cylrun *c, const double *imep, int fault, int judgement, const double *z)
{
    cm_result r;
    memset(&r, 0, sizeof r);
    r.recon_ok = judgement != CM_JUDGE_NONE;
    r.cycle = 10 * (c->windows + 1) - 1; /* windows of 10 cycles: the last one's number */
    r.fault = fault;
    r.judgement = judgement;
    for (int i = 0; i < 6; i++) {
        r.imep[i] = imep[i];
        r.z[i] = z ? z[i] : NAN;
    }
    cm_cylrun_feed(c, &r, 2.0);
}

int main(void)
{
    cm_cylrun c;
    cm_cylrun_init(&c, 6, 3);
    double z0[6] = {0, 0, 0, 0, 0, 0};
    /* the window that falls out of the ring of 3: 5 MPa would make any COV huge */
    double w0[6] = {5e6, 0.8e6, 1e6, 1e6, 1e6, 1e6};
    feed(&c, w0, 0, CM_JUDGE_HEALTHY, z0);
    CHECK(isnan(c.cov[0]), "one window: no COV yet (%g)", c.cov[0]);
    CHECK(c.ncov[0] == 1, "one window kept (%d)", c.ncov[0]);
    /* cylinder 1: 1.0, 1.1, 0.9 MPa: mean 1.0, sample sd 0.1, COV 10 % by hand */
    double w1[6] = {1.0e6, 0.8e6, 1e6, 1e6, 1e6, 1e6};
    double w2[6] = {1.1e6, 0.8e6, 1e6, 1e6, 1e6, 1e6};
    double w3[6] = {0.9e6, 0.8e6, 1e6, 1e6, 1e6, 0.94e6};
    double z3[6] = {0, -4.1, 0, -1.5, -0.9, 0};
    feed(&c, w1, 2, CM_JUDGE_FAULT, z0);
    feed(&c, w2, 2, CM_JUDGE_FAULT, z0);
    feed(&c, w3, 2, CM_JUDGE_FAULT, z3);
    CHECK_NEAR(c.cov[0], 10.0, 1e-9, "COV of 1.0, 1.1, 0.9 MPa over the last 3 windows [%]");
    CHECK(c.ncov[0] == 3, "COV over 3 windows (%d)", c.ncov[0]);
    CHECK_NEAR(c.cov[1], 0.0, 1e-9, "COV of a steady cylinder [%]");
    /* cylinder 6: 1, 1, 0.94 MPa: mean 0.98, deviations 0.02, 0.02, -0.04: sample sd
     * sqrt(0.0024 / 2) = 0.034641, COV 3.5348 % */
    CHECK_NEAR(c.cov[5], sqrt(0.0024 / 2) / 0.98 * 100, 1e-9, "COV of 1, 1, 0.94 MPa [%]");
    CHECK_NEAR(c.cov[5], 3.5348, 1e-4, "the same, by hand [%]");
    /* the last window's mean: (0.9 + 0.8 + 1 + 1 + 1 + 0.94) / 6 = 0.94 MPa */
    CHECK_NEAR(c.mean, 0.94e6, 1e-6, "the engine's mean IMEP of the last window [Pa]");
    CHECK_NEAR(c.rel[1], (0.8 / 0.94 - 1) * 100, 1e-9, "cylinder 2 against the mean [%]");
    CHECK_NEAR(c.rel[1], -14.8936, 1e-4, "the same, by hand [%]");
    CHECK_NEAR(c.rel[2], 6.3830, 1e-4, "cylinder 3 above the mean [%]");
    /* states: the fault; z -1.5 below -k/2 = -1: warn; z -0.9: healthy */
    CHECK(c.state[1] == CM_STATE_FAULT, "the window's fault is FAULT");
    CHECK(c.state[3] == CM_STATE_WARN, "z -1.5 against k 2 is warn");
    CHECK(c.state[4] == CM_STATE_HEALTHY, "z -0.9 against k 2 is healthy");
    CHECK(strcmp(cm_state_name(c.state[1]), "FAULT") == 0, "FAULT by name");
    CHECK(strcmp(cm_state_name(c.state[3]), "warn") == 0, "warn by name");
    CHECK(strcmp(cm_state_name(c.state[4]), "healthy") == 0, "healthy by name");
    /* cylinder 2 was the fault of 3 windows of 4; the others of none */
    CHECK(c.faulty[1] == 3, "cylinder 2 faulty in 3 windows (%ld)", c.faulty[1]);
    CHECK(c.faulty[0] == 0 && c.faulty[5] == 0, "the others in none");
    CHECK(c.windows == 4 && c.decided == 4, "4 windows, 4 decided");
    /* a window without a decision or an IMEP: counted, no state, no COV from it */
    double wn[6] = {NAN, NAN, NAN, NAN, NAN, NAN};
    feed(&c, wn, -1, CM_JUDGE_NONE, NULL);
    CHECK(c.state[1] == CM_STATE_NONE, "no decision: no state");
    CHECK(strcmp(cm_state_name(CM_STATE_NONE), "no decision") == 0, "no decision by name");
    CHECK(c.faulty[1] == 3, "a window without a decision is no fault (%ld)", c.faulty[1]);
    CHECK(c.windows == 5 && c.decided == 4, "5 windows, 4 decided");
    CHECK(isnan(c.mean) && isnan(c.rel[0]), "no IMEP: no mean, no relative IMEP");
    /* the ring holds 1.1, 0.9 and the empty window: the COV of 1.1 and 0.9 MPa, sample sd
     * 0.141421 over mean 1.0 */
    CHECK(c.ncov[0] == 2, "the empty window is not in the COV (%d)", c.ncov[0]);
    CHECK_NEAR(c.cov[0], sqrt(0.02) * 100, 1e-9, "COV of 1.1, 0.9 MPa [%]");
    /* no baseline: the window is not judged, its cylinders neither healthy nor faulty; one
     * beyond the engine file's limits is still the fault, one half-way to it a warning */
    double zu[6] = {0, 0, -1.5, 0, 0, 0};
    feed(&c, w1, 0, CM_JUDGE_UNJUDGED, zu);
    CHECK(c.state[0] == CM_STATE_UNJUDGED, "no baseline: not judged (%d)", c.state[0]);
    CHECK(strcmp(cm_state_name(c.state[0]), "not judged") == 0, "not judged by name");
    CHECK(c.state[2] == CM_STATE_WARN, "no baseline, z -1.5: still a warning");
    CHECK(c.decided == 4, "a window not judged is not decided (%ld)", c.decided);
    feed(&c, w1, 4, CM_JUDGE_FAULT, zu);
    CHECK(c.state[3] == CM_STATE_FAULT, "a fault without a baseline is a fault");
    CHECK(c.faulty[3] == 1, "and counted (%ld)", c.faulty[3]);
    feed(&c, w1, -1, CM_JUDGE_LEARNING, z0);
    CHECK(c.state[0] == CM_STATE_LEARNING, "learning the baseline");
    CHECK(strcmp(cm_state_name(c.state[0]), "learning") == 0, "learning by name");
    /* the run's counts, as the fault summary says them: 8 windows, 5 decided (4 against a
     * baseline, 1 beyond the engine file's limits), 1 not judged, 1 learning, 1 without an
     * estimate; cylinder 2 first faulty in the 2nd window (cycle 19), 4 in the 7th (69) */
    CHECK(c.windows == 8 && c.decided == 5 && c.unjudged == 1 && c.learning == 1 && c.none == 1,
          "8 windows: 5 decided, 1 not judged, 1 learning, 1 none (%ld: %ld %ld %ld %ld)",
          c.windows, c.decided, c.unjudged, c.learning, c.none);
    CHECK(c.first[1] == 19, "cylinder 2 first faulty at cycle 19 (%ld)", c.first[1]);
    CHECK(c.first[3] == 69, "cylinder 4 first faulty at cycle 69 (%ld)", c.first[3]);
    CHECK(c.first[0] == -1 && c.faulty[0] == 0, "cylinder 1 never faulty (%ld)", c.first[0]);
    return check_summary("test_cylrun");
}
