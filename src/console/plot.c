/* plot.c — the report's pages drawn with PLplot's cairo devices (pdfcairo, pngcairo,
 * svgcairo): axes, labels and legends are PLplot's; this file only places the arrays it is
 * given. PLplot prints its warnings to standard error and calls exit() on a fatal error:
 * while it draws, standard output and error go to a temporary file (what they caught is
 * said as one line afterwards) and its exit handler jumps back here instead. */
#include <config.h>

#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "console/plot.h"
#include "io/diag.h"

int cm_plot_format(const char *path)
{
    const char *d = strrchr(path, '.');
    if (!d || strchr(d, '/') || d == path || d[-1] == '/')
        return 0;
    if (strcasecmp(d, ".pdf") == 0)
        return 1;
    if (strcasecmp(d, ".png") == 0)
        return 2;
    if (strcasecmp(d, ".svg") == 0)
        return 3;
    return 0;
}

void cm_plot_page_path(const char *path, int page, char *out, size_t n)
{
    const char *d = strrchr(path, '.');
    if (page == 0 || cm_plot_format(path) == 1 || !d)
        snprintf(out, n, "%s", path);
    else
        snprintf(out, n, "%.*s-%d%s", (int)(d - path), path, page + 1, d);
}

#ifndef HAVE_PLPLOT

int cm_plot_available(void)
{
    return 0;
}

int cm_plot_write(const char *path, const cm_plot_page *pages, int npage, const char *where,
                  long line)
{
    (void)path;
    (void)pages;
    (void)npage;
    cm_diag(where, line, "report: this build has no plotting (configure found no PLplot)");
    return -1;
}

#else /* HAVE_PLPLOT */

#include <math.h>
#include <plplot.h>
#include <setjmp.h>
#include <stdlib.h>
#include <unistd.h>

#include "io/statefile.h"

int cm_plot_available(void)
{
    return 1;
}

/* The palette (colour map 0): white paper, black axes, then the curves. */
enum { COL_BG, COL_AXES, COL_BLUE, COL_RED, COL_GREEN, COL_ORANGE, COL_GREY, COL_AMBER, COL_GRID };
static const int palette[][3] = {{255, 255, 255}, {0, 0, 0},     {31, 100, 190},
                                 {200, 30, 30},   {30, 140, 30}, {230, 120, 0},
                                 {110, 110, 110}, {215, 160, 0}, {215, 215, 215}};
#define POINT "\xe2\x80\xa2" /* a bullet: the measured points */
static const int line_colour[CM_PLOT_LINES] = {COL_BLUE, COL_RED, COL_GREEN, COL_ORANGE};

/* What a fatal PLplot error left, and where to go back to: static, so that nothing the
 * jump skips over is needed after it. */
static struct {
    jmp_buf back;
    char msg[256];
    int broken; /* PLplot failed fatally once: it is not used again */
} g;

static void on_abort(PLCHAR_VECTOR m)
{
    if (!g.msg[0])
        snprintf(g.msg, sizeof g.msg, "%s", m);
}

static int on_exit_cb(PLCHAR_VECTOR m)
{
    snprintf(g.msg, sizeof g.msg, "%s", m && m[0] ? m : "a fatal error");
    longjmp(g.back, 1);
}

/* Standard output and error into a temporary file while PLplot works. */
struct quiet {
    FILE *tmp;
    int fd1, fd2;
};

static void quiet_begin(struct quiet *q)
{
    fflush(stdout);
    fflush(stderr);
    q->fd1 = q->fd2 = -1;
    if (!(q->tmp = tmpfile()))
        return;
    q->fd1 = dup(1);
    q->fd2 = dup(2);
    dup2(fileno(q->tmp), 1);
    dup2(fileno(q->tmp), 2);
}

