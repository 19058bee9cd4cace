/* cylrun.h — what each cylinder has done over a run, window after window, as the console's
 * cylinders view shows it: the last window's IMEP against the engine's mean, the spread of
 * IMEP over the last windows (COV), the state the decision gave it and how many windows
 * found it faulty since the start. Fed by the session with every window of the main run. */
#ifndef CM_CYLRUN_H
#define CM_CYLRUN_H

#include "analysis.h"

#define CM_COV_MAX 256    /* the most windows a COV is taken over */
#define CM_COV_WINDOWS 20 /* the session's: the COV of IMEP over the last 20 windows */

/* The state of one cylinder in one window, as the decision left it. */
enum {
    CM_STATE_NONE,     /* no decision (no reconstruction, a baseline of another statistic) */
    CM_STATE_HEALTHY,  /* above its limit, and less than half of it below its mean */
    CM_STATE_WARN,     /* z below -k / 2: on its way to the limit */
    CM_STATE_FAULT,    /* the faulty cylinder of the window */
    CM_STATE_UNJUDGED, /* not judged: no baseline of the engine's own, or one of the other
                        * statistic (CM_JUDGE_UNJUDGED) */
    CM_STATE_LEARNING  /* not judged: the baseline is being learned */
};

typedef struct cm_cylrun {
    int n;          /* cylinders */
    int nwin;       /* the COV is taken over the last nwin windows (2 .. CM_COV_MAX) */
    long windows;   /* windows fed since the start */
    long decided;   /* of them, windows judged: healthy or a fault */
    long unjudged;  /* not judged (CM_JUDGE_UNJUDGED: no baseline of this statistic) */
    long learning;  /* not judged while the baseline was learned */
    long none;      /* without a decision (no estimate) */
    int head, kept; /* the ring of the last IMEPs: next slot, slots filled */
    double ring[CM_COV_MAX][CM_MAX_CYL];
    /* after each window */
    double imep[CM_MAX_CYL]; /* the last window's IMEP [Pa] (NAN: none) */
    double mean;             /* the engine's mean IMEP of the last window [Pa] (NAN: none) */
    double rel[CM_MAX_CYL];  /* IMEP / mean - 1 [%] of the last window (NAN: none) */
    double cov[CM_MAX_CYL];  /* sample sd / mean of IMEP over the last nwin windows [%]
                              * (NAN: fewer than 2 windows with an IMEP) */
    int ncov[CM_MAX_CYL];    /* the windows it was taken over */
    int state[CM_MAX_CYL];   /* CM_STATE_* of the last window */
    long faulty[CM_MAX_CYL]; /* windows that found the cylinder faulty since the start */
    long first[CM_MAX_CYL];  /* the cycle of the first of them (-1: none) */
} cm_cylrun;

/* Start afresh: n cylinders, COV over the last nwin windows (clamped to 2 .. CM_COV_MAX). */
void cm_cylrun_init(cm_cylrun *c, int n, int nwin);
/* One window's result r of the main run, judged with threshold k. */
void cm_cylrun_feed(cm_cylrun *c, const cm_result *r, double k);
/* The state of cylinder i in a window's result r, threshold k: its fault, a warning (z
 * below -k / 2), not judged or learning (the window's judgement), healthy; none without a
 * decision. The one place a state is decided: the screen and the tables name it with
 * cm_state_name. */
int cm_cylrun_state(const cm_result *r, int i, double k);
/* The state's name as the screen writes it: "healthy", "warn", "FAULT", "not judged",
 * "learning", "no decision". Readable without colour. */
const char *cm_state_name(int state);

#endif
