/* fuzz_state.c — the state-file readers (baseline, calibration, wheel, profile) on arbitrary
 * bytes. The first byte picks the reader (0xf0 and above the profile, else mod 3), the rest
 * is the file. What a reader accepts must
 * be a state the analysis can use: every value finite and in its documented range. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fuzz.h"
#include "io/diag.h"
#include "io/engine_ini.h"
#include "io/statefile.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cm_engine e;
    static char path[64];
    static double *err;
    static int init;
    if (!init) {
        fuzz_setup(&e);
        snprintf(path, sizeof path, "/tmp/cm-fuzz-state-%d.ini", (int)getpid());
        err = malloc((size_t)cm_engine_cycle_teeth(&e) * sizeof *err);
        if (!err)
            abort();
        init = 1;
    }
    if (size < 1)
        return 0;
    FILE *fp = fopen(path, "wb");
    if (!fp)
        abort();
    fwrite(data + 1, 1, size - 1, fp);
    fclose(fp);
    const char *name = "ddc-6v92ta";
    if (data[0] >= 0xf0) {
        static cm_profile p;
        if (cm_profile_load(path, &p) == 0 && (!p.engine[0] || p.average < 0 || p.average > 100000))
            abort();
        unlink(path);
        return 0;
    }
    switch (data[0] % 3) {
    case 0: {
        cm_baseline b;
        int avg;
        if (cm_baseline_load(path, &e, name, &avg, &b) == 0) {
            if (avg < 1 || avg > 100000 || b.windows < 1 || b.n != e.ncyl ||
                !(b.floor >= 0 && b.floor <= 1))
                abort();
            for (int i = 0; i < e.ncyl; i++)
                if (!(b.mu[i] > 0 && b.mu[i] < 10) || !(b.sd[i] >= 0 && b.sd[i] < 10))
                    abort();
        }
        break;
    }
    case 1: {
        cm_calib c;
        cm_tpl t = {e.tpl.w, e.tpl.pmax, e.tpl.p0, e.tpl.peak, 0, 0, CM_MODEL_THESIS};
        if (cm_calib_load(path, &e, name, &c, &t) == 0) {
            if (c.m < 1 || c.m > CM_CAL_MAXH || !(t.w > 0 && t.w <= 100) || !(t.pmax > 0) ||
                !(t.p0 >= 0 && t.p0 < t.pmax) || !(fabs(t.peak) <= M_PI / 2))
                abort();
            for (int h = 1; h <= c.m; h++) {
                double g = c.re[h] * c.re[h] + c.im[h] * c.im[h];
                if (!(g > 1e-6 && g <= 1e6))
                    abort();
            }
        }
        break;
    }
    default:
        if (cm_wheel_load(path, &e, name, err, NULL) == 0)
            for (int k = 0; k < cm_engine_cycle_teeth(&e); k++)
                if (!(fabs(err[k]) <= 0.1))
                    abort();
        break;
    }
    unlink(path);
    return 0;
}
