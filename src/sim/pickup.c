/* pickup.c — crankmon-sim's pickup waveform (pickup.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <sndfile.h>

#include "sim/pickup.h"

#define BLOCK 4096

struct cm_pu {
    const cm_engine *e;
    cm_pu_opts o;
    char path[4096];
    SNDFILE *sf;
    int nch;
    gsl_rng *rng;
    long start_g;
    double T[4], t0; /* the last four edges */
    long nT;
    long long n; /* next sample */
    double *buf;
    int nbuf;
    long nglitch;
    int bad;
};

cm_pu *cm_pu_open(const char *path, const cm_engine *e, const cm_pu_opts *o, unsigned long seed,
                  long start_g)
{
    size_t len = strlen(path);
    SF_INFO info;
    memset(&info, 0, sizeof info);
    if (len > 4 && strcmp(path + len - 4, ".wav") == 0)
        info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_32;
    else if (len > 5 && strcmp(path + len - 5, ".flac") == 0)
        info.format = SF_FORMAT_FLAC | SF_FORMAT_PCM_24;
    else if (len > 4 && strcmp(path + len - 4, ".raw") == 0)
        info.format = SF_FORMAT_RAW | SF_FORMAT_PCM_32 | SF_ENDIAN_LITTLE;
    else {
        fprintf(stderr, "crankmon-sim: --pickup-out %s: the name must end in .wav, .flac or .raw\n",
                path);
        return NULL;
    }
    cm_pu *w = calloc(1, sizeof *w);
    if (!w)
        return NULL;
    w->e = e;
    w->o = *o;
    snprintf(w->path, sizeof w->path, "%s", path);
    w->nch = 1 + (o->ref != 0) + (o->cam != 0);
    info.channels = w->nch;
    info.samplerate = (int)o->rate;
    w->sf = sf_open(path, SFM_WRITE, &info);
    w->buf = malloc((size_t)BLOCK * (size_t)w->nch * sizeof *w->buf);
    w->rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!w->sf || !w->buf || !w->rng) {
        fprintf(stderr, "crankmon-sim: %s: %s\n", path, sf_strerror(w->sf));
        if (w->sf)
            sf_close(w->sf);
        free(w->buf);
        if (w->rng)
            gsl_rng_free(w->rng);
        free(w);
        return NULL;
    }
    gsl_rng_set(w->rng, seed);
    w->start_g = start_g < 1 ? 1 : start_g;
    return w;
}

static int flush(cm_pu *w)
{
    if (w->nbuf && sf_writef_double(w->sf, w->buf, w->nbuf) != w->nbuf)
        w->bad = 1;
    w->nbuf = 0;
    return w->bad ? -1 : 0;
}

/* The tooth signal at tooth phase phi (edge g - 1 .. g), without noise. */
static double tooth(const cm_pu *w, double phi, long g, int glitch)
{
    long k = lround(phi); /* the nearest tooth */
    if (cm_engine_tooth_missing(w->e, (int)(k % w->e->teeth)))
        return 0;
    double f = phi - floor(phi), base = -sin(2 * M_PI * phi);
    /* a glitch at tooth g - 1: its kind in turn */
    if (glitch >= 0 && k == g - 1) {
        if (glitch == 1)
            return 0; /* the tooth lost */
    }
    if (glitch >= 0 && floor(phi) == (double)(g - 1) && f >= 0.25 && f <= 0.75) {
        if (glitch == 0) /* a narrow spike pair */
            return -cos(10 * M_PI * (f - 0.25));
        if (glitch == 2) /* a doubled tooth */
            return -cos(6 * M_PI * (f - 0.25));
    }
    return base;
}

static double pulse(double phi, long period)
{
    double r = fmod(phi, (double)period);
    if (r < 0)
        r += (double)period;
    return r >= period - 0.45 && r <= period - 0.2 ? 0.8 : 0.0;
}

/* The samples of the segment from edge k to edge k + 1 (times T[1], T[2]; T[0] and T[3] the
 * edges either side): the tooth phase is the cubic Hermite through the edges with the
 * speeds there, so that phase, speed and amplitude run smoothly through each edge. */
static int segment(cm_pu *w, long k, const double *T)
{
    double h = T[2] - T[1];
    double m0 = 2 * h / (T[2] - T[0]), m1 = 2 * h / (T[3] - T[1]); /* teeth per segment */
    double rate_ref = w->o.w_ref / (2 * M_PI / w->e->teeth);
    long g = k + 1;
    int glitch = -1;
    long rel = g - w->start_g;
    if (w->o.glitch > 0 && rel > 0 && rel % w->o.glitch == 0 &&
        !cm_engine_tooth_missing(w->e, (int)((g - 1) % w->e->teeth)) &&
        !cm_engine_tooth_missing(w->e, (int)(g % w->e->teeth)))
        glitch = (int)(w->nglitch++ % 3);
    int nt = cm_engine_cycle_teeth(w->e);
    for (;;) {
        double ts = w->t0 + (double)w->n / w->o.rate;
        if (ts >= T[2])
            break;
        double u = (ts - T[1]) / h, u2 = u * u, u3 = u2 * u;
        double phi = (double)k + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) + (u3 - u2) * m1;
        double dphi = ((3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) + (3 * u2 - 2 * u) * m1) / h;
        double amp = w->o.amp * dphi / rate_ref;
        double x = amp * tooth(w, phi, g, glitch);
        x += w->o.noise * gsl_ran_gaussian(w->rng, 1.0) +
             w->o.hum * sin(2 * M_PI * w->o.hum_hz * ts);
        double *f = w->buf + (size_t)w->nbuf * (size_t)w->nch;
        f[0] = x > 1 ? 1 : x < -1 ? -1 : x;
        int c = 1;
        if (w->o.ref)
            f[c++] = pulse(phi, w->e->teeth) + 0.01 * gsl_ran_gaussian(w->rng, 1.0);
        if (w->o.cam)
            f[c++] = pulse(phi, nt) + 0.01 * gsl_ran_gaussian(w->rng, 1.0);
        w->n++;
        if (++w->nbuf == BLOCK && flush(w))
            return -1;
    }
    return 0;
}

int cm_pu_edge(cm_pu *w, long g, double t)
{
    /* the last four edges: g - 3 .. g */
    memmove(w->T, w->T + 1, 3 * sizeof *w->T);
    w->T[3] = t;
    w->nT++;
    if (g == w->start_g)
        w->t0 = t;
    /* segment g - 2 .. g - 1, once it lies in the signal */
    if (w->nT < 4 || g - 2 < w->start_g)
        return 0;
    return segment(w, g - 2, w->T);
}

double cm_pu_t0(const cm_pu *w)
{
    return w->t0;
}

long cm_pu_glitches(const cm_pu *w)
{
    return w->nglitch;
}

int cm_pu_close(cm_pu *w)
{
    int rc = flush(w);
    if (sf_close(w->sf))
        rc = -1;
    if (rc)
        fprintf(stderr, "crankmon-sim: %s: write error\n", w->path);
    gsl_rng_free(w->rng);
    free(w->buf);
    free(w);
    return rc;
}
