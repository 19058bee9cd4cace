/* mkrec.c — a test tool: writes a recording whose speed is exactly the forward model
 * of the given pressures, as the flywheel reads it (known truth for the batch tests). Pressures are
 * smooth peaked pulses, the same every cycle; speed in ticks (at --clock), period_s or omega_rad_s.
 *   mkrec DIR ENGINE.ini CYCLES FORM CLOCK_HZ [RPM] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <gsl/gsl_errno.h>

#include "io/engine_ini.h"
#include "lib/deriv.h"
#include "lib/model.h"

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: mkrec DIR ENGINE.ini CYCLES ticks|period|omega CLOCK_HZ [RPM]\n");
        return 64;
    }
    gsl_set_error_handler_off();
    cm_engine e;
    if (cm_engine_load(argv[2], &e))
        return 78;
    int ncyc = atoi(argv[3]);
    const char *form = argv[4];
    double clock = atof(argv[5]), rpm = argc > 6 ? atof(argv[6]) : 1200;
    int nt = cm_engine_cycle_teeth(&e), np = cm_engine_cycle_points(&e);
    double *p = malloc((size_t)np * (size_t)e.ncyl * sizeof *p);
    double *tq = malloc((size_t)np * sizeof *tq), *w = malloc((size_t)nt * sizeof *w);
    double div = e.strokes == 4 ? 4 : 2;
    for (int i = 0; i < e.ncyl; i++)
        for (int j = 0; j < np; j++) {
            double s = sin((j * e.pstep - e.phase[i] - e.tpl.peak) / div);
            p[(size_t)i * np + j] = e.tpl.pmax / (e.tpl.w * e.tpl.w * s * s + 1) - e.tpl.p0;
        }
    cm_gas_torque_table(&e, p, (size_t)np, tq);
    cm_fwd *f = cm_fwd_alloc(&e);
    cm_fwd_params prm = cm_fwd_params_nominal(&e);
    cm_fwd_result r;
    if (cm_fwd_set_torque_table(f, tq, (size_t)np) ||
        cm_fwd_periodic(f, &prm, rpm * M_PI / 30, w, &r)) {
        fprintf(stderr, "mkrec: forward model failed\n");
        return 1;
    }
    /* a flexible crank in the engine file: the speed as its flywheel reads it, to the
     * highest order the one-spring model holds for (below 0.85 of the mode) */
    if (cm_flywheel_teeth(&e, e.crank_mode_hz, rpm * M_PI / 30, w)) {
        fprintf(stderr, "mkrec: no drive line for %g Hz at %g rpm\n", e.crank_mode_hz, rpm);
        return 1;
    }
    mkdir(argv[1], 0755);
    char path[4096];
    snprintf(path, sizeof path, "%s/speed.csv", argv[1]);
    FILE *fp = fopen(path, "w");
    const char *ename = strrchr(argv[2], '/') ? strrchr(argv[2], '/') + 1 : argv[2];
    fprintf(fp, "# engine: %.*s\n", (int)(strlen(ename) - 4), ename);
    if (strcmp(form, "ticks") == 0)
        fprintf(fp, "# clock_hz: %.0f\n", clock);
    fprintf(fp, "# rpm: %g\n# load_Nm: %.1f\n", rpm, -r.tl);
    fprintf(fp, strcmp(form, "omega") == 0    ? "cycle,theta_deg,omega_rad_s\n"
                : strcmp(form, "period") == 0 ? "cycle,tooth,period_s\n"
                                              : "cycle,tooth,ticks\n");
    double pitch = 2 * M_PI / e.teeth, carry = 0;
    for (int c = 0; c < ncyc; c++)
        for (int k = 0; k < nt; k++) {
            double dt = pitch / w[k];
            if (strcmp(form, "ticks") == 0) {
                /* a free-running counter: the quantisation error carries over */
                double t = dt * clock + carry;
                double n = floor(t);
                carry = t - n;
                fprintf(fp, "%d,%d,%.0f\n", c, k, n);
            } else if (strcmp(form, "period") == 0) {
                fprintf(fp, "%d,%d,%.12e\n", c, k, dt);
            } else {
                fprintf(fp, "%d,%.6f,%.12f\n", c, (e.tooth0 + k * pitch) * 180 / M_PI, w[k]);
            }
        }
    fclose(fp);
    snprintf(path, sizeof path, "%s/pressure.csv", argv[1]);
    fp = fopen(path, "w");
    fprintf(fp, "cycle,theta_deg");
    for (int i = 0; i < e.ncyl; i++)
        fprintf(fp, ",p%d_MPa", i + 1);
    fputc('\n', fp);
    for (int c = 0; c < ncyc; c++)
        for (int j = 0; j < np; j++) {
            fprintf(fp, "%d,%.1f", c, j * e.pstep * 180 / M_PI);
            for (int i = 0; i < e.ncyl; i++)
                fprintf(fp, ",%.6f", p[(size_t)i * np + j] / 1e6);
            fputc('\n', fp);
        }
    fclose(fp);
    cm_fwd_free(f);
    free(p);
    free(tq);
    free(w);
    return 0;
}
