/* camframe.c — a four-stroke pickup's cycles framed by the combustion pattern (camframe.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../lib/camphase.h"
#include "camframe.h"
#include "diag.h"

#define HOLD 16   /* cycles held back for the first choice */
#define WINDOW 32 /* cycles of each later check */

struct cm_camframe {
    const cm_engine *e;
    char path[4096];
    int nt, np;
    cm_camphase *all; /* every cycle taken (marked where the current check began) */
    int decided, verdict, shifted, disagreed;
    cm_cycle held[HOLD];
    int nheld, iq, nq; /* held; the next to hand out; handed out from held up to nq */
    cm_cycle prev, out;
    int have_prev;
};

static int cyc_alloc(cm_cycle *c, const cm_engine *e)
{
    int nt = cm_engine_cycle_teeth(e), np = cm_engine_cycle_points(e);
    memset(c, 0, sizeof *c);
    c->omega = malloc((size_t)nt * sizeof *c->omega);
    c->filled = calloc((size_t)nt, 1);
    c->p = malloc((size_t)np * (size_t)e->ncyl * sizeof *c->p);
    return c->omega && c->filled && c->p ? 0 : -1;
}

static void cyc_free(cm_cycle *c)
{
    free(c->omega);
    free(c->filled);
    free(c->p);
}

static void cyc_copy(cm_camframe *f, cm_cycle *d, const cm_cycle *s)
{
    double *om = d->omega, *p = d->p;
    unsigned char *fl = d->filled;
    *d = *s;
    d->omega = om, d->p = p, d->filled = fl;
    memcpy(om, s->omega, (size_t)f->nt * sizeof *om);
    if (s->filled)
        memcpy(fl, s->filled, (size_t)f->nt);
    else
        for (int k = 0; k < f->nt; k++)
            fl[k] = (unsigned char)cm_engine_interval_filled(f->e, k);
    if (s->has_p)
        memcpy(p, s->p, (size_t)f->np * (size_t)f->e->ncyl * sizeof *p);
}

/* d = the second turn of a and the first of b: b's cycle begun a revolution later. */
static void cyc_shift(cm_camframe *f, cm_cycle *d, const cm_cycle *a, const cm_cycle *b)
{
    int z = f->e->teeth, nt = f->nt;
    cyc_copy(f, d, b);
    memmove(d->omega + z, d->omega, (size_t)z * sizeof *d->omega);
    memmove(d->filled + z, d->filled, (size_t)z);
    memcpy(d->omega, a->omega + z, (size_t)z * sizeof *d->omega);
    memcpy(d->filled, a->filled + z, (size_t)z);
    double sum = 0, t = 0, pitch = 2 * M_PI / z;
    for (int k = 0; k < nt; k++) {
        sum += d->omega[k];
        t += pitch / d->omega[k];
    }
    d->omega0 = sum / nt;
    d->period_s = t;
    d->rpm = cm_engine_cycle_angle(f->e) / t * 30 / M_PI;
}

void cm_camframe_free(cm_camframe *f)
{
    if (!f)
        return;
    for (int i = 0; i < HOLD; i++)
        cyc_free(&f->held[i]);
    cyc_free(&f->prev);
    cyc_free(&f->out);
    cm_camphase_free(f->all);
    free(f);
}

cm_camframe *cm_camframe_alloc(const cm_engine *e, const char *path)
{
    cm_camframe *f = calloc(1, sizeof *f);
    int bad = !f;
    if (f) {
        f->e = e;
        snprintf(f->path, sizeof f->path, "%s", path);
        f->nt = cm_engine_cycle_teeth(e);
        f->np = cm_engine_cycle_points(e);
        f->all = cm_camphase_alloc(e);
        bad = !f->all;
        for (int i = 0; i < HOLD; i++)
            bad |= cyc_alloc(&f->held[i], e);
        bad |= cyc_alloc(&f->prev, e) | cyc_alloc(&f->out, e);
    }
    if (bad) {
        cm_diag(path, 0, "out of memory for the cam phase");
        cm_camframe_free(f);
        return NULL;
    }
    return f;
}

int cm_camframe_verdict(const cm_camframe *f, int *shifted)
{
    if (shifted)
        *shifted = f->shifted;
    return f->verdict;
}

/* What the evidence was, for a message. */
static void evidence(const cm_camphase_state *st, char *buf, size_t n)
{
    snprintf(buf, n,
             "correlation %+.2f of the speed's half orders with the model's over %ld "
             "cycles, %.1f standard errors, %s",
             st->corr, st->cycles, fabs(st->z),
             st->with_p ? "from their measured pressures" : "from the template, cylinders alike");
}

/* The cylinder pairs a 360-degree shift swaps, by label: "1/6, 5/2, 3/4". */
static void pairs(const cm_engine *e, char *buf, size_t n)
{
    int sigma[CM_MAX_CYL];
    buf[0] = '\0';
    if (!cm_camphase_symmetric(e, sigma))
        return;
    size_t len = 0;
    for (int i = 0; i < e->ncyl && len < n; i++)
        if (sigma[i] > i)
            len += (size_t)snprintf(buf + len, n - len, "%s%s/%s", len ? ", " : "", e->label[i],
                                    e->label[sigma[i]]);
}

