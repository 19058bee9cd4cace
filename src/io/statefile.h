/* statefile.h — what a technician learns and carries to other runs: the healthy baseline of
 * the fault decision (baseline save/load, --baseline) and the drive-line calibration with
 * its template (calibrate save/load, --calibration), the tooth wheel's errors (wheel
 * learn/load, --wheel). INI files, read with libinih through cm_ini_parse; a key given twice
 * and a line too long are refused; errors are "FILE:LINE: key: what is wrong". Written
 * to a temporary file, fsynced and renamed. */
#ifndef CM_STATEFILE_H
#define CM_STATEFILE_H

#include "lib/fdi.h"
#include "lib/recon.h"
#include "lib/wheel.h"

/* 0, or -1 after reporting. engine_name is written and checked against. */
int cm_baseline_save(const char *path, const cm_engine *e, const char *engine_name,
                     const cm_baseline *b, int average);
/* *average gets the cycles per window the baseline was learned with: a baseline holds only
 * for windows of that length (the caller checks it against its settings). */
int cm_baseline_load(const char *path, const cm_engine *e, const char *engine_name, int *average,
                     cm_baseline *b);
int cm_calib_save(const char *path, const char *engine_name, const cm_calib *c, const cm_tpl *t);
int cm_calib_load(const char *path, const cm_engine *e, const char *engine_name, cm_calib *c,
                  cm_tpl *t);

/* The tooth wheel's interval errors (wheel learn/load, --wheel): err has a cycle's tooth
 * intervals (cm_engine_cycle_teeth), the file one wheel's. */
int cm_wheel_save(const char *path, const char *engine_name, const cm_engine *e, const double *err,
                  const cm_wheel_fit *fit, int points);
/* mode_hz (may be NULL) gets the crank mode the wheel's points showed, 0 when none. */
int cm_wheel_load(const char *path, const cm_engine *e, const char *engine_name, double *err,
                  double *mode_hz);

/* Open a temporary file beside PATH for writing; on commit flush, fsync and rename it to
 * PATH, so that a crash leaves the old file or the new, never half of one. A PATH that is
 * not a regular file (a device, a pipe) is written in place. Every write error, and the
 * final fclose's, fails the commit (0, or -1 after reporting). */
typedef struct cm_atomic {
    char path[4096], dest[4096], tmp[4200];
    FILE *fp;
} cm_atomic;
int cm_atomic_open(cm_atomic *a, const char *path);
int cm_atomic_commit(cm_atomic *a);
void cm_atomic_abort(cm_atomic *a);

#endif
