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

/* A test cell's profile (commission save, commission, --profile, the default profile): one
 * INI file, [profile] with engine, wheel, calibration, baseline and average. Paths in it are
 * relative to its own directory; an engine without a slash and without .ini is a name
 * (looked up as --engine looks it up). */
enum { CM_PROF_WHEEL, CM_PROF_CALIB, CM_PROF_BASE, CM_PROF_NFILES };
typedef struct cm_profile {
    char engine[4096];               /* a name, or a path resolved; "" when not given */
    char file[CM_PROF_NFILES][4096]; /* wheel, calibration, baseline resolved; "" none */
    int average;                     /* cycles per window; 0 when not given */
    long engine_line;                /* where engine = was given */
} cm_profile;
/* Read PATH: 0; -1 after "PATH:LINE: key: what is wrong" for a bad line, a key given twice,
 * an unknown key or section, a missing engine (exit status 78); -2 after "PATH:LINE: key:
 * FILE: why" when a file it names cannot be read (66). */
int cm_profile_load(const char *path, cm_profile *p);
/* Write p to PATH (its directory made when missing), paths in PATH's directory by their
 * name, others absolute. 0, or -1 after reporting. */
int cm_profile_save(const char *path, const cm_profile *p);
/* The default profile of an engine: $XDG_CONFIG_HOME/crankmon/ENGINE.profile (without
 * XDG_CONFIG_HOME, ~/.config/crankmon/...). 0, or -1 when there is no home. */
int cm_profile_default(const char *engine_name, char *buf, size_t n);

/* Make PATH's directory and those above it when missing; 0, or -1 after reporting. */
int cm_make_dir_of(const char *path);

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
