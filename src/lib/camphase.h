/* camphase.h — which of a four-stroke's two revolutions a cycle begins in, from the flywheel
 * speed, where no cam signal says (crankmon(1), CAM PHASE).
 *
 * A shift of the cycle by 360 degrees leaves all that repeats every revolution as it was:
 * the crank's kinematics and reciprocating inertia, the friction, the tooth wheel, the drive
 * line. Only the gas torque, compression and combustion once in 720 degrees, tells one
 * revolution from the other, and only through the odd cycle harmonics (half orders 0.5,
 * 1.5, 2.5, ... of the crank): the shift turns each of them over and leaves the others as
 * they were. So the choice is the sign of the correlation, over the odd harmonics 3, 5, ...
 * of the analysis band (the half order, near the dynamometer shaft's mode, is left out), of
 * the measured tooth speeds with the forward model's, driven by the gas torque of the
 * cycle's measured pressures where it has them, else of the engine file's template with
 * every cylinder alike: positive, the cycle is as read; negative, it begins 360 degrees later.
 *
 * When the shift maps the engine's firing angles onto themselves (even firing on an inline
 * four or six, a 90-degree V8), it only renames cylinders, i and sigma(i): with every
 * cylinder alike the model has no odd harmonics, and from speed alone the two phases are the
 * same engine. Then only measured pressures decide (the cylinders' own differences and their
 * cycle-to-cycle variation show in the odd harmonics, in the pressures and in the speed
 * alike), or a cam; without either the choice is undecidable, and said so. */
#ifndef CM_CAMPHASE_H
#define CM_CAMPHASE_H

#include "engine.h"

/* 1 when a 360-degree shift maps the firing angles onto themselves (within 0.01 degree):
 * sigma[i] then the cylinder (firing index from 0) at phase[i] + 360 degrees. 0 otherwise, and
 * for a two-stroke. */
int cm_camphase_symmetric(const cm_engine *e, int *sigma);

typedef struct cm_camphase cm_camphase;

/* Verdicts. */
enum {
    CM_CAM_AS_READ = 0,     /* the cycles begin where the reader began them */
    CM_CAM_SHIFTED = 1,     /* they begin 360 degrees later */
    CM_CAM_UNDECIDED = -1,  /* not yet: too little evidence */
    CM_CAM_UNDECIDABLE = -2 /* a symmetric engine and no pressures: speed cannot tell */
};

typedef struct cm_camphase_state {
    long cycles;      /* taken */
    long with_p;      /* of those, with measured pressures */
    double corr;      /* correlation of measured and model odd harmonics, -1 .. 1 */
    double odd_model; /* the model's odd harmonics' share of its fluctuation (rms ratio) */
    double odd_meas;  /* the measured speed's */
    double z;         /* corr in standard errors of a correlation under no relation */
    int verdict;      /* CM_CAM_* */
} cm_camphase_state;

/* NULL out of memory (or for a two-stroke). */
cm_camphase *cm_camphase_alloc(const cm_engine *e);
void cm_camphase_free(cm_camphase *c);
/* Forget what was taken. */
void cm_camphase_reset(cm_camphase *c);
/* Take one cycle as read: omega [n_teeth] tooth speeds [rad/s], p [ncyl * np] its measured
 * pressures [Pa] or NULL. 0, or -1 when the forward model failed (the cycle not taken). */
int cm_camphase_add(cm_camphase *c, const double *omega, const double *p);
/* What the cycles taken say. */
void cm_camphase_get(const cm_camphase *c, cm_camphase_state *st);
/* Mark where a check begins; what the cycles taken since say. */
void cm_camphase_mark(cm_camphase *c);
void cm_camphase_get_since_mark(const cm_camphase *c, cm_camphase_state *st);

#endif
