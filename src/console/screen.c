/* screen.c — the panels: status line, delta-omega and gas-torque traces, the J_E and
 * harmonic-torque history, the cylinder bars, the message line. Healthy, warning and
 * fault show by colour and also by a character, so they read without colour. */
#include <curses.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "console/screen.h"

enum { C_OK = 1, C_WARN, C_FAULT, C_TITLE, C_MEAS, C_MODEL, C_ERR };

void cm_screen_colors(void)
{
    init_pair(C_OK, COLOR_GREEN, -1);
    init_pair(C_WARN, COLOR_YELLOW, -1);
    init_pair(C_FAULT, COLOR_RED, -1);
    init_pair(C_TITLE, COLOR_CYAN, -1);
    init_pair(C_MEAS, COLOR_WHITE, -1);
    init_pair(C_MODEL, COLOR_MAGENTA, -1);
    init_pair(C_ERR, COLOR_RED, -1);
}

static void on(const cm_view *v, int pair)
{
    if (v->color)
        attron(COLOR_PAIR(pair));
}

static void off(const cm_view *v, int pair)
{
    if (v->color)
        attroff(COLOR_PAIR(pair));
}

static void clip_print(int y, int x, int w, const char *s)
{
    if (w <= 0)
        return;
    mvaddnstr(y, x, s, w);
}

static void title(const cm_view *v, int y, int x, int w, const char *t)
{
    on(v, C_TITLE);
    attron(A_BOLD);
    clip_print(y, x, w, t);
    attroff(A_BOLD);
    off(v, C_TITLE);
}

/* An ASCII plot of one or two series of n samples over w columns and h rows; a on top,
 * drawn with ca, b with cb. The scale is symmetric about zero, with its unit in the
 * title. */
static void plot(const cm_view *v, int y0, int x0, int h, int w, const double *a, char ca,
                 const double *b, char cb, int n, double scale, const char *name, const char *unit,
                 const char *legend)
{
    char t[160];
    double mx = 0;
    for (int k = 0; k < n; k++) {
        if (isfinite(a[k]))
            mx = fmax(mx, fabs(a[k]));
        if (b && isfinite(b[k]))
            mx = fmax(mx, fabs(b[k]));
    }
    if (!(mx > 0))
        mx = 1;
    snprintf(t, sizeof t, "%s  +-%.3g %s  %s", name, mx * scale, unit, legend);
    title(v, y0, x0, w, t);
    int rows = h - 1, mid = y0 + 1 + rows / 2;
    if (rows < 2 || w < 8)
        return;
    for (int x = 0; x < w; x++)
        mvaddch(mid, x0 + x, '-');
    for (int pass = 0; pass < 2; pass++) {
        const double *s = pass ? a : b; /* the first series last, on top */
        char ch = pass ? ca : cb;
        if (!s)
            continue;
        on(v, pass ? C_MEAS : C_MODEL);
        for (int x = 0; x < w; x++) {
            int k0 = (int)((long)x * n / w), k1 = (int)((long)(x + 1) * n / w);
            if (k1 <= k0)
                k1 = k0 + 1;
            double m = 0;
            int c = 0;
            for (int k = k0; k < k1 && k < n; k++)
                if (isfinite(s[k])) {
                    m += s[k];
                    c++;
                }
            if (!c)
                continue;
            m /= c;
            int r = (int)lround(-m / mx * (rows - 1) / 2.0);
            int y = mid + r;
            if (y < y0 + 1)
                y = y0 + 1;
            if (y > y0 + rows)
                y = y0 + rows;
            mvaddch(y, x0 + x, (chtype)(unsigned char)ch);
        }
        off(v, pass ? C_MEAS : C_MODEL);
    }
}

