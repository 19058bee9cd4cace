/* pickup_edges.c — the tooth edges the pickup source finds, for tests and make bench:
 *   pickup_edges ENGINE.ini SIGNAL [REF [CAM]]
 * prints cycle,tooth,t_s,filled for every edge of every cycle handed out, and on standard
 * error the edges, glitches, losses of sync, cycles skipped and the processor time per
 * second of signal. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "io/engine_ini.h"
#include "io/pickup.h"
#include "io/recording.h"

int main(int argc, char **argv)
{
    if (argc < 3 || argc > 5)
        return 64;
    cm_engine e;
    if (cm_engine_load(argv[1], &e))
        return 78;
    cm_pickup_opts o;
    cm_pickup_defaults(&o);
    o.path = argv[2];
    if (argc > 3)
        o.ref = atoi(argv[3]);
    if (argc > 4)
        o.cam = atoi(argv[4]);
    struct timespec t0, t1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
    int status;
    cm_pickup *p = cm_pickup_open(&o, &e, 0, &status);
    if (!p)
        return -status;
    int nt = cm_engine_cycle_teeth(&e);
    double *w = malloc((size_t)nt * sizeof *w);
    unsigned char *f = malloc((size_t)nt);
    long cyc, pos, n = 0;
    double tend = 0;
    while ((status = cm_pickup_next(p, &cyc, &pos, w, f)) == CM_REC_CYCLE) {
        const double *t = cm_pickup_edge_times(p);
        for (int k = 0; k < nt; k++)
            printf("%ld,%d,%.9f,%d\n", cyc, k, t[k], f[k]);
        tend = t[nt];
        n++;
    }
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
    double cpu = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    const cm_pickup_counts *k = cm_pickup_counts_get(p);
    fprintf(stderr,
            "cycles %ld edges %ld glitches %ld lost_filled %ld sync_lost %ld skipped %ld "
            "cpu_s %.3f signal_s %.3f\n",
            n, k->edges, k->glitches, k->filled, k->sync_lost, k->skipped, cpu, tend);
    cm_pickup_close(p);
    free(w);
    free(f);
    return status < 0 ? -status : 0;
}