/* Back to the terminal; the first line said meanwhile (PLplot's banners left out) in buf. */
static void quiet_end(struct quiet *q, char *buf, size_t n)
{
    buf[0] = '\0';
    fflush(stdout);
    fflush(stderr);
    if (q->fd1 >= 0) {
        dup2(q->fd1, 1);
        close(q->fd1);
    }
    if (q->fd2 >= 0) {
        dup2(q->fd2, 2);
        close(q->fd2);
    }
    if (!q->tmp)
        return;
    rewind(q->tmp);
    char line[512];
    while (fgets(line, sizeof line, q->tmp)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0] && !strstr(line, "*** PLPLOT")) {
            snprintf(buf, n, "%s", line);
            break;
        }
    }
    fclose(q->tmp);
}

/* Text for PLplot: its escape character '#' doubled. */
static const char *esc(const char *s, char *buf, size_t n)
{
    size_t k = 0;
    for (; *s && k + 2 < n; s++) {
        if (*s == '#')
            buf[k++] = '#';
        buf[k++] = *s;
    }
    buf[k] = '\0';
    return buf;
}

static const char *device_of(int fmt)
{
    return fmt == 1 ? "pdfcairo" : fmt == 2 ? "pngcairo" : "svgcairo";
}

/* 1 when PLplot has the device (the cairo driver, Debian's plplot-driver-cairo, is its own
 * package). */
static int have_device(const char *dev)
{
    enum { MAXDEV = 256 };
    const char *menu[MAXDEV], *name[MAXDEV];
    const char **pm = menu, **pn = name;
    int n = MAXDEV;
    plgFileDevs(&pm, &pn, &n);
    for (int i = 0; i < n && i < MAXDEV; i++)
        if (pn[i] && strcmp(pn[i], dev) == 0)
            return 1;
    return 0;
}

/* Start PLplot on an open file, through a descriptor of its own (PLplot closes what it is
 * given). 0, or -1 when there is no descriptor left. */
static int start_device(FILE *fp, int fmt)
{
    int fd = dup(fileno(fp));
    FILE *pf = fd >= 0 ? fdopen(fd, "wb") : NULL;
    if (!pf) {
        if (fd >= 0)
            close(fd);
        return -1;
    }
    plsdev(device_of(fmt));
    plsfile(pf);
    /* A4 landscape: points for PDF and SVG, pixels at 150 dpi for PNG */
    plsetopt("geometry", fmt == 2 ? "1754x1240" : "842x595");
    plscmap0n(16);
    for (int i = 0; i < (int)(sizeof palette / sizeof palette[0]); i++)
        plscol0(i, palette[i][0], palette[i][1], palette[i][2]);
    plinit();
    plfontld(1);
    return 0;
}

/* The range of v[n] (finite values) widened to [*lo, *hi]. */
static void range(const double *v, int n, double *lo, double *hi)
{
    for (int k = 0; k < n; k++)
        if (isfinite(v[k])) {
            *lo = fmin(*lo, v[k]);
            *hi = fmax(*hi, v[k]);
        }
}

/* Padded by a fraction f of the span; a flat or empty range gets a span of its own. */
static void pad(double *lo, double *hi, double f)
{
    if (!(*lo <= *hi)) {
        *lo = 0;
        *hi = 1;
    }
    double d = *hi - *lo;
    if (d <= 1e-12 * fmax(1, fabs(*hi)))
        d = fmax(fabs(*hi) * 0.1, 1e-3);
    *lo -= f * d;
    *hi += f * d;
}

static void note(const char *text)
{
    char e[512];
    plwind(0, 1, 0, 1);
    plcol0(COL_AXES);
    plbox("bc", 0, 0, "bc", 0, 0);
    plptex(0.5, 0.5, 1, 0, 0.5, esc(text, e, sizeof e));
}

static void labels(const cm_plot_panel *p)
{
    plcol0(COL_AXES);
    pllab(p->xlabel ? p->xlabel : "", p->ylabel ? p->ylabel : "", p->title);
}

