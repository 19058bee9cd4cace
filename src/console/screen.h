/* screen.h — the console's panels, drawn with ncurses from a view of plain numbers. The
 * drawing code never computes an estimate: tui.c fills the view after each window. */
#ifndef CM_SCREEN_H
#define CM_SCREEN_H

#include "lib/analysis.h"

#define CM_HIST 256
#define CM_OUT_LINES 200

typedef struct cm_hist_row {
    long cycle;
    double rpm, je, th, gamma_deg;
    int ident_flag, fault;
} cm_hist_row;

typedef struct cm_view {
    /* status */
    const char *source; /* recording path, or "standard input" */
    int live;           /* following or standard input */
    int paused, ended;
    double rate;
    long cycle;
    double rpm;
    int have; /* a window has been analysed */
    const char *store_state; /* the store's trouble (server away), or NULL */
    char commission[160];    /* the wheel, calibration and baseline, or UNCOMMISSIONED */
    /* traces over the last window */
    int nt, np;
    double *wmeas, *wmodel; /* delta omega [rad/s] at the teeth */
    int has_model;
    double *tq_est, *tq_meas; /* gas torque [N m] on the pressure grid, zero mean */
    int has_tq_meas, has_tq_est;
    /* J_E and the harmonic torque, newest last */
    cm_hist_row hist[CM_HIST];
    int nhist;
    /* the cylinders */
    int ncyl;
    const char (*labels)[CM_LABEL_MAX];
    double dp[CM_MAX_CYL], z[CM_MAX_CYL], limit[CM_MAX_CYL], mu[CM_MAX_CYL];
    int fault, have_dp, learning;
    int judgement;   /* CM_JUDGE_* of the last window */
    int base_judges; /* the baseline is the engine's own (learned, loaded or set) */
    int calibrated;  /* the last reconstruction had a drive-line calibration (-1: none) */
    int model;          /* CM_MODEL_* of the bars: dP (thesis) or IMEP over the median */
    int timing_held;    /* combustion model: the timing fit failed, the last estimate held */
    long pressure_late; /* live: cycles whose pressures did not come in time */
    /* message line and command output */
    char msg[512];
    int msg_error;
    char *out[CM_OUT_LINES];
    int nout, show_out;
    int out_top;  /* first line of the output shown (a command's answer from its start) */
    int out_rows; /* lines the output panel showed last (set by cm_screen_draw) */
    int color;
} cm_view;

/* Draw everything but the prompt's line; rows, cols the terminal's size. */
void cm_screen_draw(cm_view *v, const cm_settings *st, int rows, int cols);
/* The prompt line: prompt, the line being edited and the cursor at point. */
void cm_screen_prompt(const char *prompt, const char *line, int point, int rows, int cols);
/* Colour pairs (after start_color). */
void cm_screen_colors(void);

#endif
