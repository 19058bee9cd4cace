/* bench_ingest.c — how fast the recording reader ingests: every cycle of RECORDING read and
 * handed out, nothing analysed. Prints MB/s of CSV (speed.csv + pressure.csv).
 *   bench_ingest ENGINE.ini RECORDING */
#include <stdio.h>
#include <sys/stat.h>
#include <time.h>

#include "io/engine_ini.h"
#include "io/recording.h"

int main(int argc, char **argv)
{
    if (argc != 3)
        return 64;
    cm_engine e;
    if (cm_engine_load(argv[1], &e))
        return 78;
    char p[4096];
    struct stat st;
    double bytes = 0;
    snprintf(p, sizeof p, "%s/speed.csv", argv[2]);
    if (stat(p, &st) == 0)
        bytes += (double)st.st_size;
    snprintf(p, sizeof p, "%s/pressure.csv", argv[2]);
    if (stat(p, &st) == 0)
        bytes += (double)st.st_size;
    struct timespec t0, t1;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
    int status;
    cm_rec *r = cm_rec_open(argv[2], &e, 0, &status);
    if (!r)
        return -status;
    const cm_cycle *c;
    long n = 0, np = 0;
    while (cm_rec_next(r, &c) == CM_REC_CYCLE) {
        n++;
        np += c->has_p;
    }
    cm_rec_close(r);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
    double s = (double)(t1.tv_sec - t0.tv_sec) + (t1.tv_nsec - t0.tv_nsec) * 1e-9;
    printf("ingest: %ld cycles (%ld with pressures), %.1f MB in %.3f s CPU: %.0f MB/s\n", n, np,
           bytes / 1e6, s, bytes / 1e6 / s);
    return 0;
}
