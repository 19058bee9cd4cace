/* test_fdi.c — the fault limit, written once (lib/fdi.c), against known answers; linked
 * with the maths library alone. */
#define CHECK_MATHS_ONLY
#include "check.h"
#include "lib/fdi.h"

int main(void)
{
    cm_engine e;
    memset(&e, 0, sizeof e);
    e.ncyl = 6;
    e.base.mu = 1.0;
    e.base.sigma = 0.003;
    cm_baseline b;
    cm_baseline_defaults(&e, &b);
    b.floor = 0.004;
    b.mu[5] = 1.02;
    b.windows = 10; /* as if learned: a baseline of the engine's own */
    /* s = sqrt(0.003^2 + 0.004^2) = 0.005: limit mu - 2 s */
    CHECK_NEAR(cm_fdi_spread(&b, 0), 0.005, 1e-15, "spread sqrt(sd^2 + floor^2)");
    CHECK_NEAR(cm_fdi_limit(&b, 2.0, 0), 0.99, 1e-15, "limit mu - k s, mu 1");
    CHECK_NEAR(cm_fdi_limit(&b, 2.0, 5), 1.01, 1e-15, "limit mu - k s, mu 1.02");
    /* the decision agrees with the limit: q just under it is faulty, just over it is not */
    double dp[6] = {1, 1, 1, 1, 1, 1.01 - 1e-6}, z[6];
    CHECK(cm_fdi_decide(&b, 2.0, dp, CM_STAT_DP, z) == 6,
          "cylinder 6 just under its limit: faulty");
    CHECK_NEAR(z[5], (1.01 - 1e-6 - 1.02) / 0.005, 1e-9, "z of cylinder 6");
    dp[5] = 1.01 + 1e-6;
    CHECK(cm_fdi_decide(&b, 2.0, dp, CM_STAT_DP, z) == 0,
          "cylinder 6 just over its limit: healthy");
    dp[5] = 1.02;
    dp[2] = 0.99 - 1e-6;
    CHECK(cm_fdi_decide(&b, 2.0, dp, CM_STAT_DP, z) == 3, "cylinder 3 just under 0.99: faulty");
    /* without a baseline (the engine file's figures: windows 0, not set by hand) nothing is
     * called healthy; a cylinder beyond the engine file's limits is still flagged */
    b.windows = 0;
    CHECK(!cm_baseline_judges(&b), "the engine file's figures are no baseline");
    CHECK(cm_fdi_decide(&b, 2.0, dp, CM_STAT_DP, z) == 3, "no baseline: beyond the limit, flagged");
    dp[2] = 0.99 + 1e-6;
    CHECK(cm_fdi_decide(&b, 2.0, dp, CM_STAT_DP, z) == CM_FDI_UNJUDGED,
          "no baseline: within the limits, not judged (never healthy)");
    b.given = 1;
    CHECK(cm_baseline_judges(&b), "a baseline set by hand judges");
    CHECK(cm_fdi_decide(&b, 2.0, dp, CM_STAT_DP, z) == 0,
          "set by hand: within the limits, healthy");
    /* a baseline learned on IMEP: windows of another statistic are not learned from, and
     * a decision on another statistic is refused (-1), never made against the wrong one */
    cm_baseline_defaults(&e, &b);
    cm_baseline_learn(&b, 2);
    double w1[6] = {1, 1, 1, 1, 1, 1.1}, w2[6] = {1, 1, 1, 1, 1, 0.9};
    CHECK(cm_baseline_feed(&b, w1, 1200, CM_STAT_IMEP) == 0, "first window learned");
    CHECK(cm_baseline_feed(&b, w2, 1200, CM_STAT_DP) == 0, "a dP window is not learned from");
    CHECK(cm_baseline_feed(&b, w1, 1200, CM_STAT_IMEP) == 1, "second IMEP window ends it");
    CHECK(b.stat == CM_STAT_IMEP && b.windows == 2, "learned on IMEP from 2 windows");
    CHECK_NEAR(b.mu[5], 1.1, 1e-12, "mu of cylinder 6 over its median");
    CHECK(cm_fdi_decide(&b, 2.0, w1, CM_STAT_DP, z) == -1,
          "a dP decision on an IMEP baseline: none");
    CHECK(isnan(z[0]), "no z without a decision");
    CHECK(cm_fdi_decide(&b, 2.0, w2, CM_STAT_IMEP, z) == 6, "an IMEP decision: cylinder 6");
    return check_summary("test_fdi");
}
