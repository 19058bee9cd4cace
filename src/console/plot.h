/* plot.h — the commissioning report's pictures (report FILE.pdf|FILE.png|FILE.svg), drawn
 * with PLplot from the arrays the report hands in: nothing here computes an estimate.
 * One page of a PDF, or one image, per topic: FILE.png (or .svg) is the first topic's image,
 * FILE-2.png the second's, and so on. Without PLplot (configure --without-plplot, or none
 * found) writing says so on one line and fails. PLplot writes nothing to the terminal: what
 * it or its cairo driver says is caught and said as one line of the report's. */
#ifndef CM_PLOT_H
#define CM_PLOT_H

#include "lib/engine.h"

enum { CM_PLOT_XY, CM_PLOT_BARS, CM_PLOT_TEXT };
enum { CM_PLOT_SOLID, CM_PLOT_DASHED, CM_PLOT_POINTS };

#define CM_PLOT_LINES 4
#define CM_PLOT_PANELS CM_MAX_CYL

typedef struct cm_plot_line {
    const double *x, *y; /* n points; NAN y: a gap */
    int n;
    const char *name; /* its legend */
    int style;        /* CM_PLOT_* */
} cm_plot_line;

typedef struct cm_plot_panel {
    int kind; /* CM_PLOT_XY or CM_PLOT_BARS (a page of CM_PLOT_TEXT has no panel) */
    char title[160];
    const char *xlabel, *ylabel; /* with their units */
    /* XY */
    cm_plot_line line[CM_PLOT_LINES];
    int nline;
    int nmark; /* vertical marks at mark[k] with their labels (each cylinder's TDC) */
    double mark[CM_MAX_CYL];
    const char *mark_label[CM_MAX_CYL];
    double hline; /* a reference level (NAN: none), named hline_name in the legend */
    const char *hline_name;
    double xmin, xmax; /* NAN: from the data */
    /* BARS: one bar per label, its value and its limit (NAN: none), and its state
     * (0 healthy, 1 warning, 2 faulty, -1 not judged) */
    int nbar;
    const char *bar_label[CM_MAX_CYL];
    double bar[CM_MAX_CYL], bar_limit[CM_MAX_CYL];
    int bar_state[CM_MAX_CYL];
    const char *bar_name, *limit_name; /* their legends */
    /* said in the panel when it has nothing to draw */
    const char *note;
} cm_plot_panel;

typedef struct cm_plot_page {
    int kind;
    char title[512];    /* the recording and the engine */
    char subtitle[512]; /* what the page shows */
    int npanel, cols;   /* panels, laid out cols across */
    cm_plot_panel panel[CM_PLOT_PANELS];
    const char *const *text; /* CM_PLOT_TEXT: ntext lines, in a fixed-width font */
    int ntext;
} cm_plot_page;

/* What a file name asks for: 1 .pdf, 2 .png, 3 .svg (any case), 0 none of them. */
int cm_plot_format(const char *path);
/* 1 when this build draws (PLplot found by configure). */
int cm_plot_available(void);
/* The file the page-th (0-based) image of path goes to: path itself for the first page or a
 * PDF, else BASE-N.EXT with N = page + 1. */
void cm_plot_page_path(const char *path, int page, char *out, size_t n);
/* Write npage pages to path (one PDF, or one image per page); each file replaced whole or
 * not at all. 0, or -1 after saying why on one line (where, line). */
int cm_plot_write(const char *path, const cm_plot_page *pages, int npage, const char *where,
                  long line);

#endif