/* A curve with its gaps (NAN) left open. */
static void curve(const cm_plot_line *l)
{
    if (l->style == CM_PLOT_POINTS) {
        for (int k = 0; k < l->n; k++)
            if (isfinite(l->y[k]) && isfinite(l->x[k]))
                plstring(1, &l->x[k], &l->y[k], POINT);
        return;
    }
    int k = 0;
    while (k < l->n) {
        while (k < l->n && !isfinite(l->y[k]))
            k++;
        int k0 = k;
        while (k < l->n && isfinite(l->y[k]))
            k++;
        if (k - k0 > 1)
            plline(k - k0, &l->x[k0], &l->y[k0]);
        else if (k - k0 == 1)
            plstring(1, &l->x[k0], &l->y[k0], POINT);
    }
}

static void legend(int n, const char *const *text, const int *colour, const int *style,
                   const int *kind, double scale)
{
    PLINT opt[CM_PLOT_LINES + 2], tcol[CM_PLOT_LINES + 2], lcol[CM_PLOT_LINES + 2],
        lsty[CM_PLOT_LINES + 2], scol[CM_PLOT_LINES + 2], snum[CM_PLOT_LINES + 2],
        bcol[CM_PLOT_LINES + 2], bpat[CM_PLOT_LINES + 2];
    PLFLT lw[CM_PLOT_LINES + 2], ssc[CM_PLOT_LINES + 2], bsc[CM_PLOT_LINES + 2],
        bw[CM_PLOT_LINES + 2];
    const char *sym[CM_PLOT_LINES + 2];
    const char *txt[CM_PLOT_LINES + 2];
    for (int i = 0; i < n; i++) {
        opt[i] = kind[i] == 2   ? PL_LEGEND_COLOR_BOX
                 : kind[i] == 1 ? PL_LEGEND_SYMBOL
                                : PL_LEGEND_LINE;
        tcol[i] = COL_AXES;
        lcol[i] = scol[i] = bcol[i] = colour[i];
        lsty[i] = style[i] == CM_PLOT_DASHED ? 2 : 1;
        lw[i] = 2;
        snum[i] = 3;
        ssc[i] = 1;
        sym[i] = POINT;
        bpat[i] = 0;
        bsc[i] = 0.8;
        bw[i] = 1;
        txt[i] = text[i] ? text[i] : "";
    }
    PLFLT w, h, def, cur;
    plgchr(&def, &cur);
    scale *= cur / def;
    pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
             PL_POSITION_TOP | PL_POSITION_RIGHT | PL_POSITION_INSIDE, 0.01, 0.01, 0.08, COL_BG,
             COL_AXES, 1, 0, 0, n, opt, 1.0, scale, 2.0, 0.0, tcol, txt, bcol, bpat, bsc, bw, lcol,
             lsty, lw, scol, ssc, snum, sym);
}

