/* results.h — per-cycle results (FORMATS.md §3) as CSV or JSON lines, written and flushed
 * row by row so that nothing already computed is lost if the run stops. */
#ifndef CM_RESULTS_H
#define CM_RESULTS_H

#include "../lib/analysis.h"



enum { CM_FMT_CSV, CM_FMT_JSON };

typedef struct cm_out cm_out;

/* Open FILE ("-" = standard output); NULL after reporting why. */
cm_out *cm_out_open(const char *path, int format);
/* 0, or -1 on a write error (reported). */
int cm_out_row(cm_out *o, const cm_result *r);
/* Flush and close; 0 or -1 on a write error (reported). */
int cm_out_close(cm_out *o);

#endif
