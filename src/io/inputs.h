/* inputs.h — the files this run reads, so that no output is one of them: crankmon -o
 * R/speed.csv R, or export pressure R/pressure.csv, would otherwise truncate the recording
 * (or replace measured pressures with reconstructed ones) before a row was read. Files are
 * the same when their device and inode are, whatever the names (links, ../, symlinks). */
#ifndef CM_INPUTS_H
#define CM_INPUTS_H

/* Note PATH as an input (nothing when it does not exist). */
void cm_input_add(const char *path);
/* Note PATH as a state file (baseline, calibration, wheel) read whole and closed when it
 * was loaded: one written by a temporary file and a rename may replace it, since nothing
 * reads it any more. A file noted both ways is an input like any other. */
void cm_input_add_whole(const char *path);
/* Note a recording's files: DIR/speed.csv and DIR/pressure.csv. */
void cm_input_add_recording(const char *dir);
/* 0 when PATH may be written; -1, after "PATH: is an input of this run (INPUT): not
 * written", when it is one of the inputs, or "PATH: is already an output of this run
 * (OUTPUT): not written twice" when an output open now. Called before an output is
 * opened. */
int cm_output_check(const char *path);
/* The same for an output written to a temporary file and renamed over PATH: a state file
 * read whole at load may be replaced; the others are refused as by cm_output_check. */
int cm_output_check_replace(const char *path);

/* Note PATH as an output open from now on (results, the events file, a file being written
 * by a rename), until cm_output_drop: no other output of the run may be it, by any name,
 * while it is open (two writers of one file, or a rename over the results, lose one of
 * them). Standard output, devices and pipes may be shared. */
void cm_output_hold(const char *path);
void cm_output_drop(const char *path);

#endif