static void panel_xy(const cm_plot_panel *p)
{
    double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    int any = 0;
    for (int i = 0; i < p->nline; i++) {
        const cm_plot_line *l = &p->line[i];
        for (int k = 0; k < l->n; k++)
            if (isfinite(l->y[k]) && isfinite(l->x[k])) {
                any = 1;
                x0 = fmin(x0, l->x[k]);
                x1 = fmax(x1, l->x[k]);
                y0 = fmin(y0, l->y[k]);
                y1 = fmax(y1, l->y[k]);
            }
    }
    if (!any) {
        note(p->note ? p->note : "nothing to draw");
        labels(p);
        return;
    }
    if (isfinite(p->hline))
        range(&p->hline, 1, &y0, &y1);
    if (isfinite(p->xmin))
        x0 = p->xmin;
    if (isfinite(p->xmax))
        x1 = p->xmax;
    if (!(x1 > x0))
        pad(&x0, &x1, 0.05);
    /* room above the curves for the legend and the marks' labels */
    pad(&y0, &y1, 0.06);
    y1 += 0.22 * (y1 - y0);
    plwind(x0, x1, y0, y1);
    plcol0(COL_GRID);
    plwidth(0.5);
    plbox("g", 0, 0, "g", 0, 0);
    plwidth(1);
    plcol0(COL_AXES);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    labels(p);
    PLFLT def, cur;
    plgchr(&def, &cur);
    for (int k = 0; k < p->nmark; k++) {
        if (!(p->mark[k] >= x0 && p->mark[k] <= x1))
            continue;
        char e[64];
        plcol0(COL_GREY);
        pllsty(3);
        pljoin(p->mark[k], y0, p->mark[k], y1);
        pllsty(1);
        plschr(0, 0.7 * cur / def);
        plmtex("t", 0.9, (p->mark[k] - x0) / (x1 - x0), 0.5,
               esc(p->mark_label[k] ? p->mark_label[k] : "", e, sizeof e));
        plschr(0, cur / def);
    }
    if (isfinite(p->hline)) {
        plcol0(COL_GREY);
        plwidth(1.5);
        pllsty(2);
        pljoin(x0, p->hline, x1, p->hline);
        pllsty(1);
    }
    const char *txt[CM_PLOT_LINES + 1];
    int col[CM_PLOT_LINES + 1], sty[CM_PLOT_LINES + 1], kind[CM_PLOT_LINES + 1], n = 0;
    for (int i = 0; i < p->nline; i++) {
        const cm_plot_line *l = &p->line[i];
        plcol0(line_colour[i]);
        plwidth(l->style == CM_PLOT_POINTS ? 1 : 1.8);
        pllsty(l->style == CM_PLOT_DASHED ? 2 : 1);
        curve(l);
        pllsty(1);
        txt[n] = l->name;
        col[n] = line_colour[i];
        sty[n] = l->style;
        kind[n++] = l->style == CM_PLOT_POINTS;
    }
    if (isfinite(p->hline) && p->hline_name) {
        txt[n] = p->hline_name;
        col[n] = COL_GREY;
        sty[n] = CM_PLOT_DASHED;
        kind[n++] = 0;
    }
    plwidth(1);
    if (n)
        legend(n, txt, col, sty, kind, 1.0);
}

static void panel_bars(const cm_plot_panel *p)
{
    if (p->nbar <= 0) {
        note(p->note ? p->note : "nothing to draw");
        labels(p);
        return;
    }
    double lo = INFINITY, hi = -INFINITY;
    range(p->bar, p->nbar, &lo, &hi);
    range(p->bar_limit, p->nbar, &lo, &hi);
    if (!(lo <= hi)) {
        note(p->note ? p->note : "nothing to draw");
        labels(p);
        return;
    }
    pad(&lo, &hi, 0.25);
    hi += 0.25 * (hi - lo); /* the legend's room */
    double x0 = 0.3, x1 = p->nbar + 0.7;
    plwind(x0, x1, lo, hi);
    plcol0(COL_GRID);
    plwidth(0.5);
    plbox("", 0, 0, "g", 0, 0);
    plwidth(1);
    static const int state_colour[] = {COL_GREY, COL_GREEN, COL_AMBER, COL_RED};
    for (int i = 0; i < p->nbar; i++) {
        if (!isfinite(p->bar[i]))
            continue;
        double c = i + 1, w = 0.3;
        PLFLT bx[4] = {c - w, c + w, c + w, c - w}, by[4] = {lo, lo, p->bar[i], p->bar[i]};
        int st = p->bar_state[i] >= -1 && p->bar_state[i] <= 2 ? p->bar_state[i] + 1 : 0;
        plcol0(state_colour[st]);
        plfill(4, bx, by);
        plcol0(COL_AXES);
        plline(4, bx, by);
        char v[32];
        snprintf(v, sizeof v, "%.3f", p->bar[i]);
        PLFLT def, cur;
        plgchr(&def, &cur);
        plschr(0, 0.85 * cur / def);
        plptex(c, p->bar[i] + 0.015 * (hi - lo), 1, 0, 0.5, v);
        plschr(0, cur / def);
        if (isfinite(p->bar_limit[i])) {
            plcol0(COL_AXES);
            plwidth(3);
            pljoin(c - w - 0.08, p->bar_limit[i], c + w + 0.08, p->bar_limit[i]);
            plwidth(1);
        }
    }
    plcol0(COL_AXES);
    plbox("bc", 0, 0, "bcnstv", 0, 0);
    for (int i = 0; i < p->nbar; i++) {
        char e[64];
        plmtex("b", 1.5, (i + 1 - x0) / (x1 - x0), 0.5,
               esc(p->bar_label[i] ? p->bar_label[i] : "", e, sizeof e));
    }
    labels(p);
    const char *txt[5] = {"healthy", "warning (below mu - k sd / 2)", "faulty",
                          "not judged (no baseline)", p->limit_name ? p->limit_name : "limit"};
    int col[5] = {COL_GREEN, COL_AMBER, COL_RED, COL_GREY, COL_AXES}, sty[5] = {0, 0, 0, 0, 0},
        kind[5] = {2, 2, 2, 2, 0};
    /* only the states the bars show, and the limit */
    const char *t2[5];
    int c2[5], s2[5], k2[5], n = 0;
    for (int s = 0; s < 4; s++) {
        int used = 0;
        for (int i = 0; i < p->nbar; i++)
            used |= p->bar_state[i] == (s == 3 ? -1 : s);
        if (!used)
            continue;
        t2[n] = txt[s];
        c2[n] = col[s];
        s2[n] = sty[s];
        k2[n++] = kind[s];
    }
    t2[n] = txt[4];
    c2[n] = col[4];
    s2[n] = sty[4];
    k2[n++] = kind[4];
    legend(n, t2, c2, s2, k2, 1.0);
}

