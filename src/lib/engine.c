/* engine.c — quantities derived from the engine description. */
#include <math.h>

#include "engine.h"
#include "geometry.h"

const char cm_oom[] = "out of memory";

double cm_engine_cycle_angle(const cm_engine *e)
{
    return M_PI * e->strokes;
}

int cm_engine_cycle_teeth(const cm_engine *e)
{
    return e->teeth * e->strokes / 2;
}

int cm_engine_tooth_missing(const cm_engine *e, int k)
{
    int z = ((k % e->teeth) + e->teeth) % e->teeth;
    for (int i = 0; i < e->nmissing; i++)
        if (e->missing[i] == z)
            return 1;
    return 0;
}

int cm_engine_interval_filled(const cm_engine *e, int k)
{
    return e->nmissing && (cm_engine_tooth_missing(e, k) || cm_engine_tooth_missing(e, k + 1));
}

int cm_engine_cycle_points(const cm_engine *e)
{
    return (int)lround(cm_engine_cycle_angle(e) / e->pstep);
}

double cm_engine_swept_volume(const cm_engine *e)
{
    return e->ap * 2.0 * e->r;
}

double cm_engine_min_inertia(const cm_engine *e)
{
    double jmin = INFINITY;
    for (int k = 0; k < 1440; k++) {
        double J;
        cm_inertia_at(e, e->je, 2.0 * M_PI * k / 1440.0, &J, NULL);
        if (J < jmin)
            jmin = J;
    }
    return jmin;
}
