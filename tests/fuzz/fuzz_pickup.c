/* fuzz_pickup.c — the pickup signal's follow reader on arbitrary bytes: a WAV header as a
 * recorder writes it (or not), then samples, read as a file that grows. The input is cut
 * into up to 4 pieces at 0xfe 0xfe pairs, appended one after the other, the reader reading
 * what it can after each; with the first byte odd, --pickup-rate 96000 is given (raw
 * samples when it is no WAV). Every cycle handed out must be possible, and it must never
 * hang. */
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fuzz.h"
#include "io/diag.h"
#include "io/engine_ini.h"
#include "io/pickup.h"
#include "io/recording.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cm_engine e;
    static char path[64];
    static int init;
    if (!init) {
        fuzz_setup(&e);
        snprintf(path, sizeof path, "/tmp/cm-fuzz-pickup-%d.wav", (int)getpid());
        init = 1;
    }
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0)
        abort();
    cm_pickup_opts o;
    cm_pickup_defaults(&o);
    o.path = path;
    if (size && data[0] & 1) {
        o.rate = 96000;
        o.channels = 2;
    }
    int st, nt = cm_engine_cycle_teeth(&e);
    cm_pickup *p = cm_pickup_open(&o, &e, 1, &st);
    double *w = malloc((size_t)nt * sizeof *w);
    unsigned char *f = malloc((size_t)nt);
    if (!w || !f)
        abort();
    size_t at = 0;
    for (int piece = 0; piece < 4 && at < size; piece++) {
        size_t end = at;
        while (end + 1 < size && !(data[end] == 0xfe && data[end + 1] == 0xfe))
            end++;
        if (end + 1 >= size)
            end = size;
        if (write(fd, data + at, end - at) != (ssize_t)(end - at))
            abort();
        at = end + 2;
        for (int i = 0; p && i < 1000; i++) {
            long cyc, pos;
            int rc = cm_pickup_next(p, &cyc, &pos, w, f);
            if (rc != CM_REC_CYCLE)
                break;
            for (int k = 0; k < nt; k++)
                if (!(w[k] >= 1.0 && w[k] <= 1e4) || f[k] > 1)
                    abort(); /* the reader let an impossible speed through */
        }
    }
    close(fd);
    cm_pickup_close(p);
    free(w);
    free(f);
    unlink(path);
    return 0;
}