static void page_text(const cm_plot_page *pg, double top)
{
    PLFLT xmin, xmax, ymin, ymax; /* the page in mm */
    plgspa(&xmin, &xmax, &ymin, &ymax);
    int width = 1;
    for (int i = 0; i < pg->ntext; i++)
        width = (int)fmax(width, (double)strlen(pg->text[i]));
    double hmm = (ymax - ymin) * (top - 0.04) / fmax(1, pg->ntext) * 0.62;
    /* a fixed-width character is about 0.6 of its height wide */
    hmm = fmin(hmm, (xmax - xmin) * 0.94 / width / 0.62);
    hmm = fmin(hmm, 5.0);
    plvpor(0.04, 0.98, 0.02, top);
    plwind(0, 1, 0, 1);
    plsfont(PL_FCI_MONO, PL_FCI_UPRIGHT, PL_FCI_MEDIUM);
    plschr(hmm, 1.0);
    plcol0(COL_AXES);
    double dy = 1.0 / fmax(pg->ntext, (top - 0.04) * (ymax - ymin) / (hmm / 0.62));
    for (int i = 0; i < pg->ntext; i++) {
        char e[1024];
        plptex(0, 1 - (i + 0.8) * dy, 1, 0, 0, esc(pg->text[i], e, sizeof e));
    }
    plsfont(PL_FCI_SANS, PL_FCI_UPRIGHT, PL_FCI_MEDIUM);
}

/* A line of text across the page at height y (0-1), scale times the default height or
 * smaller, so that it fits the page's width. */
static void fitted(double y, double scale, const char *text)
{
    PLFLT xmin, xmax, ymin, ymax;
    plgspa(&xmin, &xmax, &ymin, &ymax);
    plschr(0, scale);
    PLFLT def, cur;
    plgchr(&def, &cur);
    /* a sans-serif character is about half as wide as it is high, on average */
    double w = 0.7 * cur * (double)strlen(text), room = 0.96 * (xmax - xmin);
    if (w > room)
        plschr(0, scale * room / w);
    plptex(0.5, y, 1, 0, 0.5, text);
}

