/* fuzz.h — each fuzz target defines LLVMFuzzerTestOneInput; built with clang's libFuzzer it
 * is a fuzzer (make fuzz), built without it the main() below replays the files named on the
 * command line (the seed corpus and every finding kept) as a regression test. */
#ifndef CM_FUZZ_H
#define CM_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <gsl/gsl_errno.h>

#include "io/diag.h"
#include "io/engine_ini.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static inline void fuzz_quiet(void *ctx, const char *msg)
{
    (void)ctx;
    (void)msg;
}

/* What the readers' targets start with: GSL's handler off, messages quiet, and the bundled
 * 6V-92TA engine ($srcdir/share/engines) in *e. */
static inline void fuzz_setup(cm_engine *e)
{
    gsl_set_error_handler_off();
    const char *src = getenv("srcdir");
    char path[4096];
    snprintf(path, sizeof path, "%s/share/engines/ddc-6v92ta.ini", src ? src : ".");
    if (cm_engine_load(path, e))
        abort();
    cm_diag_set_sink(fuzz_quiet, NULL);
}

#ifndef CM_LIBFUZZER
int main(int argc, char **argv)
{
    int n = 0;
    for (int i = 1; i < argc; i++) {
        FILE *fp = fopen(argv[i], "rb");
        if (!fp) {
            perror(argv[i]);
            return 1;
        }
        static uint8_t buf[1 << 20];
        size_t len = fread(buf, 1, sizeof buf, fp);
        fclose(fp);
        LLVMFuzzerTestOneInput(buf, len);
        n++;
    }
    printf("%s: %d passed, 0 failed\n", argv[0], n);
    return 0;
}
#endif

#endif
