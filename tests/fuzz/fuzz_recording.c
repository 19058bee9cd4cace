/* fuzz_recording.c — the recording reader on arbitrary bytes. The input is split at the
 * first 0xff byte: speed.csv before it, pressure.csv after it (when there is one). */
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "fuzz.h"
#include "io/diag.h"
#include "io/engine_ini.h"
#include "io/recording.h"

static void put(const char *path, const uint8_t *d, size_t n)
{
    FILE *fp = fopen(path, "wb");
    if (!fp)
        abort();
    fwrite(d, 1, n, fp);
    fclose(fp);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cm_engine e;
    static char dir[64];
    static int init;
    if (!init) {
        fuzz_setup(&e);
        snprintf(dir, sizeof dir, "/tmp/cm-fuzz-rec-%d", (int)getpid());
        mkdir(dir, 0700);
        init = 1;
    }
    char sp[128], pp[128];
    snprintf(sp, sizeof sp, "%s/speed.csv", dir);
    snprintf(pp, sizeof pp, "%s/pressure.csv", dir);
    const uint8_t *cut = memchr(data, 0xff, size);
    size_t ns = cut ? (size_t)(cut - data) : size;
    put(sp, data, ns);
    if (cut)
        put(pp, cut + 1, size - ns - 1);
    else
        unlink(pp);
    int st;
    cm_rec *r = cm_rec_open(dir, &e, 0, &st);
    if (r) {
        const cm_cycle *c;
        long n = 0;
        while (cm_rec_next(r, &c) == CM_REC_CYCLE) {
            for (int k = 0; k < c->nteeth; k++)
                if (!(c->omega[k] >= 1.0 && c->omega[k] <= 1e4))
                    abort(); /* the reader let an impossible speed through */
            n++;
        }
        cm_rec_close(r);
    }
    return 0;
}