static void draw_page(const cm_plot_page *pg)
{
    char e[1100];
    pladv(0);
    plvpor(0, 1, 0, 1);
    plwind(0, 1, 0, 1);
    plcol0(COL_AXES);
    fitted(0.962, 0.95, esc(pg->title, e, sizeof e));
    fitted(0.925, 0.75, esc(pg->subtitle, e, sizeof e));
    double top = 0.87;
    if (pg->kind == CM_PLOT_TEXT) {
        page_text(pg, top);
        plschr(0, 1.0);
        return;
    }
    int cols = pg->cols > 0 ? pg->cols : 1, n = pg->npanel > 0 ? pg->npanel : 0;
    int rows = (n + cols - 1) / cols;
    if (rows < 1)
        return;
    /* room for the axes' numbers and labels around each panel */
    double l = 0.08, r = 0.98, b = 0.1, gx = cols > 1 ? 0.08 : 0, gy = rows > 1 ? 0.14 : 0;
    double w = (r - l - gx * (cols - 1)) / cols, h = (top - 0.04 - b - gy * (rows - 1)) / rows;
    plschr(0, rows > 1 ? 0.6 : 0.75);
    for (int i = 0; i < n; i++) {
        int cx = i % cols, cy = i / cols;
        double vx0 = l + cx * (w + gx), vy1 = top - 0.04 - cy * (h + gy);
        plvpor(vx0, vx0 + w, vy1 - h, vy1);
        if (pg->panel[i].kind == CM_PLOT_BARS)
            panel_bars(&pg->panel[i]);
        else
            panel_xy(&pg->panel[i]);
    }
    plschr(0, 1.0);
}

int cm_plot_write(const char *path, const cm_plot_page *pages, int npage, const char *where,
                  long line)
{
    int fmt = cm_plot_format(path);
    if (!fmt) {
        cm_diag(where, line, "report: '%s': the pictures go to a .pdf, .png or .svg file", path);
        return -1;
    }
    if (g.broken) {
        cm_diag(where, line, "report: PLplot failed earlier (%s): start crankmon again to plot",
                g.msg);
        return -1;
    }
    const char *dev = device_of(fmt);
    if (!have_device(dev)) {
        cm_diag(where, line,
                "report: PLplot has no %s device (Debian: apt-get install plplot-driver-cairo)",
                dev);
        return -1;
    }
    /* every file opened before anything is drawn: none is written unless all can be */
    int nfile = fmt == 1 ? 1 : npage;
    cm_atomic *out = calloc((size_t)nfile, sizeof *out);
    if (!out) {
        cm_diag(where, line, "report: out of memory");
        return -1;
    }
    int nopen = 0;
    for (; nopen < nfile; nopen++) {
        char file[4200];
        cm_plot_page_path(path, nopen, file, sizeof file);
        if (cm_atomic_open(&out[nopen], file))
            break;
    }
    /* static: kept across the jump back from PLplot's exit handler */
    static int page, failed;
    page = 0;
    failed = nopen < nfile ? 1 : 0;
    struct quiet q;
    char said[512] = "";
    g.msg[0] = '\0';
    if (!failed) {
        quiet_begin(&q);
        plsabort(on_abort);
        plsexit(on_exit_cb);
        if (setjmp(g.back) == 0) {
            for (page = 0; page < npage && !failed; page++) {
                if ((page == 0 || fmt != 1) && start_device(out[fmt == 1 ? 0 : page].fp, fmt))
                    failed = 3;
                if (failed)
                    break;
                draw_page(&pages[page]);
                if (page == npage - 1 || fmt != 1)
                    plend1();
            }
        } else {
            /* PLplot's exit handler came back here: what it holds is not used again */
            g.broken = 1;
            failed = 2;
        }
        plsexit(NULL);
        plsabort(NULL);
        quiet_end(&q, said, sizeof said);
    }
    for (int i = 0; i < nopen; i++) {
        if (failed)
            cm_atomic_abort(&out[i]);
        else if (cm_atomic_commit(&out[i]))
            failed = 1;
    }
    free(out);
    if (failed == 2)
        cm_diag(where, line, "report: PLplot failed: %s", g.msg);
    else if (failed == 3)
        cm_diag(where, line, "report: no file descriptor left for PLplot");
    else if (said[0] || g.msg[0])
        cm_diag(where, line, "report: PLplot said: %s", said[0] ? said : g.msg);
    return failed ? -1 : 0;
}

#endif /* HAVE_PLPLOT */
