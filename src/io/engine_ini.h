/* engine_ini.h — the engine file of crankmon-engine(5) (INI, read with libinih).
 * Every key is required and range-checked; errors are "FILE:LINE: key: what is wrong". */
#ifndef CM_ENGINE_INI_H
#define CM_ENGINE_INI_H

#include "../lib/engine.h"

/* Read and validate; 0 on success, -1 after reporting each error (exit status 78). */
int cm_engine_load(const char *path, cm_engine *e);
/* Reciprocal condition number of the reconstruction's template matrix (recon.h) for the
 * engine file's template and the default analysis band; NAN out of memory. */
double cm_engine_template_rcond(const cm_engine *e);
/* An engine whose template matrix is worse conditioned than this is refused at load: its
 * cylinders cannot be told apart from the speed's harmonics. */
#define CM_ENGINE_MIN_RCOND 0.1
/* Resolve --engine NAME|FILE: a name with no '/' and no ".ini" is looked up as
 * DATADIR/engines/NAME.ini, where DATADIR is $CRANKMON_DATADIR or the installed pkgdatadir.
 * Writes the path into buf. */
const char *cm_engine_path(const char *name_or_file, char *buf, size_t n);
/* The data directory (see above). */
const char *cm_datadir(void);

#endif
