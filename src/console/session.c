/* session.c — the engine, the settings, and one pass over a recording. */
#include <limits.h>
#include <poll.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sysexits.h>

#include "console/session.h"
#include "console/storectl.h"
#include "io/diag.h"
#include "io/engine_ini.h"
#include "io/inputs.h"

int cm_session_init(cm_session *s, const char *engine_arg, const char *recpath)
{
    memset(s, 0, sizeof *s);
    cm_engine_path(engine_arg, s->engine_path, sizeof s->engine_path);
    if (cm_engine_load(s->engine_path, &s->engine))
        return -1;
    const char *b = strrchr(s->engine_path, '/');
    snprintf(s->engine_name, sizeof s->engine_name, "%s", b ? b + 1 : s->engine_path);
    size_t n = strlen(s->engine_name);
    if (n > 4 && strcmp(s->engine_name + n - 4, ".ini") == 0)
        s->engine_name[n - 4] = '\0';
    snprintf(s->recpath, sizeof s->recpath, "%s", recpath);
    cm_input_add_recording(recpath); /* no output may overwrite it */
    cm_settings_defaults(&s->engine, &s->settings);
    cm_baseline_defaults(&s->engine, &s->baseline);
    s->rate = 1.0;
    s->seek = LONG_MIN;
    return 0;
}

/* One line through fn, or to fallback (with prefix) when there is none. */
static void vemit(cm_say_fn fn, void *ctx, FILE *fallback, const char *prefix, const char *fmt,
                  va_list ap)
{
    char line[1024];
    vsnprintf(line, sizeof line, fmt, ap);
    if (fn)
        fn(ctx, line);
    else
        fprintf(fallback, "%s%s\n", prefix, line);
}

void cm_note(cm_session *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vemit(s->note, s->note_ctx, stderr, "crankmon: ", fmt, ap);
    va_end(ap);
}

static volatile sig_atomic_t g_stop;

void cm_session_stop(void)
{
    g_stop = 1;
}

int cm_session_load_wheel(cm_session *s, const char *path)
{
    double *err = malloc((size_t)cm_engine_cycle_teeth(&s->engine) * sizeof *err);
    if (!err) {
        cm_diag(path, 0, "out of memory");
        return -1;
    }
    if (cm_wheel_load(path, &s->engine, s->engine_name, err)) {
        free(err);
        return -1;
    }
    free(s->wheel);
    s->wheel = err;
    return 0;
}

int cm_session_prepare(cm_session *s, cm_analysis *an)
{
    if (cm_analysis_set(an, &s->settings))
        return -1;
    *cm_analysis_baseline(an) = s->baseline;
    cm_analysis_set_calibration(an, s->calib.m ? &s->calib : NULL);
    if (cm_analysis_set_wheel(an, s->wheel))
        return -1;
    if (s->learn_pending > 0) {
        cm_baseline_learn(cm_analysis_baseline(an), s->learn_pending);
        s->learn_pending = 0;
    }
    return 0;
}

int cm_session_after_window(cm_session *s, cm_analysis *an, const cm_result *r)
{
    cm_baseline *b = cm_analysis_baseline(an);
    if (cm_storectl_window(s, r))
        return -1;
    if (!r->baseline_done)
        return 0;
    s->baseline = *b;
    cm_note(s, "baseline learned from %ld windows at %.0f rpm", b->windows, b->rpm);
    if (s->baseline_save[0]) {
        int rc =
            cm_baseline_save(s->baseline_save, &s->engine, s->engine_name, b, s->settings.average);
        if (rc == 0) {
            cm_note(s, "baseline saved to %s", s->baseline_save);
            cm_storectl_saved(s, "baseline", s->baseline_save);
        }
        s->baseline_save[0] = '\0';
        return rc;
    }
    return 0;
}

void cm_say(cm_session *s, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vemit(s->say, s->say_ctx, stdout, "", fmt, ap);
    va_end(ap);
}

