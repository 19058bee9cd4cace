/* cylrun.c — each cylinder over a run: IMEP against the engine's mean, its COV over the last
 * windows, its state and its faulty windows (cylrun.h). */
#include <math.h>
#include <string.h>

#include "cylrun.h"

void cm_cylrun_init(cm_cylrun *c, int n, int nwin)
{
    memset(c, 0, sizeof *c);
    c->n = n < 0 ? 0 : n > CM_MAX_CYL ? CM_MAX_CYL : n;
    c->nwin = nwin < 2 ? 2 : nwin > CM_COV_MAX ? CM_COV_MAX : nwin;
    c->mean = NAN;
    for (int i = 0; i < CM_MAX_CYL; i++) {
        c->imep[i] = c->rel[i] = c->cov[i] = NAN;
        c->state[i] = CM_STATE_NONE;
        c->first[i] = -1;
    }
}

int cm_cylrun_state(const cm_result *r, int i, double k)
{
    if (r->fault == i + 1)
        return CM_STATE_FAULT;
    if (!r->recon_ok || r->judgement == CM_JUDGE_NONE)
        return CM_STATE_NONE;
    if (isfinite(r->z[i]) && r->z[i] < -0.5 * k)
        return CM_STATE_WARN;
    if (r->judgement == CM_JUDGE_LEARNING)
        return CM_STATE_LEARNING;
    if (r->judgement == CM_JUDGE_UNJUDGED)
        return CM_STATE_UNJUDGED;
    return CM_STATE_HEALTHY;
}

const char *cm_state_name(int state)
{
    switch (state) {
    case CM_STATE_HEALTHY:
        return "healthy";
    case CM_STATE_WARN:
        return "warn";
    case CM_STATE_FAULT:
        return "FAULT";
    case CM_STATE_UNJUDGED:
        return "not judged";
    case CM_STATE_LEARNING:
        return "learning";
    default:
        return "no decision";
    }
}

void cm_cylrun_feed(cm_cylrun *c, const cm_result *r, double k)
{
    const double *imep = r->imep;
    c->windows++;
    if (r->recon_ok && (r->judgement == CM_JUDGE_HEALTHY || r->judgement == CM_JUDGE_FAULT))
        c->decided++;
    else if (r->recon_ok && r->judgement == CM_JUDGE_UNJUDGED)
        c->unjudged++;
    else if (r->recon_ok && r->judgement == CM_JUDGE_LEARNING)
        c->learning++;
    else
        c->none++;
    double sum = 0;
    int have = 0;
    for (int i = 0; i < c->n; i++) {
        c->imep[i] = imep[i];
        c->ring[c->head][i] = imep[i];
        if (isfinite(imep[i])) {
            sum += imep[i];
            have++;
        }
        c->state[i] = cm_cylrun_state(r, i, k);
        if (c->state[i] == CM_STATE_FAULT && c->faulty[i]++ == 0)
            c->first[i] = r->cycle;
    }
    c->head = (c->head + 1) % c->nwin;
    if (c->kept < c->nwin)
        c->kept++;
    c->mean = have == c->n && c->n > 0 ? sum / c->n : NAN;
    for (int i = 0; i < c->n; i++) {
        c->rel[i] = isfinite(c->mean) && c->mean != 0 ? (imep[i] / c->mean - 1) * 100 : NAN;
        double s1 = 0, s2 = 0;
        int m = 0;
        for (int w = 0; w < c->kept; w++)
            if (isfinite(c->ring[w][i])) {
                s1 += c->ring[w][i];
                m++;
            }
        c->ncov[i] = m;
        c->cov[i] = NAN;
        if (m < 2 || s1 == 0)
            continue;
        double mu = s1 / m;
        for (int w = 0; w < c->kept; w++)
            if (isfinite(c->ring[w][i]))
                s2 += (c->ring[w][i] - mu) * (c->ring[w][i] - mu);
        c->cov[i] = sqrt(s2 / (m - 1)) / fabs(mu) * 100;
    }
}
