/* camframe.h — the cycles of a four-stroke pickup without a cam channel, framed in the
 * revolution the combustion pattern says (lib/camphase.h; crankmon(1), CAM PHASE).
 *
 * The reader begins a cycle at the first tooth 0 it finds, which is as likely the second
 * revolution's as the first's. The framer holds the first cycles (up to 16) back, takes the
 * camphase evidence from them, and decides: as read, or 360 degrees later, when each cycle
 * handed out is the second turn of one cycle read and the first of the next (with the
 * next's number, pressures and marks: it is that cycle, begun a revolution later). It says
 * what it chose and on what evidence, or that the speed cannot tell; it keeps looking while
 * undecided, and keeps checking once decided (said when the speed disagrees). */
#ifndef CM_CAMFRAME_H
#define CM_CAMFRAME_H

#include "recording.h"

typedef struct cm_camframe cm_camframe;

/* A source of cycles as read: cm_rec_next's contract. */
typedef int (*cm_cycle_source)(void *ctx, const cm_cycle **cy);

/* For engine e; path names the signal in messages. NULL out of memory (said). */
cm_camframe *cm_camframe_alloc(const cm_engine *e, const char *path);
void cm_camframe_free(cm_camframe *f);
/* The next framed cycle, as cm_rec_next. */
int cm_camframe_next(cm_camframe *f, cm_cycle_source src, void *ctx, const cm_cycle **cy);
/* The verdict so far (CM_CAM_*, lib/camphase.h), and whether the cycles are shifted. */
int cm_camframe_verdict(const cm_camframe *f, int *shifted);

#endif