static void bars(const cm_view *v, const cm_settings *st, int y0, int x0, int h, int w)
{
    char t[160];
    snprintf(t, sizeof t, "%s per cylinder%s (k %.3g)%s%s",
             v->model == CM_MODEL_COMBUSTION ? "IMEP / median" : "dP",
             v->calibrated == 0 ? " UNCALIBRATED" : "", st->k, v->learning ? "  learning" : "",
             v->timing_held ? "  timing fit failed: held" : "");
    title(v, y0, x0, w, t);
    if (!v->have_dp) {
        clip_print(y0 + 1, x0, w, "  no reconstruction yet");
        return;
    }
    double lo = 0.8, hi = 1.2;
    for (int i = 0; i < v->ncyl; i++) {
        lo = fmin(lo, v->dp[i] - 0.02);
        hi = fmax(hi, v->dp[i] + 0.02);
    }
    int barw = w - 20;
    for (int i = 0; i < v->ncyl && i + 1 < h; i++) {
        int y = y0 + 1 + i;
        /* 3: not judged (no baseline, or one of the other statistic): never green */
        int state = v->fault == i + 1                                   ? 2
                    : (isfinite(v->z[i]) && v->z[i] < -0.5 * st->k)     ? 1
                    : v->judgement == CM_JUDGE_UNJUDGED || v->learning ? 3
                                                                        : 0;
        static const char mark[] = {' ', '?', '!', ' '};
        static const char fill[] = {'=', '+', '#', '~'};
        static const int pair[] = {C_OK, C_WARN, C_FAULT, C_TITLE};
        char head[32];
        snprintf(head, sizeof head, "%c%d %-4s", mark[state], i + 1, v->labels[i]);
        on(v, pair[state]);
        if (state == 2)
            attron(A_BOLD);
        clip_print(y, x0, w, head);
        int len = barw > 0 ? (int)lround((v->dp[i] - lo) / (hi - lo) * barw) : 0;
        for (int x = 0; x < barw; x++)
            mvaddch(y, x0 + 8 + x, x < len ? fill[state] : ' ');
        attroff(A_BOLD);
        off(v, pair[state]);
        snprintf(head, sizeof head, " %6.3f", v->dp[i]);
        clip_print(y, x0 + 8 + (barw > 0 ? barw : 0), w - 8 - (barw > 0 ? barw : 0), head);
        /* the limit below which the cylinder is faulty, relative to the window's median */
        if (barw > 0 && isfinite(v->limit[i])) {
            int lx = (int)lround((v->limit[i] - lo) / (hi - lo) * barw);
            if (lx >= 0 && lx < barw)
                mvaddch(y, x0 + 8 + lx, '|');
        }
    }
    int y = y0 + 1 + v->ncyl;
    if (y < y0 + h) {
        int pr = v->fault > 0 ? C_FAULT : v->judgement == CM_JUDGE_HEALTHY ? C_OK : C_WARN;
        on(v, pr);
        if (v->fault > 0)
            snprintf(t, sizeof t, "FAULT: cylinder %d %s under-fuelled%s", v->fault,
                     v->labels[v->fault - 1],
                     v->base_judges ? "" : " (no baseline: the engine file's limits)");
        else if (v->judgement == CM_JUDGE_HEALTHY)
            snprintf(t, sizeof t, "healthy ('|' is each cylinder's limit)");
        else if (v->judgement == CM_JUDGE_UNJUDGED)
            snprintf(t, sizeof t, "not judged (%s)",
                     v->base_judges ? "baseline of the other model" : "no baseline");
        else if (v->judgement == CM_JUDGE_LEARNING)
            snprintf(t, sizeof t, "not judged (learning the baseline)");
        else
            snprintf(t, sizeof t, "no decision yet");
        clip_print(y, x0, w, t);
        off(v, pr);
    }
}

static void history(const cm_view *v, int y0, int x0, int h, int w)
{
    title(v, y0, x0, w, "cycle   J_E kg m2 T_h N m gamma deg");
    int rows = h - 1;
    int first = v->nhist > rows ? v->nhist - rows : 0;
    for (int k = first; k < v->nhist; k++) {
        const cm_hist_row *r = &v->hist[k % CM_HIST];
        char line[128];
        if (isfinite(r->je))
            snprintf(line, sizeof line, "%-7ld %7.4f %7.1f %7.1f %s", r->cycle, r->je, r->th,
                     r->gamma_deg, r->ident_flag > 0 ? "!" : "");
        else
            snprintf(line, sizeof line, "%-7ld %7s %7s %7s  (no pressures)", r->cycle, "-", "-",
                     "-");
        clip_print(y0 + 1 + (k - first), x0, w, line);
    }
}

