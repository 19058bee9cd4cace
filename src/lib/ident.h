/* ident.h — on-line identification of J_E and the harmonic torque (thesis ch. 4, crankmon-model(7))
 * by standard least squares over a window of cycles (sls, GSL SVD), the normalised gradient
 * estimator (ge) or least squares with exponential forgetting (lsef: the discrete recursive
 * form, or the bounded-gain continuous form of thesis 4.13-4.15 with the sign of the
 * forgetting term corrected), one regression row per tooth sample, in one of three forms.
 *
 * Torque form (thesis 4.4-4.7):
 *     Y(theta) = J_E omega' - T_s sin(theta) - T_c cos(theta) - c0,    c0 = T_l.
 * Energy form, the same equation integrated once over theta:
 *     I(theta) = J_E (omega^2 - omega0^2) / 2 + T_s cos(theta) - T_c sin(theta) + C,
 *     I = integral of (Y - mean Y) d theta.
 * Speed form, the energy form solved for the measured side (the default):
 *     (omega^2 - omega0^2) / 2 = a I(theta) + b1 cos(theta) + b2 sin(theta) + b3,
 *     J_E = 1 / a, T_s = -b1 / a, T_c = b2 / a.
 *
 * All three are exact for the rigid model; they differ in where they put the noise. The
 * torque form differentiates the measured speed, which multiplies tooth-pitch and timer
 * noise by the order, and that noise sits in the regressor: least squares then shrinks J_E
 * (errors in variables). The energy form does not differentiate but keeps the noisy speed
 * as regressor. The speed form regresses the measured speed, where the noise is, on the
 * torque integral of the measured pressures, which is nearly clean: the output-error
 * arrangement, free of that bias. Regressors are scaled so that the parameters are of one
 * size; results are unscaled. */
#ifndef CM_IDENT_H
#define CM_IDENT_H

#include "engine.h"

enum { CM_EST_SLS, CM_EST_GE, CM_EST_LSEF };
enum { CM_FORM_SPEED, CM_FORM_ENERGY, CM_FORM_TORQUE };
#define CM_NPAR 4

typedef struct cm_ident_settings {
    int estimator;    /* CM_EST_* */
    double lambda;    /* lsef forgetting factor per sample, (0, 1] */
    double gain;      /* ge gain: normalised, 0 < gain < 2; plain, per radian */
    int ge_plain;     /* ge without normalisation (thesis 4.17 as printed) */
    int lsef_bounded; /* lsef as the bounded-gain continuous form */
    int window;       /* sls: cycles per solution (the `average` setting) */
    int form;         /* CM_FORM_ENERGY or CM_FORM_TORQUE */
} cm_ident_settings;

void cm_ident_defaults(cm_ident_settings *s);
const char *cm_est_name(int estimator);
const char *cm_form_name(int form);
/* "sls", "ge", "lsef" -> CM_EST_*, or -1. */
int cm_est_parse(const char *name);

typedef struct cm_ident_result {
    int ok;            /* 0: no estimate (ill-posed window, diverged): the rest is NAN */
    const char *why;   /* when not ok */
    double je;         /* [kg m^2] */
    double ts, tc, c0; /* [N m] */
    double th, gamma_deg;
    double je_mean, je_std; /* over the samples of the cycle (sls: estimate, standard error) */
    double rcond;           /* sls: reciprocal condition number of the scaled regression */
} cm_ident_result;

typedef struct cm_ident cm_ident;

/* nsamp: regression rows per cycle. */
cm_ident *cm_ident_alloc(const cm_engine *e, int nsamp);
void cm_ident_free(cm_ident *id);
/* Change settings; takes effect from the next cycle; the estimate carries over. */
void cm_ident_set(cm_ident *id, const cm_ident_settings *s);
const cm_ident_settings *cm_ident_get(const cm_ident *id);
/* Start again from the engine file's J_E (after a change of recording). */
void cm_ident_reset(cm_ident *id);

/* The rows of the cycles to come that are filled in, not measured (a missing tooth, or one
 * the reader lost and filled): filled[nsamp], 1 for none from row k; NULL: the intervals the
 * engine's wheel pattern fills (rows at the tooth intervals of a cycle), none otherwise. */
void cm_ident_set_skip(cm_ident *id, const unsigned char *filled);

/* One cycle of rows at theta[k] [rad]: torque form, x[k] = d omega / dt [rad/s^2] and
 * y[k] = Y [N m]; energy form, x[k] = (omega^2 - omega0^2) / 2 [rad^2/s^2] and y[k] = I [J];
 * speed form, x[k] = I [J] and y[k] = (omega^2 - omega0^2) / 2.
 * Fills res with the estimate at the end of the cycle. */
void cm_ident_cycle(cm_ident *id, const double *theta, const double *x, const double *y,
                    cm_ident_result *res);

/* J_E [kg m^2] after each sample of the last cycle (on-line estimators). */
const double *cm_ident_trajectory(const cm_ident *id);

#endif