/* The first choice, from the cycles held: say it, and frame them. */
static void decide(cm_camframe *f)
{
    cm_camphase_state st;
    cm_camphase_get(f->all, &st);
    char ev[256], pr[256];
    evidence(&st, ev, sizeof ev);
    pairs(f->e, pr, sizeof pr);
    f->verdict = st.verdict;
    f->decided = 1;
    cm_camphase_mark(f->all); /* the checks from here on */
    f->iq = 0;
    f->nq = f->nheld;
    if (f->nheld) {
        cyc_copy(f, &f->prev, &f->held[f->nheld - 1]);
        f->have_prev = 1;
    }
    switch (st.verdict) {
    case CM_CAM_AS_READ:
        cm_diag(f->path, 0, "cam phase from the combustion pattern: the cycles as read (%s)", ev);
        break;
    case CM_CAM_SHIFTED:
        cm_diag(f->path, 0,
                "cam phase from the combustion pattern: each cycle begins 360 "
                "degrees after the tooth 0 first found (%s)",
                ev);
        f->shifted = 1;
        f->nq = 0;
        for (int i = 0; i + 1 < f->nheld; i++) {
            if (f->held[i + 1].cycle != f->held[i].cycle + 1)
                continue; /* a gap: that cycle cannot be made */
            cyc_shift(f, &f->out, &f->held[i], &f->held[i + 1]);
            cyc_copy(f, &f->held[f->nq++], &f->out);
        }
        break;
    case CM_CAM_UNDECIDABLE:
        cm_diag(f->path, 0,
                "cam phase undecidable from the speed: a 360-degree shift maps this "
                "engine's firing order onto itself, and there are no pressures; analysed as "
                "read, cylinders %s may be swapped (a cam channel, --pickup-cam, or measured "
                "pressures decide)",
                pr);
        break;
    default:
        cm_diag(f->path, 0,
                "cam phase not decided after %ld cycles (%s; the model's half "
                "orders %.1f %% of its fluctuation): analysed as read until it is%s%s",
                st.cycles, ev, 100 * st.odd_model, pr[0] ? "; cylinders that may be swapped: " : "",
                pr);
        break;
    }
}

/* After the first choice: one more cycle of evidence; a late choice, a disagreement said. */
static void keep_checking(cm_camframe *f, const cm_cycle *cy)
{
    const double *p = cy->has_p ? cy->p : NULL;
    if (cm_camphase_add(f->all, cy->omega, p))
        return;
    cm_camphase_state st;
    char ev[256];
    if (f->verdict == CM_CAM_UNDECIDED || f->verdict == CM_CAM_UNDECIDABLE) {
        cm_camphase_get(f->all, &st);
        if (st.verdict == CM_CAM_AS_READ || st.verdict == CM_CAM_SHIFTED) {
            evidence(&st, ev, sizeof ev);
            f->verdict = st.verdict;
            f->shifted = st.verdict == CM_CAM_SHIFTED;
            cm_diag(f->path, cy->line, "cam phase decided at cycle %ld: %s (%s)", cy->cycle,
                    f->shifted ? "each cycle begins 360 degrees after the tooth 0 first found; "
                                 "the cycles before were read a revolution early"
                               : "the cycles as read",
                    ev);
        }
        return;
    }
    cm_camphase_get_since_mark(f->all, &st);
    if (st.cycles < WINDOW)
        return;
    if ((st.verdict == CM_CAM_AS_READ || st.verdict == CM_CAM_SHIFTED) &&
        st.verdict != f->verdict && !f->disagreed) {
        evidence(&st, ev, sizeof ev);
        f->disagreed = 1;
        cm_diag(f->path, cy->line,
                "cam phase: the last %d cycles say the other revolution (%s); "
                "kept as chosen: is the pickup's sync right?",
                WINDOW, ev);
    }
    cm_camphase_mark(f->all);
}

int cm_camframe_next(cm_camframe *f, cm_cycle_source src, void *ctx, const cm_cycle **out)
{
    for (;;) {
        if (f->iq < f->nq) {
            *out = &f->held[f->iq++];
            return CM_REC_CYCLE;
        }
        const cm_cycle *cy;
        int rc = src(ctx, &cy);
        if (rc != CM_REC_CYCLE) {
            if (!f->decided && f->nheld && rc != CM_REC_AGAIN) {
                decide(f); /* a short recording: the choice from what there is */
                continue;
            }
            return rc;
        }
        if (!f->decided) {
            cyc_copy(f, &f->held[f->nheld++], cy);
            cm_camphase_add(f->all, cy->omega, cy->has_p ? cy->p : NULL);
            cm_camphase_state st;
            cm_camphase_get(f->all, &st);
            if (st.verdict == CM_CAM_AS_READ || st.verdict == CM_CAM_SHIFTED || f->nheld == HOLD)
                decide(f);
            continue;
        }
        keep_checking(f, cy);
        if (!f->shifted) {
            cyc_copy(f, &f->prev, cy);
            f->have_prev = 1;
            *out = cy;
            return CM_REC_CYCLE;
        }
        int join = f->have_prev && cy->cycle == f->prev.cycle + 1;
        if (join)
            cyc_shift(f, &f->out, &f->prev, cy);
        cyc_copy(f, &f->prev, cy);
        f->have_prev = 1;
        if (join) {
            *out = &f->out;
            return CM_REC_CYCLE;
        }
        /* a gap in the cycles read: the cycle across it cannot be made */
    }
}
