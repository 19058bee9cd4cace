/* commands.h — the command language of crankmon(1), COMMANDS. One parser serves the prompt, -c,
 * -x and `source`: a line is parsed once, here, wherever it came from. */
#ifndef CM_COMMANDS_H
#define CM_COMMANDS_H

#include "console/session.h"

/* Run one line. where/line name its origin for messages ("FILE:LINE: ..."; line 0 for -c
 * or the prompt). 0 on success (or an empty line), -1 after saying why on one line; a
 * failing command changes nothing. */
int cm_cmd_exec(cm_session *s, const char *text, const char *where, long line);
/* Run every line of a file, stopping at the first that fails (-1). */
int cm_cmd_file(cm_session *s, const char *path);
/* Command names, NULL-terminated (tab completion). */
const char *const *cm_cmd_names(void);
/* Words that may follow a command (tab completion), NULL-terminated, or NULL. */
const char *const *cm_cmd_args(const char *command);

/* The report of thesis tables 4.1-4.3 and 5.1 for the session's recording (report.c); with
 * path (not NULL), the tables and the run's traces as pictures in path (.pdf, .png, .svg:
 * console/plot.h). */
int cm_report(cm_session *s, const char *path, const char *where, long line);
/* Learn the drive-line calibration and template from the session's recording (which must
 * have pressures), and from the nx recordings xrec (with pressures, at other loads) the
 * combustion model's law of the premixed share; apply it to the session and write it to
 * path (calibrate.c). */
#define CM_CAL_MAX_RUNS 16 /* other runs a calibration reads, at most */
int cm_calibrate(cm_session *s, const char *path, int nx, char **xrec, const char *where,
                 long line);
/* wheel learn FILE REC...: the tooth wheel's errors from recordings with pressures at two or
 * more operating points; saved to FILE and applied. 0, or -1 after reporting. */
int cm_wheel_learn_cmd(cm_session *s, const char *path, int npts, char **recs, const char *where,
                       long line);

/* The same two as jobs not yet started (cm_session_start_job, or stepped by another job):
 * calibrate on recording rec; with xopt a premixed share's law that cannot be learned from
 * xrec is said and left out, not an error; NULL after reporting. */
cm_job *cm_calibrate_job(cm_session *s, const char *rec, const char *path, int nx, char **xrec,
                         int xopt, const char *where, long line);
cm_job *cm_wheel_learn_job(cm_session *s, const char *path, int npts, char **recs,
                           const char *where, long line);
/* commission [PROFILE REC1 REC2... | save PROFILE] (commission.c). */
int cm_commission_cmd(cm_session *s, int argc, char **argv, const char *where, long line);

#endif