/* A command's answer from its first line; longer than the panel, it pages on space. */
static void output(cm_view *v, int y0, int x0, int h, int w)
{
    int rows = h - 1;
    if (v->out_top > v->nout - rows)
        v->out_top = v->nout - rows;
    if (v->out_top < 0)
        v->out_top = 0;
    v->out_rows = rows;
    int first = v->out_top, last = first + rows < v->nout ? first + rows : v->nout;
    char t[128];
    if (v->nout > rows)
        snprintf(t, sizeof t, "output %d-%d of %d (space: %s; any key: back)", first + 1, last,
                 v->nout, last < v->nout ? "more" : "from the top");
    else
        snprintf(t, sizeof t, "output (typing: back to the history)");
    title(v, y0, x0, w, t);
    for (int k = first; k < last; k++)
        clip_print(y0 + 1 + (k - first), x0, w, v->out[k]);
}

void cm_screen_draw(cm_view *v, const cm_settings *st, int rows, int cols)
{
    erase();
    /* status line */
    char s[512];
    const char *src = strrchr(v->source, '/');
    src = src && src[1] ? src + 1 : v->source;
    /* the source last: on a narrow terminal it is what gets cut */
    char late[64] = "";
    if (v->pressure_late)
        snprintf(late, sizeof late, "%ld speed-only (pressures late) | ", v->pressure_late);
    snprintf(s, sizeof s,
             " %s cycle %ld %.0f rpm | %s | %s lambda=%g gain=%g w=%g rate %g | %s%s%s%s",
             v->ended    ? "ENDED"
             : v->paused ? "PAUSED"
             : v->live   ? "LIVE"
                         : "PLAYING",
             v->have ? v->cycle : 0, v->have ? v->rpm : 0.0, v->commission,
             cm_est_name(st->ident.estimator),
             st->ident.lambda, st->ident.gain, st->tpl.w, v->rate,
             v->store_state ? v->store_state : "", v->store_state ? " | " : "", late, src);
    attron(A_REVERSE);
    mvhline(0, 0, ' ', cols);
    clip_print(0, 0, cols, s);
    attroff(A_REVERSE);

    int body = rows - 3; /* status, message, prompt */
    if (body < 6 || cols < 40) {
        clip_print(1, 0, cols, "terminal too small: 80x24 at least");
        return;
    }
    int lw = cols * 3 / 5, rw = cols - lw - 1;
    int h1 = body / 2, h2 = body - h1;
    if (v->have) {
        plot(v, 1, 0, h1, lw, v->wmeas, '.', v->has_model ? v->wmodel : NULL, '*', v->nt, 1.0,
             "delta omega", "rad/s", v->has_model ? "(. measured, * model)" : "(. measured)");
        if (v->has_tq_est)
            plot(v, 1 + h1, 0, h2, lw, v->tq_est, 'o', v->has_tq_meas ? v->tq_meas : NULL, '.',
                 v->np, 1e-3, "T_p", "kN m",
                 v->has_tq_meas ? "(o from speed, . measured)" : "(o from speed)");
        else
            title(v, 1 + h1, 0, lw, "T_p: no reconstruction yet");
    } else {
        title(v, 1, 0, lw, "delta omega: waiting for the first cycle");
        title(v, 1 + h1, 0, lw, "T_p");
    }
    mvvline(1, lw, '|', body);
    bars(v, st, 1, lw + 1, h1, rw);
    if (v->show_out && v->nout)
        output(v, 1 + h1, lw + 1, h2, rw);
    else
        history(v, 1 + h1, lw + 1, h2, rw);
    /* message line */
    if (v->msg[0]) {
        on(v, v->msg_error ? C_ERR : C_TITLE);
        if (v->msg_error)
            attron(A_BOLD);
        clip_print(rows - 2, 0, cols, v->msg);
        attroff(A_BOLD);
        off(v, v->msg_error ? C_ERR : C_TITLE);
    }
}

void cm_screen_prompt(const char *prompt, const char *line, int point, int rows, int cols)
{
    move(rows - 1, 0);
    clrtoeol();
    int pl = (int)strlen(prompt);
    clip_print(rows - 1, 0, cols, prompt);
    /* keep the cursor in view on a long line */
    int avail = cols - pl - 1, start = point > avail ? point - avail : 0;
    clip_print(rows - 1, pl, cols - pl, line + start);
    move(rows - 1, pl + point - start);
}
