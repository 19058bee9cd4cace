/* fuzz_commands.c — the command parser on arbitrary lines. A '/' is dropped and a line with
 * "save", "store" or "events" is skipped: the fuzzer is not to write files where it runs
 * (the shell tests cover those commands). Commands that read a recording find none and fail, as
 * they should. */
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>

#include "console/commands.h"
#include "console/events.h"
#include "console/storectl.h"
#include "fuzz.h"
#include "io/diag.h"

static void quiet(void *ctx, const char *msg)
{
    (void)ctx;
    (void)msg;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static cm_session base;
    static int init;
    if (!init) {
        gsl_set_error_handler_off();
        const char *src = getenv("srcdir");
        char path[4096];
        snprintf(path, sizeof path, "%s/share/engines/ddc-6v92ta.ini", src ? src : ".");
        cm_diag_set_sink(quiet, NULL);
        if (cm_session_init(&base, path, "no-recording"))
            abort();
        base.say = quiet;
        base.note = quiet;
        /* the program's views (screen.c is not linked here): view NAME [CYLINDER] checked */
        static const char *const views[] = {"overview", "cylinders", "cylinder", NULL};
        base.views = views;
        init = 1;
    }
    static cm_session s;
    s = base;
    char line[8192];
    size_t n = 0;
    for (size_t i = 0; i <= size; i++) {
        if (i == size || data[i] == '\n' || n == sizeof line - 1) {
            line[n] = '\0';
            n = 0;
            if (strstr(line, "save") || strstr(line, "store") || strstr(line, "events"))
                continue; /* no files written, no database made */
            cm_settings before = s.settings;
            if (cm_cmd_exec(&s, line, "fuzz", 1) != 0 &&
                memcmp(&before, &s.settings, sizeof before) != 0)
                abort(); /* a failing command changed the settings */
            const char *why;
            if (cm_settings_check(&s.engine, &s.settings, &why))
                abort(); /* a command let bad settings through */
            if (s.view[0] && !(s.view_cyl >= 0 && s.view_cyl < s.engine.ncyl))
                abort(); /* view let a cylinder through that the engine has not */
            if (s.quit)
                break;
            continue;
        }
        if (data[i] == '/')
            continue;
        line[n++] = (char)data[i];
    }
    cm_storectl_close(&s); /* the files a command loaded, noted for a store */
    cm_events_free(&s, 0); /* the settings' events */
    return 0;
}
