/* pickup.h — crankmon-sim's pickup waveform: what a magnetic pickup on the ring gear gives a
 * data-acquisition input. Each tooth is one period of -sin (a positive then a negative lobe,
 * the falling zero crossing at the tooth edge), its amplitude growing with the tooth's speed;
 * no signal where a tooth is missing; Gaussian noise and mains hum on top, clipped at full
 * scale. Optional channels: a once-per-revolution reference and a cam pulse once a cycle,
 * each a short pulse half a pitch before tooth 0. Glitches: every N teeth, in turn, a
 * narrow spike pair, a tooth lost, and a doubled tooth. */
#ifndef CM_SIM_PICKUP_H
#define CM_SIM_PICKUP_H

#include "lib/engine.h"

typedef struct cm_pu_opts {
    double rate;   /* samples per second */
    double amp;    /* tooth amplitude at w_ref [full scale] */
    double w_ref;  /* [rad/s] */
    double noise;  /* rms [full scale] */
    double hum;    /* mains hum amplitude [full scale] */
    double hum_hz; /* its frequency */
    long glitch;   /* a glitch every this many teeth; 0: none */
    int ref, cam;  /* write a reference channel, a cam channel */
} cm_pu_opts;

typedef struct cm_pu cm_pu;

/* Open PATH (.wav: 32-bit PCM, .flac: 24-bit, .raw: headerless S32_LE); samples start at edge
 * start_g. NULL after reporting. */
cm_pu *cm_pu_open(const char *path, const cm_engine *e, const cm_pu_opts *o, unsigned long seed,
                  long start_g);
/* Edge position g (every position of the wheel, missing or not, in order) at time t [s]:
 * writes the samples up to it. 0, or -1 on a write error. */
int cm_pu_edge(cm_pu *w, long g, double t);
/* Time of the first sample [s] (valid once edge start_g was given). */
double cm_pu_t0(const cm_pu *w);
long cm_pu_glitches(const cm_pu *w);
/* 0, or -1 on a write error (reported). */
int cm_pu_close(cm_pu *w);

#endif