int cm_session_run(cm_session *s, cm_analysis **an, int n, cm_result_fn fn, void *ctx,
                   cm_rec_counts *counts)
{
    int st;
    memset(counts, 0, sizeof *counts);
    /* standard input without --follow is read to its end, blocking: a pipe ends when its
     * writer closes it */
    cm_rec *rec = cm_rec_open(s->recpath, &s->engine, s->follow, &st);
    if (!rec)
        return -st;
    int status = 0, checked = 0;
    long results = 0, before_seek = 0, last = 0; /* to say what an empty run was */
    const cm_cycle *cy;
    for (int i = 0; i < n; i++)
        cm_analysis_reset(an[i]);
    for (;;) {
        int rc = cm_rec_next(rec, &cy);
        const cm_meta *m = cm_rec_meta(rec);
        if (!checked && m->engine[0]) {
            checked = 1;
            if (strcmp(m->engine, s->engine_name) != 0)
                cm_diag(cm_rec_speed_path(rec), 0,
                        "recorded on engine '%s', analysed as '%s' (option --engine)", m->engine,
                        s->engine_name);
        }
        if (rc == CM_REC_END)
            break;
        if (rc < 0) {
            status = -rc;
            break;
        }
        if (rc == CM_REC_AGAIN) {
            /* following: wait for the writer, notice a truncated or replaced file */
            char msg[512];
            if (g_stop)
                break;
            if (cm_rec_check(rec, msg, sizeof msg))
                cm_diag(msg, 0, "(following)");
            struct pollfd pf = {cm_rec_fd(rec), POLLIN, 0};
            if (pf.fd >= 0) /* standard input, or inotify on the directory */
                poll(&pf, 1, 200);
            else
                poll(NULL, 0, 200);
            if (strcmp(s->recpath, "-") == 0 && (pf.revents & POLLHUP) && !(pf.revents & POLLIN))
                break;
            continue;
        }
        last = cy->cycle;
        if (cy->cycle < s->seek) {
            before_seek++;
            continue;
        }
        int stop = 0;
        for (int i = 0; i < n && !stop; i++) {
            cm_result r;
            if (!cm_analysis_cycle(an[i], cy->cycle, cy->omega, cy->has_p ? cy->p : NULL, cy->rpm,
                                   &r))
                continue;
            if (r.why && i == 0)
                cm_diag(cm_rec_speed_path(rec), cy->line, "cycle %ld: no identification: %s",
                        cy->cycle, r.why);
            if (!r.recon_ok && r.recon_why && i == 0)
                cm_diag(cm_rec_speed_path(rec), cy->line, "cycle %ld: no reconstruction: %s",
                        cy->cycle, r.recon_why);
            results += i == 0;
            stop = fn(ctx, i, &r, cy);
        }
        if (stop) {
            status = stop;
            break;
        }
    }
    *counts = *cm_rec_counts_get(rec);
    if (counts->skipped || counts->pressure_bad) {
        char late[96] = "";
        if (counts->pressure_late)
            snprintf(late, sizeof late, " (%ld waited for them %g s in vain)",
                     counts->pressure_late, CM_REC_PRESSURE_WAIT_S);
        cm_diag(cm_rec_speed_path(rec), 0,
                "%ld cycles analysed, %ld skipped as bad, %ld without pressures%s", counts->cycles,
                counts->skipped, counts->pressure_bad, late);
    }
    const char *sp = cm_rec_speed_path(rec);
    int pending = n > 0 ? cm_analysis_pending(an[0]) : 0;
    if (status == 0 && counts->cycles == 0) {
        cm_diag(sp, 0, "no whole cycle to analyse");
        status = EX_DATAERR;
    } else if (status == 0 && before_seek == counts->cycles) {
        cm_diag(sp, 0, "no cycle at or after cycle %ld (seek): the last is cycle %ld", s->seek,
                last);
        status = EX_DATAERR;
    } else if (pending > 0) {
        /* a window is analysed when it is full: say what was left over, never drop it mute */
        cm_diag(sp, 0, "%s%d cycles at the end, fewer than a window of %d (average): not analysed",
                results ? "" : "no result: ", pending, s->settings.average);
        if (status == 0 && results == 0)
            status = EX_DATAERR;
    }
    cm_rec_close(rec);
    cm_storectl_end(s); /* the recording's run */
    return status;
}
