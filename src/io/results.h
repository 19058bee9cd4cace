/* results.h — per-cycle results (crankmon-files(5)) as CSV or JSON lines, written and flushed
 * row by row so that nothing already computed is lost if the run stops. */
#ifndef CM_RESULTS_H
#define CM_RESULTS_H

#include <stdio.h>

#include "../lib/analysis.h"

enum { CM_FMT_CSV, CM_FMT_JSON };

typedef struct cm_out cm_out;

/* Open FILE ("-" = standard output); NULL after reporting why. */
cm_out *cm_out_open(const char *path, int format, const cm_engine *e);
/* 0, or -1 on a write error (reported). */
int cm_out_row(cm_out *o, const cm_result *r);
/* Flush and close; 0 or -1 on a write error (reported). */
int cm_out_close(cm_out *o);

/* Pressures in the recording's pressure.csv format (crankmon-files(5)), so that reconstructed
 * ones can be read back and compared with measured ones by the same reader. */
void cm_pressure_header(FILE *fp, const cm_engine *e, const char *engine_name);
/* p: ncyl * np gauge [Pa], cylinder-major. Returns -1 on a write error. */
int cm_pressure_rows(FILE *fp, const cm_engine *e, long cycle, const double *p);

#endif
