/* fuzz_follow.c — the follow reader (cm_rec_open with follow) while its files change under
 * it. The input is a script of operations on speed.csv and pressure.csv: append, truncate,
 * replace by another file (rename), rewrite in place, delete; after each, the reader reads
 * what it can. Every cycle it hands out must be possible, and it must never hang.
 * Operation byte b: b % 8 = 0 append to speed, 1 append to pressure, 2 truncate speed to
 * 64 x the next byte, 3 replace speed, 4 rewrite speed in place, 5 delete speed, 6 replace
 * pressure, 7 truncate pressure; the data of 0, 1, 3, 4, 6 follow as a 2-byte length
 * (little-endian) and that many bytes. */
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fuzz.h"
#include "io/diag.h"
#include "io/engine_ini.h"
#include "io/recording.h"

static void put(const char *path, const uint8_t *d, size_t n, int flags)
{
    int fd = open(path, O_WRONLY | O_CREAT | flags, 0600);
    if (fd < 0)
        abort();
    if (n && write(fd, d, n) != (ssize_t)n)
        abort();
    close(fd);
}

static long g_cycles, g_with_p;

/* Read what there is now (until the reader waits twice in a row): at most 200 cycles,
 * each checked. */
static void drain(cm_rec *r, const cm_engine *e)
{
    const cm_cycle *c;
    int np = cm_engine_cycle_points(e);
    int again = 0;
    for (int i = 0; i < 200; i++) {
        int rc = cm_rec_next(r, &c);
        if (rc == CM_REC_AGAIN && !again++)
            continue; /* the reader looks at the files after a wait: let it */
        if (rc != CM_REC_CYCLE)
            return;
        again = 0;
        if (!(c->period_s > 0 && isfinite(c->rpm)))
            abort();
        for (int k = 0; k < c->nteeth; k++)
            if (!(c->omega[k] >= 1.0 && c->omega[k] <= 1e4))
                abort();
        g_cycles++;
        g_with_p += c->has_p != 0;
        if (c->has_p)
            for (int j = 0; j < np * e->ncyl; j++)
                if (!(c->p[j] >= -0.2e6 && c->p[j] <= 60e6))
                    abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cm_engine e;
    static char dir[64], sp[128], pp[128], tmp[128];
    static int init;
    if (!init) {
        fuzz_setup(&e);
        snprintf(dir, sizeof dir, "/tmp/cm-fuzz-follow-%d", (int)getpid());
        mkdir(dir, 0700);
        snprintf(sp, sizeof sp, "%s/speed.csv", dir);
        snprintf(pp, sizeof pp, "%s/pressure.csv", dir);
        snprintf(tmp, sizeof tmp, "%s/new.csv", dir);
        init = 1;
    }
    unlink(sp);
    unlink(pp);
    int st;
    cm_rec *r = cm_rec_open(dir, &e, 1, &st);
    if (!r)
        abort(); /* following, a directory without files is waited for */
    size_t i = 0;
    int ops = 0;
    while (i < size && ops++ < 64) {
        int op = data[i++] % 8;
        size_t n = 0;
        const uint8_t *d = NULL;
        if (op == 0 || op == 1 || op == 3 || op == 4 || op == 6) {
            if (i + 2 > size)
                break;
            n = (size_t)data[i] | (size_t)data[i + 1] << 8;
            i += 2;
            if (n > size - i)
                n = size - i;
            d = data + i;
            i += n;
        }
        switch (op) {
        case 0:
            put(sp, d, n, O_APPEND);
            break;
        case 1:
            put(pp, d, n, O_APPEND);
            break;
        case 2:
            if (i < size && truncate(sp, (off_t)data[i++] * 64) && 0)
                abort();
            break;
        case 3:
            put(tmp, d, n, O_TRUNC);
            rename(tmp, sp);
            break;
        case 4:
            put(sp, d, n, O_TRUNC);
            break;
        case 5:
            unlink(sp);
            break;
        case 6:
            put(tmp, d, n, O_TRUNC);
            rename(tmp, pp);
            break;
        default:
            if (truncate(pp, 0) && 0)
                abort();
            break;
        }
        drain(r, &e);
    }
    drain(r, &e);
    cm_rec_close(r);
    if (getenv("CM_FUZZ_VERBOSE"))
        fprintf(stderr, "%ld cycles handed out, %ld with pressures\n", g_cycles, g_with_p);
    g_cycles = g_with_p = 0;
    return 0;
}
