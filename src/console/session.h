/* session.h — what the console and the batch mode share: the engine, the recording, the
 * settings a technician changes with commands, and where command output goes. */
#ifndef CM_SESSION_H
#define CM_SESSION_H

#include "io/recording.h"
#include "io/results.h"
#include "io/statefile.h"
#include "lib/analysis.h"

typedef void (*cm_say_fn)(void *ctx, const char *line);

typedef struct cm_session {
    cm_engine engine;
    char engine_path[4096];
    char engine_name[4096];
    char recpath[4096];
    cm_settings settings;     /* applied to the analysis from the next cycle */
    cm_baseline baseline;     /* of the fault decision */
    long learn_pending;       /* baseline learn N: windows still to start learning from */
    char baseline_save[4096]; /* baseline save FILE, waiting for the learning to end */
    cm_calib calib;           /* drive-line calibration (m = 0: none) */
    double *wheel;            /* tooth-wheel errors (a cycle's intervals), or NULL */
    char export_results[4096], export_pressure[4096];
    int quit;       /* a quit command was given */
    int reported;   /* a report was printed */
    int calibrated; /* a calibration was learned */
    int source_depth;
    cm_say_fn say; /* one line of command output (no newline) */
    void *say_ctx;
    cm_say_fn note; /* one line of news (batch: standard error) */
    void *note_ctx;
    /* the replay: set by commands, acted on by the console (or the batch run) */
    double rate;                       /* 1 = real time, 0 = as fast as possible */
    int follow;                        /* keep reading as the files grow */
    long seek;                         /* start at this cycle (LONG_MIN: from the start) */
    int seek_req, open_req, pause_req; /* pause_req: 1 pause, 2 resume */
    long step_req;
    int console; /* commands run at the console */
    struct cm_storectl *store; /* the results store (console/storectl.h), or NULL */
} cm_session;

/* Load the engine (reports errors; -1 on failure) and take default settings. */
int cm_session_init(cm_session *s, const char *engine_arg, const char *recpath);
/* Read a wheel file (wheel load, --wheel) and apply it from the next cycle; the old one
 * stays on failure. 0, or -1 after reporting. */
int cm_session_load_wheel(cm_session *s, const char *path);
/* printf-like output through s->say. */
void cm_say(cm_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* News that is not a command's answer (baseline learned, ...). */
void cm_note(cm_session *s, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Give an analysis the session's settings, baseline and calibration (and start a pending
 * baseline learning in it); 0 or -1. */
int cm_session_prepare(cm_session *s, cm_analysis *an);
/* After each window of the session's main analysis: take a finished baseline back, and
 * save it where 'baseline save' asked. 0 or -1 (save failed). */
int cm_session_after_window(cm_session *s, cm_analysis *an, const cm_result *r);

/* Called with each window's result by cm_session_run; nonzero stops the run. */
typedef int (*cm_result_fn)(void *ctx, int which, const cm_result *r, const cm_cycle *last);

/* Read the session's recording through n analyses (from s->seek; following the files when
 * s->follow, until a stop is asked by cm_session_stop) (each with its own settings) and hand
 * every result to fn. Returns 0 or an exit status (sysexits.h); *counts gets the reader's
 * counts. */
int cm_session_run(cm_session *s, cm_analysis **an, int n, cm_result_fn fn, void *ctx,
                   cm_rec_counts *counts);
/* Ask a following cm_session_run to end (from a signal handler: it only sets a flag). */
void cm_session_stop(void);

#endif
