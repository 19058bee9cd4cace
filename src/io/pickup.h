/* pickup.h — a sampled pickup signal as the speed source: a magnetic or Hall pickup on the
 * ring gear, read from any file libsndfile reads (WAV, FLAC, ...) or as raw samples on
 * standard input. Channel 1 is the tooth signal; a once-per-revolution reference and a cam
 * (once-per-cycle) signal may be on other channels.
 *
 * Tooth edges: the falling crossing of the midline between a tooth's positive and negative
 * peaks, with a hysteresis that follows the signal's amplitude (30 % of the last peaks), the
 * crossing placed by a straight line fitted to the samples around it, and pulses narrower
 * than a third of the last ones rejected as glitches. Numbering: from the wheel's gap
 * (engine file, pattern or missing_teeth) or from the reference channel. Every interval is
 * checked against the one before: an extra edge, or more than one tooth lost, after sync is
 * reported with its sample position, the cycle skipped and counted, and the wheel re-synced
 * at the next gap or reference; one lost tooth (an interval of the next two pitches) is
 * reported and filled in. Missing and lost teeth are filled in by interpolation and their
 * intervals marked in the cycle's own filled[] (the analysis does not learn from them).
 * Out come the cycles of recording.h. */
#ifndef CM_PICKUP_H
#define CM_PICKUP_H

#include <stddef.h>

#include "../lib/engine.h"

enum { CM_PK_S16_LE, CM_PK_S24_3LE, CM_PK_S32_LE, CM_PK_FLOAT_LE };

typedef struct cm_pickup_opts {
    const char *path; /* the signal ("-": standard input); NULL: no pickup source */
    const char *with; /* the recording whose speed it replaces (its pressures), or NULL */
    double rate;      /* samples per second per channel; 0: from the file's header */
    int format;       /* raw samples (with rate): CM_PK_* */
    int channels;     /* raw samples: channels per frame */
    int ref;          /* channel of the once-per-revolution reference; 0: none; -1: 2 on a
                       * wheel without a gap when the signal has 2 channels */
    int cam;          /* channel of the cam (once per cycle, four-stroke); 0: none */
} cm_pickup_opts;

void cm_pickup_defaults(cm_pickup_opts *o);
/* "S16_LE", "S24_3LE", "S32_LE", "FLOAT_LE" -> CM_PK_*, or -1. */
int cm_pickup_format_parse(const char *name);

/* The program's pickup options (--pickup ...): the recording reader takes its speed from
 * the pickup when asked to open the signal itself or the recording given with it (other
 * recordings, as wheel learn's, are read as they are). */
void cm_pickup_configure(const cm_pickup_opts *o);
const cm_pickup_opts *cm_pickup_configured(void); /* NULL when none */

typedef struct cm_pickup cm_pickup;

typedef struct cm_pickup_counts {
    long edges;     /* tooth edges found */
    long glitches;  /* pulses rejected as glitches */
    long filled;    /* single lost teeth after sync, filled in and marked (each reported) */
    long sync_lost; /* extra edges, or more than one tooth lost, after sync (each reported) */
    long skipped;   /* cycles skipped: sync lost in them */
    long clipped;   /* samples at full scale */
} cm_pickup_counts;

/* Status values are those of recording.h (CM_REC_*). NULL with *status < 0 after reporting.
 * follow: a file (not standard input) is read as it grows: a WAV whose header says no size
 * yet (0 or 0xFFFFFFFF, as a recorder writes it until it closes the file), or raw samples
 * with o->rate; a file not there yet is waited for. cm_pickup_next then says CM_REC_AGAIN
 * while no whole cycle has come, and CM_REC_END once a WAV's header states its size and all
 * of it is read (raw samples: never). */
cm_pickup *cm_pickup_open(const cm_pickup_opts *o, const cm_engine *e, int follow, int *status);
/* Following: 1 when the file was replaced (another inode) or truncated below what was read:
 * it is to be read again from its start (cm_pickup_close, cm_pickup_open). */
int cm_pickup_changed(const cm_pickup *p);
/* Next whole cycle: omega [cycle teeth] tooth speeds [rad/s], filled [cycle teeth] 1 for
 * an interval filled in (to or from a missing or a lost tooth); *cycle its number (counted in
 * cycles of time from the first), *pos the sample index of its tooth 0. CM_REC_CYCLE, CM_REC_END or
 * < 0. */
int cm_pickup_next(cm_pickup *p, long *cycle, long *pos, double *omega, unsigned char *filled);
/* The edge times of the last cycle handed out, teeth 0 .. n [s from the first sample]. */
const double *cm_pickup_edge_times(const cm_pickup *p);
const cm_pickup_counts *cm_pickup_counts_get(const cm_pickup *p);
const char *cm_pickup_path(const cm_pickup *p);
double cm_pickup_rate(const cm_pickup *p);
void cm_pickup_close(cm_pickup *p);

#endif
