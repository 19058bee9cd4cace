/* fuzz_engine.c — the engine-file reader on arbitrary bytes: it accepts only engines whose
 * derived quantities make sense. */
#include <math.h>
#include <stdlib.h>
#include <unistd.h>

#include "fuzz.h"
#include "io/diag.h"
#include "io/engine_ini.h"
#include "lib/engine.h"

static void quiet(void *ctx, const char *msg)
{
    (void)ctx;
    (void)msg;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char path[64];
    if (!path[0]) {
        snprintf(path, sizeof path, "/tmp/cm-fuzz-engine-%d.ini", (int)getpid());
        cm_diag_set_sink(quiet, NULL);
    }
    FILE *fp = fopen(path, "wb");
    if (!fp)
        abort();
    fwrite(data, 1, size, fp);
    fclose(fp);
    cm_engine e;
    if (cm_engine_load(path, &e) == 0) {
        if (e.ncyl < 1 || e.ncyl > CM_MAX_CYL || (e.strokes != 2 && e.strokes != 4) ||
            !(e.l > e.r) || cm_engine_cycle_points(&e) < 8 || !(cm_engine_min_inertia(&e) > 0))
            abort();
    }
    unlink(path);
    return 0;
}
