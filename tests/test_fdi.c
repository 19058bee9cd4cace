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
    /* s = sqrt(0.003^2 + 0.004^2) = 0.005: limit mu - 2 s */
    CHECK_NEAR(cm_fdi_spread(&b, 0), 0.005, 1e-15, "spread sqrt(sd^2 + floor^2)");
    CHECK_NEAR(cm_fdi_limit(&b, 2.0, 0), 0.99, 1e-15, "limit mu - k s, mu 1");
    CHECK_NEAR(cm_fdi_limit(&b, 2.0, 5), 1.01, 1e-15, "limit mu - k s, mu 1.02");
    /* the decision agrees with the limit: q just under it is faulty, just over it is not */
    double dp[6] = {1, 1, 1, 1, 1, 1.01 - 1e-6}, z[6];
    CHECK(cm_fdi_decide(&b, 2.0, dp, z) == 6, "cylinder 6 just under its limit: faulty");
    CHECK_NEAR(z[5], (1.01 - 1e-6 - 1.02) / 0.005, 1e-9, "z of cylinder 6");
    dp[5] = 1.01 + 1e-6;
    CHECK(cm_fdi_decide(&b, 2.0, dp, z) == 0, "cylinder 6 just over its limit: healthy");
    dp[5] = 1.02;
    dp[2] = 0.99 - 1e-6;
    CHECK(cm_fdi_decide(&b, 2.0, dp, z) == 3, "cylinder 3 just under 0.99: faulty");
    return check_summary("test_fdi");
}
